"""The compiled model: integer cells and joint states, numpy tables for moves, options and labels.

Memory: ``move`` is ``C x 5`` int32 (20·C bytes); per agent ``i`` the option tables are ``C x O_i``
(action int8, initiation and termination bool: 3·C·O_i bytes); the per-cell label bits are ``n x C``
int64. The joint-state label table :meth:`GridWorld.state_labels` is materialized only on request and
costs ``8 · C**n`` bytes (e.g. 166 kB for 12x12 with two agents, 2.1 MB for 8x8 with three).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlrl.envs.grid import (
    ACTIONS,
    UNREACHABLE,
    Cell,
    GridMap,
    _grid_tables,
    _region_distances,
    _region_mask,
)
from ltlrl.envs.options import Option, _go_to, avoid_obstacle, primitive_options
from ltlrl.errors import LtlrlError, did_you_mean

if TYPE_CHECKING:
    from ltlrl.envs.scenario import Scenario

__all__ = ["MAX_MATERIALIZED_STATES", "GridWorld", "make_rng"]

#: Joint spaces up to this many states get their label table materialized by :meth:`state_labels`.
MAX_MATERIALIZED_STATES = 1 << 24


def make_rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    """The one place generators are made: pass an int, a Generator (used as is) or None (fresh entropy)."""
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def _ro(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _shared_options(grid: GridMap, names: tuple[str, ...], actions: tuple[str, ...]) -> tuple[Option, ...]:
    """The primitive options of ``actions`` then the named options, each built once per grid.

    Options are pure functions of the grid's tables and immutable, so agents and worlds of one grid share
    the objects.
    """
    cache = grid._cache
    prim: tuple[Option, ...] | None = cache.get(("primitive options", actions))
    tables = _grid_tables(grid)
    if prim is None:
        prim = cache[("primitive options", actions)] = primitive_options(len(tables.cells), actions)
    out = list(prim)
    for name in names:
        opt: Option | None = cache.get(("option", name))
        if opt is None:
            if name == "avoid_obstacle":
                opt = avoid_obstacle(tables.move, tables.obstacle)
            else:
                region = name[len("go_to("):-1]
                opt = _go_to(tables.move, tables.obstacle, _region_mask(grid, region),
                             _region_distances(grid, region, avoid_obstacles=True), name=name)
            cache[("option", name)] = opt
        out.append(opt)
    return tuple(out)


@dataclass(frozen=True, eq=False)
class GridWorld:
    """A labelled multi-agent gridworld compiled to numpy tables (immutable).

    Build it with :meth:`from_scenario`. Cells are the non-wall cells in row-major order; a joint state
    is the mixed-radix number ``sum(cells[i] * C**i)`` (agent 0 least significant).

    Examples
    --------
    >>> from ltlrl.envs import parse_scenario
    >>> sc = parse_scenario('''
    ... task = "F g1 & G !collision"
    ... map = ["1.A", ".o2"]
    ... [[agents]]
    ... name = "r1"
    ... options = ["go_to(A)", "avoid_obstacle"]
    ... [[agents]]
    ... name = "r2"
    ... [propositions]
    ... g1 = { agent = "r1", region = "A" }
    ... ''')
    >>> w = GridWorld.from_scenario(sc)
    >>> w.n_cells, w.n_joint, w.start, [o.name for o in w.options[0]]
    (6, 36, (0, 5), ['up', 'down', 'left', 'right', 'stay', 'go_to(A)', 'avoid_obstacle'])
    >>> sorted(w.label_set(w.label(w.start, (2, 2))))  # both agents arrive in A at the same time
    ['collision', 'g1']
    >>> w.decode(w.encode((4, 1)))
    (4, 1)
    """

    grid: GridMap
    agent_names: tuple[str, ...]
    cells: tuple[Cell, ...]
    start: tuple[int, ...]
    move: np.ndarray
    obstacle: np.ndarray
    options: tuple[tuple[Option, ...], ...]
    aps: tuple[str, ...]
    cell_bits: np.ndarray
    collision_bit: int
    slip: float
    actions: tuple[str, ...] = ACTIONS
    scenario: Scenario | None = None
    _cache: dict[str, Any] = field(default_factory=dict, repr=False)

    ACTIONS = ACTIONS

    def __repr__(self) -> str:
        name = self.scenario.name if self.scenario is not None else "?"
        return (f"GridWorld({name!r}, agents={self.agent_names}, cells={self.n_cells}, "
                f"joint_states={self.n_joint}, options={[len(o) for o in self.options]})")

    # ------------------------------------------------------------------------------- construction
    @classmethod
    def from_scenario(cls, scenario: Scenario, *, use_options: bool = True) -> GridWorld:
        """Compile a :class:`~ltlrl.envs.Scenario`; ``use_options=False`` keeps only primitive options."""
        grid = scenario.grid
        tables = _grid_tables(grid)
        cells, move, obstacle = tables.cells, tables.move, tables.obstacle
        n = len(cells)
        aps = scenario.aps
        bit = {p: 1 << j for j, p in enumerate(aps)}
        names = scenario.agent_names
        cell_bits = np.zeros((len(names), n), dtype=np.int64)
        for p in scenario.propositions:
            if p.kind == "obstacle":
                cell_bits[:, obstacle] |= bit[p.name]
            elif p.kind == "region":
                assert p.region is not None
                rows = range(len(names)) if p.agent is None else [names.index(p.agent)]
                for i in rows:
                    cell_bits[i, _region_mask(grid, p.region)] |= bit[p.name]
        options = tuple(_shared_options(grid, spec.options if use_options else (), scenario.actions)
                        for spec in scenario.agents)
        start = tuple(int(tables.cell_at[a.start]) for a in scenario.agents)
        return cls(grid=grid, agent_names=names, cells=cells, start=start,
                   move=move, obstacle=obstacle, options=options, aps=aps,
                   cell_bits=_ro(cell_bits), collision_bit=bit.get("collision", 0), slip=scenario.slip,
                   actions=scenario.actions, scenario=scenario)

    # ------------------------------------------------------------------------------- sizes, indexing
    @property
    def n_agents(self) -> int:
        """Number of agents ``n``."""
        return len(self.agent_names)

    @property
    def n_cells(self) -> int:
        """Number of non-wall cells ``C``."""
        return len(self.cells)

    @property
    def n_joint(self) -> int:
        """Number of joint states ``C**n``."""
        return int(self.n_cells ** self.n_agents)

    @property
    def cell_index(self) -> dict[Cell, int]:
        """``(row, col)`` -> cell index."""
        if "cell_index" not in self._cache:
            self._cache["cell_index"] = {c: i for i, c in enumerate(self.cells)}
        out: dict[Cell, int] = self._cache["cell_index"]
        return out

    @property
    def radix(self) -> np.ndarray:
        """``C**i`` per agent ``i`` (int64), for vectorized encoding: ``cells @ radix``."""
        return np.array([self.n_cells ** i for i in range(self.n_agents)], dtype=np.int64)

    def encode(self, cells: Sequence[int]) -> int:
        """Joint state index of a tuple of cell indices (agent 0 least significant)."""
        s, m = 0, 1
        for c in cells:
            s += int(c) * m
            m *= self.n_cells
        return s

    def decode(self, s: int) -> tuple[int, ...]:
        """Cell indices of joint state ``s``."""
        out = []
        s = int(s)
        for _ in range(self.n_agents):
            s, c = divmod(s, self.n_cells)
            out.append(c)
        return tuple(out)

    def encode_batch(self, cells: np.ndarray) -> np.ndarray:
        """Vectorized :meth:`encode` of ``cells[B, n]``."""
        return np.asarray(cells, dtype=np.int64) @ self.radix

    def decode_batch(self, s: np.ndarray) -> np.ndarray:
        """Vectorized :meth:`decode`: ``int64[B, n]``."""
        s = np.asarray(s, dtype=np.int64)
        return (s[:, None] // self.radix[None, :]) % self.n_cells

    def positions(self, cells: Sequence[int]) -> tuple[Cell, ...]:
        """``(row, col)`` of each agent."""
        return tuple(self.cells[int(c)] for c in cells)

    def cells_of(self, positions: Iterable[Sequence[int]]) -> tuple[int, ...]:
        """Cell indices of ``[[row, col], ...]`` (raises LtlrlError for walls / off-grid cells)."""
        out = []
        for p in positions:
            key = (int(p[0]), int(p[1]))
            if key not in self.cell_index:
                raise LtlrlError(f"position {list(key)} is not a free cell of the grid")
            out.append(self.cell_index[key])
        return tuple(out)

    # ------------------------------------------------------------------------------- options
    def option_names(self, agent: int) -> tuple[str, ...]:
        """Names of agent ``agent``'s options, in index order."""
        return tuple(o.name for o in self.options[agent])

    def option_index(self, agent: int, name: str) -> int:
        """Index of the option called ``name`` of agent ``agent`` (LtlrlError with did-you-mean)."""
        names = self.option_names(agent)
        if name not in names:
            raise LtlrlError(f"agent {self.agent_names[agent]!r} has no option {name!r}"
                             f"{did_you_mean(name, names)}; options: {', '.join(names)}")
        return names.index(name)

    def _tables(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        key = f"opt{i}"
        if key not in self._cache:
            opts = self.options[i]
            act = _ro(np.stack([o.action for o in opts], axis=1).astype(np.int8))
            init = _ro(np.stack([o.initiation for o in opts], axis=1))
            term = _ro(np.stack([o.terminates for o in opts], axis=1))
            self._cache[key] = (act, init, term)
        out: tuple[np.ndarray, np.ndarray, np.ndarray] = self._cache[key]
        return out

    def option_action(self, agent: int) -> np.ndarray:
        """``int8[C, O_i]``: primitive action of each option of ``agent`` in each cell."""
        return self._tables(agent)[0]

    def option_initiation(self, agent: int) -> np.ndarray:
        """``bool[C, O_i]``: initiation masks of ``agent``'s options."""
        return self._tables(agent)[1]

    def option_terminates(self, agent: int) -> np.ndarray:
        """``bool[C, O_i]``: termination (on arrival) of ``agent``'s options."""
        return self._tables(agent)[2]

    def initiable(self, agent: int, cell: int) -> tuple[int, ...]:
        """Indices of ``agent``'s options whose initiation set holds in ``cell``."""
        key = f"initl{agent}"
        if key not in self._cache:
            init = self.option_initiation(agent)
            self._cache[key] = tuple(tuple(int(o) for o in np.flatnonzero(init[c]))
                                     for c in range(self.n_cells))
        out: tuple[int, ...] = self._cache[key][int(cell)]
        return out

    def permissible_joint_options(self, cells: Sequence[int],
                                  active: Sequence[int | None] | None = None) -> list[tuple[int, ...]]:
        """Joint options available in ``cells``: busy agents keep ``active[i]``, idle ones (None) range
        over their initiable options. Returned in lexicographic order.

        Examples
        --------
        >>> from ltlrl.envs import load_scenario
        >>> import ltlrl, pathlib
        >>> ex = pathlib.Path(ltlrl.__file__).resolve().parent.parent / "examples"
        >>> w = GridWorld.from_scenario(load_scenario(ex / "reach_avoid_3x3.toml"))
        >>> len(w.permissible_joint_options(w.start, (None, 4)))  # agent 2 keeps "stay"
        7
        """
        if active is None:
            active = (None,) * self.n_agents
        choices = [(a,) if a is not None else self.initiable(i, c)
                   for i, (c, a) in enumerate(zip(cells, active, strict=True))]
        return list(itertools.product(*choices))

    def option_step_actions(self, cells: Sequence[int], joint_option: Sequence[int]) -> tuple[int, ...]:
        """Primitive action of each agent's option in its cell."""
        return tuple(int(self.option_action(i)[int(c), int(o)]) for i, (c, o) in
                     enumerate(zip(cells, joint_option, strict=True)))

    def terminated(self, cells: Sequence[int], joint_option: Sequence[int]) -> tuple[bool, ...]:
        """Whether each agent's option terminates on arrival in ``cells``."""
        return tuple(bool(self.option_terminates(i)[int(c), int(o)]) for i, (c, o) in
                     enumerate(zip(cells, joint_option, strict=True)))

    # ------------------------------------------------------------------------------- labels
    def label(self, prev_cells: Sequence[int], cells: Sequence[int]) -> int:
        """Bitmask over :attr:`aps` of the step ``prev_cells -> cells`` (bit j <=> ``aps[j]`` holds).

        ``collision`` holds when two agents share a cell in ``cells`` or swap cells in this step.
        ``label(s, s)`` is the label of a state by itself (used for the initial letter).
        """
        table: list[list[int]] | None = self._cache.get("cell_bits_rows")
        if table is None:  # plain ints: indexing lists is several times faster than numpy scalars
            table = self._cache["cell_bits_rows"] = self.cell_bits.tolist()
        bits = 0
        for i, c in enumerate(cells):
            bits |= table[i][int(c)]
        n = len(cells)
        for i in range(n):
            for j in range(i + 1, n):
                if cells[i] == cells[j] or (cells[i] == prev_cells[j] and cells[j] == prev_cells[i]):
                    return bits | self.collision_bit
        return bits

    def labels(self, prev: np.ndarray, cur: np.ndarray) -> np.ndarray:
        """Vectorized :meth:`label`: ``prev[B, n], cur[B, n] -> int64[B]``."""
        same = prev is cur  # labels of states by themselves: a swap is then a meeting, skip that test
        prev = np.asarray(prev, dtype=np.int64)
        cur = np.asarray(cur, dtype=np.int64)
        n = self.n_agents
        bits = np.zeros(cur.shape[0], dtype=np.int64)
        for i in range(n):
            bits |= self.cell_bits[i, cur[:, i]]
        if n > 1 and self.collision_bit:
            hit = np.zeros(cur.shape[0], dtype=bool)
            for i in range(n):
                for j in range(i + 1, n):
                    hit |= cur[:, i] == cur[:, j]
                    if not same:
                        hit |= (cur[:, i] == prev[:, j]) & (cur[:, j] == prev[:, i])
            bits |= np.where(hit, self.collision_bit, 0)
        return bits

    def state_labels(self) -> np.ndarray:
        """``int64[n_joint]``: label of each joint state by itself (no swaps), materialized lazily.

        Costs ``8 * n_joint`` bytes; refused above :data:`MAX_MATERIALIZED_STATES` (use :meth:`labels`).
        """
        if "state_labels" not in self._cache:
            if self.n_joint > MAX_MATERIALIZED_STATES:
                raise LtlrlError(f"{self.n_joint} joint states are too many to tabulate labels "
                                 f"(limit {MAX_MATERIALIZED_STATES}); use GridWorld.labels on batches")
            cur = self.decode_batch(np.arange(self.n_joint, dtype=np.int64))
            self._cache["state_labels"] = _ro(self.labels(cur, cur))
        out: np.ndarray = self._cache["state_labels"]
        return out

    def label_set(self, bits: int) -> frozenset[str]:
        """The set of proposition names of bitmask ``bits`` (memoized)."""
        memo: dict[int, frozenset[str]] = self._cache.setdefault("label_sets", {})
        key = int(bits)
        out = memo.get(key)
        if out is None:
            out = memo[key] = frozenset(p for j, p in enumerate(self.aps) if (key >> j) & 1)
        return out

    def label_bits(self, props: Iterable[str]) -> int:
        """Bitmask of a set of proposition names (inverse of :meth:`label_set`)."""
        out = 0
        for p in props:
            out |= 1 << self.aps.index(p)
        return out

    # ------------------------------------------------------------------------------- dynamics
    def agent_outcomes(self, cell: int, action: int) -> list[tuple[float, int]]:
        """Distribution of one agent's next cell: ``(1 - slip)`` intended, ``slip / 4`` each orthogonal
        move (a move into a wall or off the grid stays). Equal outcomes merged; sorted by cell."""
        dist: dict[int, float] = {}
        intended = int(self.move[int(cell), int(action)])
        dist[intended] = 1.0 - self.slip
        if self.slip > 0.0:
            for a in range(4):
                d = int(self.move[int(cell), a])
                dist[d] = dist.get(d, 0.0) + self.slip / 4.0
        return sorted(((p, c) for c, p in dist.items() if p > 0.0), key=lambda t: t[1])

    def step_distribution(self, cells: Sequence[int],
                          actions: Sequence[int]) -> list[tuple[float, tuple[int, ...]]]:
        """Joint outcome distribution of primitive ``actions`` in ``cells`` (agents slip independently).

        Probabilities sum to 1; a single outcome with probability 1.0 when ``slip == 0``.
        """
        per_agent = [self.agent_outcomes(c, a) for c, a in zip(cells, actions, strict=True)]
        out = []
        for combo in itertools.product(*per_agent):
            p = 1.0
            for q, _ in combo:
                p *= q
            out.append((p, tuple(c for _, c in combo)))
        return out

    def step(self, cells: Sequence[int], actions: Sequence[int],
             rng: np.random.Generator | None = None) -> tuple[int, ...]:
        """Sample next cells (deterministic without slip; ``rng`` needed when ``slip > 0``)."""
        if self.slip == 0.0:
            return tuple(int(self.move[int(c), int(a)]) for c, a in zip(cells, actions, strict=True))
        if rng is None:
            raise LtlrlError("GridWorld.step needs rng when slip > 0")
        out = []
        for c, a in zip(cells, actions, strict=True):
            if rng.random() < self.slip:
                a = int(rng.integers(4))
            out.append(int(self.move[int(c), int(a)]))
        return tuple(out)

    def step_batch(self, cells: np.ndarray, actions: np.ndarray,
                   rng: np.random.Generator | None = None) -> np.ndarray:
        """Vectorized :meth:`step` over ``cells[B, n], actions[B, n]`` (array lookups only)."""
        cells = np.asarray(cells, dtype=np.int64)
        actions = np.asarray(actions, dtype=np.int64)
        if self.slip > 0.0:
            if rng is None:
                raise LtlrlError("GridWorld.step_batch needs rng when slip > 0")
            slipped = rng.random(actions.shape) < self.slip
            actions = np.where(slipped, rng.integers(4, size=actions.shape), actions)
        return self.move[cells, actions]

    def free_path_length(self, agent: int, region: str, *, avoid_obstacles: bool) -> int | None:
        """Shortest number of steps from ``agent``'s start to ``region`` (None if unreachable)."""
        d = int(_region_distances(self.grid, region, avoid_obstacles=avoid_obstacles)[self.start[agent]])
        return None if d == UNREACHABLE else d

    def _repr_svg_(self) -> str | None:
        """SVG for Jupyter; None (IPython then shows the text) when matplotlib or dot is missing."""
        from ltlrl.render.notebook import svg_of

        return svg_of(self)
