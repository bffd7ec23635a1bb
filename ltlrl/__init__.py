"""ltlrl: learn multi-agent plans for LTL tasks (LCgMQL) and certify them by explicit model checking.

The public surface is re-exported here; see ``__all__``.
"""

from __future__ import annotations

__version__ = "0.1.0"

from ltlrl.config import LearnConfig
from ltlrl.errors import (
    BackendUnavailable,
    DependencyNotInstalled,
    FormulaSyntaxError,
    InconsistencyError,
    InvalidAutomatonError,
    LtlrlError,
    PolicyError,
    ScenarioError,
    UnknownPropositionError,
)

__all__ = [
    "BackendUnavailable",
    "DependencyNotInstalled",
    "FormulaSyntaxError",
    "InconsistencyError",
    "InvalidAutomatonError",
    "LearnConfig",
    "LtlrlError",
    "PolicyError",
    "ScenarioError",
    "UnknownPropositionError",
    "__version__",
]
