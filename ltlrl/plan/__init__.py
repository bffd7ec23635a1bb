"""Exact model-based planning: a time-optimal accepting lasso of (joint gridworld x Büchi automaton).

:func:`plan` returns a :class:`PlanResult` (cost, steps, a policy); :func:`optimal_cost` is the cheap
form the learner uses to record the optimum. See docs/planner.md.
"""

import sys
import types
from typing import Any

from ltlrl.errors import PlanTooLarge
from ltlrl.plan.planner import DEFAULT_MAX_PRODUCT_STATES, PlanResult, optimal_cost, plan

__all__ = ["DEFAULT_MAX_PRODUCT_STATES", "PlanResult", "PlanTooLarge", "optimal_cost", "plan"]


class _CallablePackage(types.ModuleType):
    """Lets ``ltlrl.plan(scenario)`` work even after ``import ltlrl.plan`` binds the package there."""

    def __call__(self, *args: Any, **kwargs: Any) -> PlanResult:
        return plan(*args, **kwargs)


sys.modules[__name__].__class__ = _CallablePackage
