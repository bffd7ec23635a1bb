"""The static grid: an ASCII map of walls, obstacle cells and named regions, and the primitive actions."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "ACTIONS",
    "FREE",
    "MAP_LEGEND",
    "OBSTACLE",
    "OFFSETS",
    "UNREACHABLE",
    "WALL",
    "Cell",
    "GridMap",
    "bfs_distances",
]

#: A cell of the grid, ``(row, column)``, row 0 at the top.
Cell = tuple[int, int]

#: The primitive actions, in the order used by every table (``move[:, a]``, option indices).
ACTIONS: tuple[str, ...] = ("up", "down", "left", "right", "stay")

#: ``(d_row, d_col)`` of each action in :data:`ACTIONS`.
OFFSETS: tuple[tuple[int, int], ...] = ((-1, 0), (1, 0), (0, -1), (0, 1), (0, 0))

FREE = "."
WALL = "#"
OBSTACLE = "o"

#: What each map character means (letters and digits are free cells with extra meaning).
MAP_LEGEND: Mapping[str, str] = {
    FREE: "free cell",
    WALL: "wall (cannot be entered)",
    OBSTACLE: "obstacle cell (can be entered; the task usually forbids it)",
    "A-Z": "free cell belonging to the region named by the letter (rename in [regions])",
    "1-9": "free cell where agent k (1-based, in [[agents]] order) starts",
}

#: Distance value used for "cannot reach".
UNREACHABLE = np.iinfo(np.int32).max


@dataclass(frozen=True)
class GridMap:
    """An immutable rectangular grid.

    Attributes
    ----------
    rows : tuple of str
        The ASCII map as written in the scenario file.
    walls, obstacles : frozenset of Cell
        Wall cells (never entered) and obstacle cells (enterable, labelled ``obs``).
    region_cells : tuple of (name, tuple of Cell)
        The named regions, sorted by name.

    Examples
    --------
    >>> g = GridMap.from_rows(["..A", ".#o"])
    >>> g.height, g.width, sorted(g.obstacles), g.regions["A"]
    (2, 3, [(1, 2)], frozenset({(0, 2)}))
    >>> g.is_wall((1, 1)), g.is_wall((5, 0)), g.is_wall((0, 0))
    (True, True, False)
    """

    rows: tuple[str, ...]
    walls: frozenset[Cell]
    obstacles: frozenset[Cell]
    region_cells: tuple[tuple[str, tuple[Cell, ...]], ...] = ()
    _regions: dict[str, frozenset[Cell]] = field(default_factory=dict, init=False, repr=False,
                                                  compare=False, hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_regions", {n: frozenset(c) for n, c in self.region_cells})

    @classmethod
    def from_rows(cls, rows: Iterable[str], regions: Mapping[str, Iterable[Cell]] | None = None) -> GridMap:
        """Build from map rows (legend :data:`MAP_LEGEND`); letters become regions unless ``regions`` given.

        No validation beyond the legend; :func:`ltlrl.envs.parse_scenario` gives located errors.
        """
        rows_t = tuple(rows)
        walls: set[Cell] = set()
        obstacles: set[Cell] = set()
        letters: dict[str, list[Cell]] = {}
        for r, row in enumerate(rows_t):
            for c, ch in enumerate(row):
                if ch == WALL:
                    walls.add((r, c))
                elif ch == OBSTACLE:
                    obstacles.add((r, c))
                elif ch.isalpha() and ch.isupper():
                    letters.setdefault(ch, []).append((r, c))
        reg = {k: tuple(v) for k, v in letters.items()} if regions is None else {
            k: tuple(v) for k, v in regions.items()}
        return cls(rows_t, frozenset(walls), frozenset(obstacles),
                   tuple(sorted((k, tuple(sorted(v))) for k, v in reg.items())))

    @property
    def height(self) -> int:
        """Number of rows."""
        return len(self.rows)

    @property
    def width(self) -> int:
        """Number of columns."""
        return len(self.rows[0]) if self.rows else 0

    @property
    def regions(self) -> Mapping[str, frozenset[Cell]]:
        """Region name -> its cells."""
        return self._regions

    def in_bounds(self, cell: Cell) -> bool:
        """True when ``cell`` lies on the grid."""
        return 0 <= cell[0] < self.height and 0 <= cell[1] < self.width

    def is_wall(self, cell: Cell) -> bool:
        """True for wall cells and cells off the grid."""
        return not self.in_bounds(cell) or cell in self.walls

    def free_cells(self) -> tuple[Cell, ...]:
        """All non-wall cells, row-major (the cell indexing of :class:`~ltlrl.envs.GridWorld`)."""
        return tuple((r, c) for r in range(self.height) for c in range(self.width)
                     if (r, c) not in self.walls)

    def neighbour(self, cell: Cell, action: int) -> Cell:
        """The cell reached by primitive ``action`` (index into :data:`ACTIONS`); walls/borders: stay."""
        dr, dc = OFFSETS[action]
        nxt = (cell[0] + dr, cell[1] + dc)
        return cell if self.is_wall(nxt) else nxt


def bfs_distances(move: np.ndarray, sources: np.ndarray, passable: np.ndarray) -> np.ndarray:
    """Shortest step counts to the nearest source cell, moving only through ``passable`` cells.

    Parameters
    ----------
    move : int array [C, 5]
        Next cell per (cell, action).
    sources : bool array [C]
        Target cells (distance 0). Sources need not be passable.
    passable : bool array [C]
        Cells a path may pass through (the first cell of a path, where the walk starts, may be any cell:
        see Notes).

    Returns
    -------
    int32 array [C]
        Distance of each cell (``UNREACHABLE`` where no path exists). A non-passable, non-source cell
        gets ``1 + min`` over its passable (or source) neighbours, so a walk may *start* there.

    Examples
    --------
    >>> move = np.array([[0, 0, 0, 1, 0], [1, 1, 0, 2, 1], [2, 2, 1, 2, 2]])  # a 1x3 corridor
    >>> bfs_distances(move, np.array([False, False, True]), np.array([True, False, True])).tolist()
    [2147483647, 1, 0]
    """
    n = move.shape[0]
    dist = np.full(n, UNREACHABLE, dtype=np.int64)
    # reverse adjacency: predecessors of each cell
    preds: list[list[int]] = [[] for _ in range(n)]
    for c in range(n):
        for a in range(4):
            d = int(move[c, a])
            if d != c:
                preds[d].append(c)
    queue: deque[int] = deque()
    for src in np.flatnonzero(sources):
        dist[src] = 0
        queue.append(int(src))
    while queue:
        c = queue.popleft()
        for p in preds[c]:
            if dist[p] == UNREACHABLE and (passable[p] or sources[p]):
                dist[p] = dist[c] + 1
                queue.append(p)
    # walks may start on a non-passable cell and leave it in one step
    for c in range(n):
        if dist[c] == UNREACHABLE and not passable[c]:
            best: int = min((int(dist[move[c, a]]) for a in range(4) if move[c, a] != c
                        and (passable[move[c, a]] or sources[move[c, a]])), default=UNREACHABLE)
            if best != UNREACHABLE:
                dist[c] = best + 1
    return dist.astype(np.int32)
