"""Reward shaping from automaton progress: potential-based (keeps optimal policies), the paper's, or none.

Three members share one small interface, :class:`Shaping`: ``reward(q, q_next, k)`` for one transition
of the automaton from ``q`` to ``q_next`` that took ``k >= 1`` time steps (a primitive action: ``k = 1``;
an option: its duration), and ``rewards(q, q_next, k)`` for whole arrays of them (replay batches).
The shaping reward is *added* to the environment reward by the learner.

- :class:`PotentialShaping` (the default): ``F = gamma**k * Phi(q_next) - Phi(q)``. Optimal policies of
  the shaped (S)MDP are exactly those of the unshaped one (Ng, Harada & Russell 1999; the SMDP form
  discounts the next potential by ``gamma**k``). ``Phi(q) = scale * level(q)`` by default.
- :class:`PaperShaping`: ``scale * level(q_next)`` on every arrival, the reward of the LCgMQL paper
  (scale 50, gamma 0.9), kept to reproduce its results. It can change the optimal policy: see
  ``docs/shaping.md`` for a worked example in which it makes the agent loiter at a level.
- :class:`NoShaping`: always 0.

Dead automaton states (progress level ``None``: acceptance is unreachable) end the episode in the learner,
which then adds ``LearnConfig.dead_penalty``. For potential shaping a dead state is a *terminal* state and
gets the terminal convention ``Phi = 0`` (the invariance theorem needs a fixed terminal potential), so a
transition into it is shaped ``-Phi(q)``; the shaping neither rewards nor discourages dying, the dead
penalty does.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from ltlrl.config import SHAPINGS
from ltlrl.errors import did_you_mean

if TYPE_CHECKING:
    from ltlrl.config import LearnConfig

__all__ = [
    "NoShaping",
    "PaperShaping",
    "PotentialShaping",
    "Shaping",
    "dead_states",
    "make_shaping",
    "potential_from_distance",
    "potential_from_levels",
    "shaping_from_config",
]

Levels = Mapping[int, int | None]


@runtime_checkable
class Shaping(Protocol):
    """The shaping interface: a reward for an automaton transition ``q -> q_next`` lasting ``k`` steps.

    ``terminal=True`` marks a transition after which the episode *ends* (not a truncation by the episode
    length: the learner bootstraps there, so it is not terminal). Dead automaton states are always
    treated as terminal.
    """

    def reward(self, q: int, q_next: int, k: int = 1, *, terminal: bool = False) -> float:
        """The shaping reward of one transition."""
        ...

    def rewards(self, q: npt.ArrayLike, q_next: npt.ArrayLike, k: npt.ArrayLike = 1, *,
                terminal: npt.ArrayLike | None = None) -> npt.NDArray[np.float64]:
        """The shaping rewards of arrays of transitions (broadcast together), without Python loops."""
        ...


# ---------------------------------------------------------------------------------------------------------
# validation helpers

def _check_gamma(gamma: float) -> float:
    if not (isinstance(gamma, int | float) and 0.0 < float(gamma) < 1.0):
        raise ValueError(f"gamma must be a number in (0, 1), got {gamma!r}")
    return float(gamma)


def _check_scale(scale: float) -> float:
    if not (isinstance(scale, int | float) and math.isfinite(scale)):
        raise ValueError(f"scale must be a finite number, got {scale!r}")
    return float(scale)


def _check_states(mapping: Levels, what: str) -> int:
    """Keys must be exactly the automaton states 0..n-1; return n."""
    keys = sorted(mapping)
    n = len(keys)
    if n == 0:
        raise ValueError(f"{what} is empty: expected a value for every automaton state 0..n-1")
    if keys != list(range(n)):
        missing = sorted(set(range(max(keys) + 1)) - set(keys))[:5]
        raise ValueError(f"{what} must have the automaton states 0..{n - 1} as keys, got {keys[:10]}"
                         + (f" (missing {missing})" if missing else ""))
    for q in keys:
        v = mapping[q]
        if v is not None and (isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0):
            raise ValueError(f"{what}[{q}] must be a non-negative integer or None (dead), got {v!r}")
    return n


def _check_index(q: int, n: int, name: str) -> None:
    if not 0 <= q < n:
        raise ValueError(f"{name} = {q} is not an automaton state (expected 0..{n - 1})")


def _check_k(k: int) -> None:
    if k < 1:
        raise ValueError(f"k (the duration of the transition) must be >= 1, got {k}")


def _arrays(q: npt.ArrayLike, q_next: npt.ArrayLike, k: npt.ArrayLike, n: int
            ) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp], npt.NDArray[np.int64]]:
    qa = np.asarray(q, dtype=np.intp)
    qn = np.asarray(q_next, dtype=np.intp)
    ka = np.asarray(k, dtype=np.int64)
    if qa.size and (qa.min() < 0 or qa.max() >= n):
        raise ValueError(f"q holds values outside the automaton states 0..{n - 1}")
    if qn.size and (qn.min() < 0 or qn.max() >= n):
        raise ValueError(f"q_next holds values outside the automaton states 0..{n - 1}")
    if ka.size and ka.min() < 1:
        raise ValueError("k (the durations of the transitions) must be >= 1")
    return qa, qn, ka


# ---------------------------------------------------------------------------------------------------------
# potentials

def dead_states(levels: Levels) -> frozenset[int]:
    """The automaton states whose level (or distance) is ``None``: acceptance is unreachable from them.

    Examples
    --------
    >>> sorted(dead_states({0: 0, 1: None, 2: 1}))
    [1]
    """
    return frozenset(q for q, v in levels.items() if v is None)


def potential_from_levels(levels: Levels, *, scale: float = 1.0) -> tuple[float, ...]:
    """The potential ``Phi(q) = scale * level(q)``, with ``Phi = 0`` on dead states (level ``None``).

    Parameters
    ----------
    levels : Mapping[int, int | None]
        Progress level of every automaton state ``0..n-1`` (``ltlrl.automata.progress_levels``), growing
        toward acceptance; ``None`` for dead states.
    scale : float, keyword-only
        Multiplier (``LearnConfig.shaping_scale``). Does not change optimal policies, only how loud the
        shaping is compared with the task rewards.

    Returns
    -------
    tuple of float
        ``Phi`` indexed by automaton state.

    Examples
    --------
    >>> potential_from_levels({0: 0, 1: 1, 2: 2, 3: None}, scale=0.5)
    (0.0, 0.5, 1.0, 0.0)
    """
    n = _check_states(levels, "levels")
    s = _check_scale(scale)
    return tuple(0.0 if levels[q] is None else s * float(levels[q]) for q in range(n))  # type: ignore[arg-type]


def potential_from_distance(distance: Levels, *, scale: float = 1.0) -> tuple[float, ...]:
    """The potential ``Phi(q) = -scale * distance(q)`` to acceptance, with ``Phi = 0`` on dead states.

    An alternative to :func:`potential_from_levels` (``ltlrl.automata.distance_to_acceptance`` gives the
    fewest automaton edges to a state on an accepting cycle). Potentials are ``<= 0`` here, so by the
    terminal convention entering a dead state is shaped ``-Phi(q) >= 0``: a small *bonus*, which the
    invariance theorem makes harmless for the optimal policy, and which ``LearnConfig.dead_penalty``
    outweighs in practice when it is larger in size than ``scale * max distance``.

    Examples
    --------
    >>> potential_from_distance({0: 2, 1: 1, 2: 0, 3: None}, scale=1.0)
    (-2.0, -1.0, -0.0, 0.0)
    """
    n = _check_states(distance, "distance")
    s = _check_scale(scale)
    return tuple(0.0 if distance[q] is None else -s * float(distance[q]) for q in range(n))  # type: ignore[arg-type]


# ---------------------------------------------------------------------------------------------------------
# the three members

@dataclass(frozen=True, kw_only=True)
class PotentialShaping:
    """Potential-based shaping ``F = gamma**k * Phi(q_next) - Phi(q)``, which keeps optimal policies.

    Along any trajectory the shaping rewards telescope: their discounted sum is
    ``gamma**T * Phi(q_T) - Phi(q_0)``, which does not depend on the actions taken in between, so every
    optimal Q-value moves by the same ``-Phi(q)`` in a state and the best actions stay the best
    (Ng, Harada & Russell 1999). With options the discount over a transition of ``k`` steps is
    ``gamma**k``, so that is the factor on ``Phi(q_next)``.

    Terminal convention: after a terminal transition there is no future, ``Phi(terminal) = 0`` and the
    shaping is ``-Phi(q)``. Dead states (``dead``) are always terminal (the learner ends the episode and adds
    ``LearnConfig.dead_penalty``): their entries in ``potential`` are ignored and taken as 0.

    Parameters
    ----------
    potential : tuple of float
        ``Phi`` per automaton state ``0..n-1`` (for instance :func:`potential_from_levels`).
    gamma : float
        Discount per time step, in (0, 1); must be the learner's.
    dead : frozenset of int
        Dead automaton states (terminal).

    Examples
    --------
    >>> sh = PotentialShaping(potential=(0.0, 1.0, 2.0), gamma=0.5, dead=frozenset())
    >>> sh.reward(0, 1)                 # 0.5 * 1 - 0
    0.5
    >>> sh.reward(1, 2, 2)              # an option of 2 steps: 0.25 * 2 - 1
    -0.5
    >>> sh.reward(1, 1, terminal=True)  # the episode ends: -Phi(q)
    -1.0
    >>> sh.rewards([0, 1, 2], [1, 2, 2], [1, 2, 1]).tolist()
    [0.5, -0.5, -1.0]

    References
    ----------
    A. Y. Ng, D. Harada, S. Russell. Policy invariance under reward transformations: theory and
    application to reward shaping. ICML 1999.
    """

    potential: tuple[float, ...]
    gamma: float
    dead: frozenset[int] = frozenset()
    _phi: npt.NDArray[np.float64] = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        pot = tuple(float(v) for v in self.potential)
        if not pot:
            raise ValueError("potential is empty: expected one value per automaton state")
        bad = [q for q, v in enumerate(pot) if not math.isfinite(v)]
        if bad:
            raise ValueError(f"potential[{bad[0]}] = {pot[bad[0]]} is not finite")
        object.__setattr__(self, "potential", pot)
        object.__setattr__(self, "gamma", _check_gamma(self.gamma))
        dead = frozenset(int(q) for q in self.dead)
        for q in sorted(dead):
            _check_index(q, len(pot), "dead state")
        object.__setattr__(self, "dead", dead)
        phi = np.array(pot, dtype=np.float64)
        phi[sorted(dead)] = 0.0
        phi.setflags(write=False)
        object.__setattr__(self, "_phi", phi)

    @property
    def phi(self) -> npt.NDArray[np.float64]:
        """The effective potential per automaton state (read-only; 0 on dead states)."""
        return self._phi

    def reward(self, q: int, q_next: int, k: int = 1, *, terminal: bool = False) -> float:
        """``gamma**k * Phi(q_next) - Phi(q)``; ``-Phi(q)`` when terminal or ``q_next`` is dead."""
        n = len(self._phi)
        _check_index(q, n, "q")
        _check_index(q_next, n, "q_next")
        _check_k(k)
        nxt = 0.0 if terminal else float(self._phi[q_next])
        return self.gamma ** k * nxt - float(self._phi[q])

    def rewards(self, q: npt.ArrayLike, q_next: npt.ArrayLike, k: npt.ArrayLike = 1, *,
                terminal: npt.ArrayLike | None = None) -> npt.NDArray[np.float64]:
        """Vectorized :meth:`reward` (arrays broadcast together)."""
        qa, qn, ka = _arrays(q, q_next, k, len(self._phi))
        nxt = self._phi[qn]
        if terminal is not None:
            nxt = np.where(np.asarray(terminal, dtype=bool), 0.0, nxt)
        out: npt.NDArray[np.float64] = np.power(self.gamma, ka) * nxt - self._phi[qa]
        return out


@dataclass(frozen=True, kw_only=True)
class PaperShaping:
    """The paper's shaping: ``scale * level(q_next)`` on every arrival, whatever ``k`` (0 if dead).

    Kept to reproduce the LCgMQL paper (scale 50, gamma 0.9). It is *not* potential-based and can change
    the optimal policy: an agent may prefer to stay at a level, collecting ``scale * level`` every step,
    to making progress whose reward comes once or later (``docs/shaping.md`` gives a worked example).

    Parameters
    ----------
    levels : tuple of (int or None)
        Progress level per automaton state ``0..n-1``; ``None`` for dead states.
    scale : float
        Reward per level (the paper: 50).

    Examples
    --------
    >>> sh = PaperShaping(levels=(0, 1, 2, None), scale=50.0)
    >>> sh.reward(0, 1), sh.reward(1, 1, 7), sh.reward(1, 3)
    (50.0, 50.0, 0.0)
    >>> sh.rewards([0, 1, 2], [1, 2, 2]).tolist()
    [50.0, 100.0, 100.0]
    """

    levels: tuple[int | None, ...]
    scale: float = 50.0
    _lvl: npt.NDArray[np.float64] = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        levels = tuple(self.levels)
        _check_states(dict(enumerate(levels)), "levels")
        object.__setattr__(self, "levels", tuple(None if v is None else int(v) for v in levels))
        object.__setattr__(self, "scale", _check_scale(self.scale))
        lvl = np.array([0.0 if v is None else float(v) for v in levels], dtype=np.float64) * self.scale
        lvl.setflags(write=False)
        object.__setattr__(self, "_lvl", lvl)

    def reward(self, q: int, q_next: int, k: int = 1, *, terminal: bool = False) -> float:
        """``scale * level(q_next)`` (0 for a dead ``q_next``); ``q``, ``k`` and ``terminal`` are unused."""
        n = len(self._lvl)
        _check_index(q, n, "q")
        _check_index(q_next, n, "q_next")
        _check_k(k)
        return float(self._lvl[q_next])

    def rewards(self, q: npt.ArrayLike, q_next: npt.ArrayLike, k: npt.ArrayLike = 1, *,
                terminal: npt.ArrayLike | None = None) -> npt.NDArray[np.float64]:
        """Vectorized :meth:`reward` (arrays broadcast together)."""
        qa, qn, ka = _arrays(q, q_next, k, len(self._lvl))
        out: npt.NDArray[np.float64] = np.broadcast_to(self._lvl[qn], np.broadcast_shapes(
            qa.shape, qn.shape, ka.shape)).astype(np.float64)
        return out


@dataclass(frozen=True)
class NoShaping:
    """No shaping: always 0.

    Examples
    --------
    >>> NoShaping().reward(0, 1, 3)
    0.0
    >>> NoShaping().rewards([0, 1], [1, 1]).tolist()
    [0.0, 0.0]
    """

    def reward(self, q: int, q_next: int, k: int = 1, *, terminal: bool = False) -> float:
        """Always 0."""
        _check_k(k)
        return 0.0

    def rewards(self, q: npt.ArrayLike, q_next: npt.ArrayLike, k: npt.ArrayLike = 1, *,
                terminal: npt.ArrayLike | None = None) -> npt.NDArray[np.float64]:
        """Zeros of the broadcast shape of the arguments."""
        shape = np.broadcast_shapes(np.shape(q), np.shape(q_next), np.shape(k))
        return np.zeros(shape, dtype=np.float64)


# ---------------------------------------------------------------------------------------------------------
# factory

def make_shaping(kind: str, levels: Levels, *, gamma: float, scale: float,
                 distance: Levels | None = None) -> PotentialShaping | PaperShaping | NoShaping:
    """Build the shaping named ``kind`` (one of ``ltlrl.config.SHAPINGS``) from progress levels.

    Parameters
    ----------
    kind : str
        ``"potential"`` (``Phi = scale * level``), ``"paper"`` (``scale * level(q_next)``) or ``"none"``.
    levels : Mapping[int, int | None]
        Progress level of every automaton state ``0..n-1``; ``None`` marks dead states.
    gamma : float, keyword-only
        Discount per time step, in (0, 1) (used by ``"potential"``).
    scale : float, keyword-only
        ``LearnConfig.shaping_scale``.
    distance : Mapping[int, int | None], optional, keyword-only
        For ``"potential"`` only: use ``Phi = -scale * distance`` (:func:`potential_from_distance`)
        instead of the levels. States dead in either mapping are dead.

    Returns
    -------
    PotentialShaping or PaperShaping or NoShaping

    Raises
    ------
    ValueError
        Unknown ``kind`` (the message lists the choices, with a "did you mean"), levels not keyed by
        ``0..n-1``, ``gamma`` outside (0, 1), a non-finite ``scale``.

    Examples
    --------
    >>> levels = {0: 0, 1: 1, 2: 2, 3: None}
    >>> make_shaping("potential", levels, gamma=0.9, scale=1.0).reward(0, 1)
    0.9
    >>> make_shaping("paper", levels, gamma=0.9, scale=50.0).reward(0, 2)
    100.0
    >>> make_shaping("none", levels, gamma=0.9, scale=50.0)
    NoShaping()
    >>> make_shaping("potentail", levels, gamma=0.9, scale=1.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: unknown shaping 'potentail' (did you mean 'potential'?); expected one of: potential, ...
    """
    if kind not in SHAPINGS:
        raise ValueError(f"unknown shaping {kind!r}{did_you_mean(str(kind), SHAPINGS)}; "
                         f"expected one of: {', '.join(SHAPINGS)}")
    n = _check_states(levels, "levels")
    if kind == "none":
        _check_gamma(gamma)
        return NoShaping()
    if kind == "paper":
        _check_gamma(gamma)
        return PaperShaping(levels=tuple(levels[q] for q in range(n)), scale=scale)
    dead = dead_states(levels)
    if distance is None:
        potential = potential_from_levels(levels, scale=scale)
    else:
        if _check_states(distance, "distance") != n:
            raise ValueError(f"distance has {len(distance)} automaton states, levels has {n}")
        potential = potential_from_distance(distance, scale=scale)
        dead |= dead_states(distance)
    return PotentialShaping(potential=potential, gamma=gamma, dead=dead)


def shaping_from_config(config: LearnConfig, levels: Levels, *, distance: Levels | None = None
                        ) -> PotentialShaping | PaperShaping | NoShaping:
    """:func:`make_shaping` with ``kind``, ``gamma`` and ``scale`` taken from a ``LearnConfig``.

    Examples
    --------
    >>> from ltlrl.config import LearnConfig
    >>> shaping_from_config(LearnConfig(shaping="paper", shaping_scale=50.0), {0: 0, 1: 1})
    PaperShaping(levels=(0, 1), scale=50.0)
    """
    return make_shaping(config.shaping, levels, gamma=config.gamma, scale=config.shaping_scale,
                        distance=distance)
