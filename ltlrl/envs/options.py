"""Options over one agent's cell: initiation set, deterministic policy and termination, as numpy tables.

An option ``o`` of an agent is three arrays over the cell indices of a :class:`~ltlrl.envs.GridWorld`:
``initiation[c]`` (may it be chosen in cell ``c``), ``action[c]`` (the primitive action it takes in ``c``,
an index into :data:`~ltlrl.envs.grid.ACTIONS`; defined on *every* cell so that an option keeps running
after a slip) and ``terminates[c]`` (does it stop once the agent *arrives* in ``c``). Termination is only
checked on the cell reached after a step, so every option lasts at least one step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ltlrl.envs.grid import ACTIONS, UNREACHABLE, bfs_distances

__all__ = [
    "OPTION_KINDS",
    "STAY",
    "Option",
    "avoid_obstacle",
    "go_to",
    "primitive_option",
    "primitive_options",
]

#: The kinds of built-in options (used for colours in plan pictures).
OPTION_KINDS = ("primitive", "go_to", "avoid_obstacle")

#: Index of the ``stay`` action.
STAY = ACTIONS.index("stay")


def _frozen(a: np.ndarray, dtype: type) -> np.ndarray:
    out: np.ndarray = np.array(a, dtype=dtype)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Option:
    """A temporally extended action of one agent (Sutton, Precup & Singh 1999), tabulated per cell.

    Attributes
    ----------
    name : str
        ``"up"`` ... ``"stay"`` for primitives, ``"go_to(G1)"``, ``"avoid_obstacle"``.
    kind : str
        One of :data:`OPTION_KINDS`.
    initiation : bool array [C]
        Cells where the option may be chosen.
    action : int8 array [C]
        Primitive action index taken in each cell.
    terminates : bool array [C]
        Cells on arrival in which the option stops.

    References
    ----------
    R. S. Sutton, D. Precup, S. Singh. Between MDPs and semi-MDPs: a framework for temporal abstraction
    in reinforcement learning. Artificial Intelligence 112 (1999).
    """

    name: str
    kind: str
    initiation: np.ndarray
    action: np.ndarray
    terminates: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "initiation", _frozen(self.initiation, np.bool_))
        object.__setattr__(self, "action", _frozen(self.action, np.int8))
        object.__setattr__(self, "terminates", _frozen(self.terminates, np.bool_))
        n = self.initiation.shape
        if self.action.shape != n or self.terminates.shape != n or len(n) != 1:
            raise ValueError(f"option {self.name!r}: initiation, action and terminates must be [C] arrays")
        if self.kind not in OPTION_KINDS:
            raise ValueError(f"option {self.name!r}: unknown kind {self.kind!r}")
        if self.action.size and (self.action.min() < 0 or self.action.max() >= len(ACTIONS)):
            raise ValueError(f"option {self.name!r}: actions must be indices into {ACTIONS}")

    def __repr__(self) -> str:
        return f"Option({self.name!r}, kind={self.kind!r}, initiable in {int(self.initiation.sum())} cells)"


def primitive_option(action: int, n_cells: int) -> Option:
    """The one-step option of primitive ``action``: initiable everywhere, terminates after one step.

    Examples
    --------
    >>> o = primitive_option(0, 3)
    >>> o.name, o.action.tolist(), bool(o.terminates.all())
    ('up', [0, 0, 0], True)
    """
    return Option(ACTIONS[action], "primitive", np.ones(n_cells, bool),
                  np.full(n_cells, action, np.int8), np.ones(n_cells, bool))


def primitive_options(n_cells: int, actions: tuple[str, ...] = ACTIONS) -> tuple[Option, ...]:
    """One primitive option per action of ``actions`` (kept in :data:`ACTIONS` order)."""
    return tuple(primitive_option(a, n_cells) for a, name in enumerate(ACTIONS) if name in actions)


def _descend(move: np.ndarray, dist: np.ndarray, allowed: np.ndarray, where: np.ndarray,
             score: np.ndarray | None = None) -> np.ndarray:
    """Per cell of ``where``: the first action (ACTIONS order; highest ``score`` first if given) to an
    ``allowed`` neighbour one step closer (``stay`` if none, and outside ``where``), as ``int8[C]``."""
    n = move.shape[0]
    nb = move[:, :4].astype(np.intp, copy=False)
    d = np.asarray(dist, dtype=np.int64)
    closer = (nb != np.arange(n)[:, None]) & allowed[nb] & (d[nb] == d[:, None] - 1) & where[:, None]
    if score is None:
        best = np.argmax(closer, axis=1)
    else:  # scores are >= 0, so -1 never wins over a real candidate; argmax takes the first maximum
        best = np.argmax(np.where(closer, np.asarray(score, dtype=np.int64)[nb], -1), axis=1)
    out: np.ndarray = np.where(closer.any(axis=1), best, STAY).astype(np.int8)
    return out


def go_to(move: np.ndarray, obstacle: np.ndarray, region: np.ndarray, *, name: str) -> Option:
    """Shortest path to ``region`` avoiding obstacle cells and walls.

    * initiation: cells outside the region from which a region cell that is not an obstacle is reachable
      without passing through obstacles (a walk may start on an obstacle cell and leave it);
    * action: the first move (in :data:`ACTIONS` order) to a neighbour one step closer; ``stay`` in the
      region and where the region is unreachable;
    * terminates: on arrival in the region, or in a cell from which it is unreachable.

    Examples
    --------
    >>> move = np.array([[0, 0, 0, 1, 0], [1, 1, 0, 2, 1], [2, 2, 1, 2, 2]])  # a 1x3 corridor
    >>> o = go_to(move, np.zeros(3, bool), np.array([False, False, True]), name="go_to(G)")
    >>> o.initiation.tolist(), [("up", "down", "left", "right", "stay")[a] for a in o.action]
    ([True, True, False], ['right', 'right', 'stay'])
    """
    region = np.asarray(region, bool)
    obstacle = np.asarray(obstacle, bool)
    return _go_to(move, obstacle, region, bfs_distances(move, region & ~obstacle, ~obstacle), name=name)


def _go_to(move: np.ndarray, obstacle: np.ndarray, region: np.ndarray, dist: np.ndarray, *,
           name: str) -> Option:
    """:func:`go_to` given its distance map ``bfs_distances(move, region & ~obstacle, ~obstacle)``."""
    reachable = dist != UNREACHABLE
    action = _descend(move, dist, ~obstacle, reachable & ~region)
    return Option(name, "go_to", reachable & ~region, action, region | ~reachable)


def avoid_obstacle(move: np.ndarray, obstacle: np.ndarray, *, name: str = "avoid_obstacle") -> Option:
    """Step away from adjacent obstacles to the nearest *clear* cell (no obstacle orthogonally adjacent).

    Precisely: let ``d_obs(c)`` be the grid distance from ``c`` to the nearest obstacle cell. A cell is
    *clear* when it is not an obstacle and ``d_obs >= 2``.

    * initiation: cells that are not clear (next to or on an obstacle) from which a clear cell is
      reachable without passing through obstacles;
    * action: a first move of a shortest obstacle-free path to the nearest clear cell, preferring the
      neighbour with the largest ``d_obs``, then :data:`ACTIONS` order; ``stay`` elsewhere;
    * terminates: on arrival in a clear cell, or where no clear cell is reachable. So without slip it
      runs for exactly the distance to the nearest clear cell (usually one step): bounded.

    Examples
    --------
    >>> move = np.array([[0, 0, 0, 1, 0], [1, 1, 0, 2, 1], [2, 2, 1, 2, 2]])  # a 1x3 corridor "o.."
    >>> o = avoid_obstacle(move, np.array([True, False, False]))
    >>> o.initiation.tolist(), o.action.tolist(), o.terminates.tolist()
    ([True, True, False], [3, 3, 4], [False, False, True])
    """
    obstacle = np.asarray(obstacle, bool)
    n = move.shape[0]
    if not obstacle.any():
        return Option(name, "avoid_obstacle", np.zeros(n, bool), np.full(n, STAY, np.int8), np.ones(n, bool))
    d_obs = bfs_distances(move, obstacle, np.ones(n, bool))
    clear = ~obstacle & (d_obs >= 2)
    dist = bfs_distances(move, clear, ~obstacle)
    reachable = dist != UNREACHABLE
    action = _descend(move, dist, ~obstacle, reachable & ~clear, score=d_obs)
    return Option(name, "avoid_obstacle", reachable & ~clear, action, clear | ~reachable)
