"""Learning settings: one frozen, keyword-only dataclass with documented defaults (``LearnConfig``).

It lives outside ``ltlrl.learning`` so that scenario files (``ltlrl.envs``) can validate their
``[learning]`` table without importing the learner.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["FLOAT_LIMIT", "HEURISTICS", "INT_LIMIT", "INT_LIMITS", "MAX_STEPS", "OBJECTIVES", "REPLAYS",
           "SHAPINGS", "TIE_BREAKS", "LearnConfig"]

#: The shaping modes: potential-based (default), the paper's level reward, or none.
SHAPINGS = ("potential", "paper", "none")

#: How the behaviour policy breaks ties between equally valued joint options.
TIE_BREAKS = ("auto", "first", "random", "options")

#: What the learner optimises: the plan cost (undiscounted, slip 0), the probability of the task (slip > 0),
#: the paper's discounted return, or auto.
OBJECTIVES = ("auto", "cost", "probability", "discounted")

#: The cost objective's optimistic start: per-agent distances, the automaton's distances, or none.
HEURISTICS = ("distance", "automaton", "none")

#: Replay: prioritised sweeping over the seen transitions, uniform samples of them, none, or auto.
REPLAYS = ("auto", "sweep", "uniform", "none")

#: The largest step budget (``max_steps``, ``fixed_steps``, ``ltlrl learn --steps``): about a day of
#: learning at the measured speeds; beyond it a run cannot finish in any reasonable time.
MAX_STEPS = 1_000_000_000

#: Upper bounds of integer settings whose size costs memory or time up front (docs/reference.md, Limits).
#: ``replay_size`` preallocates about ``(2 + D) * 8 + 16`` bytes per transition (D >= 1 automaton
#: successors): 10 million is a few hundred MB; ``update_every * batch_size`` random numbers are drawn per
#: replay batch (64 blocks of them are kept), so their product is bounded as well.
INT_LIMITS: dict[str, int] = {
    "replay_size": 10_000_000,
    "batch_size": 100_000,
    "update_every": 100_000,
    "episode_length": MAX_STEPS,
    "max_steps": MAX_STEPS,
    "fixed_steps": MAX_STEPS,
    "check_every": MAX_STEPS,
    "stable_checks": 1_000_000,
    "check_max_states": 10_000_000,
    "optimal_budget": 1_200_000_000,
}

#: Any other integer setting is at most this.
INT_LIMIT = 10**12

#: Every float setting must be finite and at most this in size (rewards, scales, initial values).
FLOAT_LIMIT = 1e12

#: The bound on ``update_every * batch_size`` (transitions replayed in one vectorized batch).
_MAX_BATCH = 100_000


@dataclass(frozen=True, kw_only=True)
class LearnConfig:
    """Hyperparameters of LCgMQL. Every field has a documented default; all are keyword-only.

    Attributes
    ----------
    objective : str
        What is learned. ``"cost"``: the plan cost itself (``prefix + cycle`` time steps, undiscounted),
        from an optimistic start that is a proven lower bound, so the learner can stop with a proof of
        optimality (docs/learning.md, "The cost objective"); deterministic scenarios only. ``"discounted"``:
        the discounted return of the LCgMQL paper (accepting rewards, step costs, shaping, ``gamma``);
        ``"probability"``: the probability that the task holds and no forbidden proposition ever does,
        maximised by model-based learning on the product with a limit-deterministic automaton, checked
        exactly on the true model (docs/learning.md, "Learning under slip"). ``"auto"`` (the default):
        cost when ``slip = 0``, else probability.
    heuristic : str
        The cost objective's optimistic start (its shaping potential): ``"distance"`` (per-agent shortest
        paths through the product, ignoring the other agents; the default), ``"automaton"`` (the
        automaton's own distance to acceptance) or ``"none"`` (0). Each is a lower bound on the remaining
        plan cost.
    replay : str
        How stored transitions are replayed: ``"sweep"`` (prioritised sweeping: when a state's value
        changes, the stored transitions into it are updated again; the cost objective's default),
        ``"uniform"`` (``batch_size`` uniform samples per step; the discounted objective's default and only
        replay), ``"none"`` (updates along the episode only) or ``"auto"``.
    patience : int
        Cost objective: stop once the best checked plan has not improved for this many environment steps
        (when its optimality has not been proven before).
    gamma : float
        Discount factor per time step, in (0, 1). An option lasting ``k`` steps is discounted by
        ``gamma**k`` (SMDP). The paper used 0.9.
    alpha : float or None
        Learning rate of the Q updates, in (0, 1]. None (the default) picks 1.0 in deterministic scenarios
        (``slip = 0``: each replayed update then sets Q to its target, the fastest correct choice) and 0.5
        with slip (averaging over outcomes).
    epsilon : float or None
        Exploration rate of the epsilon-greedy choice at the start of learning. None (the default): 0.3
        with the discounted objective, 0 with the cost objective (its optimism explores).
    epsilon_min : float
        Exploration rate reached after ``epsilon_decay_steps`` steps (linear decay).
    epsilon_decay_steps : int
        Steps over which epsilon decays linearly from ``epsilon`` to ``epsilon_min``.
    replay_size : int
        Capacity N of the replay memory (transitions; discounted objective: the cost objective stores
        every tried transition once, in its model).
    batch_size : int
        K, transitions replayed per environment step (the paper: 32); with the cost objective, the most
        backups of prioritised sweeping per step.
    episode_length : int or None
        Maximum steps per episode; the episode is then truncated (bootstrapping) and reset. None (the
        default): 200 with the discounted objective; with the cost objective at least 200 and four times
        the lower bound at the start (far goals need long episodes).
    max_steps : int
        Budget of environment steps when stopping early on a checked plan.
    fixed_steps : int or None
        When set, run exactly this many steps (the paper's fixed protocol) and do not stop early.
    check_every : int
        Every M steps, extract the greedy policy and check it cheaply.
    stable_checks : int
        Discounted objective: stop once the checked plan holds and has been unchanged for this many
        consecutive checks (the cost objective stops on a proof, or after ``patience`` steps).
    shaping : str
        ``"potential"`` (default: F = gamma^k Phi(q') - Phi(q), keeps optimal policies),
        ``"paper"`` (scale x level of the new automaton state) or ``"none"``.
    shaping_scale : float
        Phi(q) = shaping_scale x level(q). The paper used 50.
    accept_reward : float
        Reward for each arrival in an accepting automaton state.
    dead_penalty : float
        Reward (negative) for entering a dead automaton state (one that cannot reach acceptance);
        the episode then ends.
    step_cost : float
        Reward added per time step (negative: a cost), so shorter plans are preferred.
    move_cost : float
        Reward added per agent that changes cell in a step (negative: a small cost of motion). Once a
        reach-avoid task is satisfied every joint option is worth the same; this tie-breaker makes the
        agents settle (a one-step cycle) instead of wandering, which is what the plan cost
        (prefix + cycle) rewards. Keep it well below ``step_cost`` in size so waiting is never preferred
        to progress.
    use_options : bool
        Offer the scenario's options besides the primitive actions (``--no-options`` turns off).
    intra_option : bool
        Intra-option learning (Sutton, Precup & Singh 1999): besides the executed joint option, store
        each step for every other joint option whose options (initiable there) would have taken the same
        primitive actions, so option values are learned from primitive experience and vice versa.
    cascade : bool or None
        After a step that raises the automaton's progress level or enters an accepting state from a
        non-accepting one, replay the episode's stored transitions once in reverse order (newest
        first), so the reward reaches the whole path at once (the paper's "cascade"). None (the
        default) turns it on with primitive actions only (``use_options=False``), where it shortens the
        way to a first plan, and off with options, where it measured slightly worse plan costs
        (docs/learning.md).
    tie_break : str
        How ties between equally valued joint options are broken: ``"first"`` (the lowest index: the
        primitive actions in their order, then the scenario's options), ``"random"`` (from the run's
        generator), ``"options"`` (cost objective only: the scenario's options before the primitives) or
        ``"auto"`` (the default). Discounted objective: ``auto`` is first with options, random without
        (with primitives only, the lowest index is "up" for every agent, which drags the optimistic
        exploration of every fresh state upwards); its extracted greedy policy always breaks ties to the
        lowest index. Cost objective (after the agents' own bounds and fewer moving agents): ``auto`` is
        first (a primitive move keeps a robot free to react next step; an option commits it, which with
        many robots leads into collision dead ends), ``random`` a seeded order per product state, for the
        behaviour and the plan alike.
    update_every : int
        Replay every ``update_every`` environment steps, with a batch of ``update_every * batch_size``
        transitions: the same number of replayed updates as the paper's "K per step", in fewer, larger
        vectorized calls (1 = the paper's schedule exactly).
    q_init : float
        Initial value of every Q entry (0 with a negative ``step_cost`` is mildly optimistic: untried
        joint options look better than tried ones that cost steps, which drives exploration).
    check_max_states : int
        The cheap check gives up (the plan is not certified) when the greedy policy reaches more system
        states than this (it only matters with ``slip > 0`` or very long lassos).
    optimal_budget : int
        ``ltlrl learn`` records the exact planner's optimal plan cost in ``run.json`` when the explicit
        product has at most this many states (about 5 bytes each; 0 turns it off).
    min_probability : float or None
        Probability objective: the learner's check passes when the exact probability of the learned
        policy is at least this (in [0, 1]); None (the default): when it is positive.
    optimal_seconds : float or None
        The optimum is recorded only when the planner finds it within this many CPU seconds (None: no
        time limit; 0 turns it off). When it is skipped, run.json says why and records a proven lower
        bound on the optimal cost instead (:func:`ltlrl.plan.lower_bound`).
    """

    objective: str = "auto"
    heuristic: str = "distance"
    replay: str = "auto"
    patience: int = 20_000
    gamma: float = 0.95
    alpha: float | None = None
    epsilon: float | None = None
    epsilon_min: float = 0.05
    epsilon_decay_steps: int = 20_000
    replay_size: int = 20_000
    batch_size: int = 32
    episode_length: int | None = None
    max_steps: int = 200_000
    fixed_steps: int | None = None
    check_every: int = 200
    stable_checks: int = 10
    shaping: str = "potential"
    shaping_scale: float = 1.0
    accept_reward: float = 1.0
    dead_penalty: float = -1.0
    step_cost: float = -0.01
    move_cost: float = -0.001
    use_options: bool = True
    intra_option: bool = False
    cascade: bool | None = None
    tie_break: str = "auto"
    update_every: int = 1
    q_init: float = 0.0
    check_max_states: int = 200_000
    optimal_budget: int = 100_000_000
    optimal_seconds: float | None = 10.0
    min_probability: float | None = None

    def __post_init__(self) -> None:
        problems = self.problems()
        if problems:
            raise ValueError("; ".join(problems))

    def problems(self) -> list[str]:
        """Return a list of human-readable range problems (empty when the config is valid).

        Every field is type-checked; every float must be finite and at most :data:`FLOAT_LIMIT` in size;
        every integer is bounded by :data:`INT_LIMITS` (else :data:`INT_LIMIT`) — also fields added later.

        Examples
        --------
        >>> LearnConfig(accept_reward=float("nan"))
        Traceback (most recent call last):
        ...
        ValueError: accept_reward must be a finite number, got nan
        >>> LearnConfig(replay_size=10**12)
        Traceback (most recent call last):
        ...
        ValueError: replay_size must be at most 10000000, got 1000000000000
        """
        out: list[str] = []
        for name, types in self.field_types().items():
            v = getattr(self, name)
            if not isinstance(v, types) or (isinstance(v, bool) and bool not in types):
                expected = " or ".join("None" if t is type(None) else t.__name__ for t in types)
                out.append(f"{name} must be {expected}, got {v!r}")
            elif isinstance(v, float) and not math.isfinite(v):
                out.append(f"{name} must be a finite number, got {v}")
            elif isinstance(v, float) and abs(v) > FLOAT_LIMIT:
                out.append(f"{name} must be at most {FLOAT_LIMIT:g} in size, got {v:g}")
            elif isinstance(v, int) and not isinstance(v, bool) and v > INT_LIMITS.get(name, INT_LIMIT):
                out.append(f"{name} must be at most {INT_LIMITS.get(name, INT_LIMIT)}, got {v}")
        if out:
            return out
        if not 0.0 < self.gamma < 1.0:
            out.append(f"gamma must be in (0, 1), got {self.gamma}")
        if self.alpha is not None and not 0.0 < self.alpha <= 1.0:
            out.append(f"alpha must be in (0, 1], got {self.alpha}")
        for name in ("epsilon", "epsilon_min"):
            v = getattr(self, name)
            if v is not None and not 0.0 <= v <= 1.0:
                out.append(f"{name} must be in [0, 1], got {v}")
        for name in ("replay_size", "batch_size", "max_steps", "check_every", "stable_checks",
                     "epsilon_decay_steps", "update_every", "check_max_states", "patience"):
            v = getattr(self, name)
            if v < 1:
                out.append(f"{name} must be a positive integer, got {v}")
        for name in ("fixed_steps", "episode_length"):
            v = getattr(self, name)
            if v is not None and v < 1:
                out.append(f"{name} must be a positive integer, got {v}")
        if self.min_probability is not None and not 0.0 <= self.min_probability <= 1.0:
            out.append(f"min_probability must be in [0, 1], got {self.min_probability}")
        if self.optimal_budget < 0:
            out.append(f"optimal_budget must be a non-negative integer, got {self.optimal_budget}")
        if self.update_every * self.batch_size > _MAX_BATCH:
            out.append(f"update_every * batch_size must be at most {_MAX_BATCH} (transitions replayed in one "
                       f"batch), got {self.update_every} * {self.batch_size}")
        if self.optimal_seconds is not None and not self.optimal_seconds >= 0.0:
            out.append(f"optimal_seconds must be a non-negative number or None, got {self.optimal_seconds}")
        if self.shaping not in SHAPINGS:
            out.append(f"shaping must be one of {', '.join(SHAPINGS)}, got {self.shaping!r}")
        if self.tie_break not in TIE_BREAKS:
            out.append(f"tie_break must be one of {', '.join(TIE_BREAKS)}, got {self.tie_break!r}")
        for name, choices in (("objective", OBJECTIVES), ("heuristic", HEURISTICS), ("replay", REPLAYS)):
            v = getattr(self, name)
            if v not in choices:
                out.append(f"{name} must be one of {', '.join(choices)}, got {v!r}")
        return out

    @classmethod
    def field_types(cls) -> dict[str, tuple[type, ...]]:
        """The accepted Python types of each field (for validating scenario files)."""
        out: dict[str, tuple[type, ...]] = {}
        for f in dataclasses.fields(cls):
            t = str(f.type)
            if t.startswith("bool | None"):
                out[f.name] = (bool, type(None))
            elif t.startswith("bool"):
                out[f.name] = (bool,)
            elif t.startswith("int | None"):
                out[f.name] = (int, type(None))
            elif t.startswith("int"):
                out[f.name] = (int,)
            elif t.startswith("float | None"):
                out[f.name] = (float, int, type(None))
            elif t.startswith("float"):
                out[f.name] = (float, int)
            else:
                out[f.name] = (str,)
        return out

    def replace(self, **changes: Any) -> LearnConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The settings as a plain JSON-ready dict."""
        return dataclasses.asdict(self)

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> LearnConfig:
        """Build from a mapping of field names (unknown names raise ``KeyError``)."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = [k for k in values if k not in names]
        if unknown:
            raise KeyError(unknown[0])
        return cls(**dict(values))
