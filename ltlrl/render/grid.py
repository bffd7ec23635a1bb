"""Pictures of scenarios and plans: ASCII for terminals and doctests, PNG/SVG/PDF via matplotlib (Agg).

A map (:func:`scenario_figure`) shows walls (dark grey), obstacle cells (hatched, ``obs``), regions
labelled with the propositions that hold there and tinted in the colour of the robot they belong to,
the robots (numbered discs in their colours) at their start cells, the task under the title, and a
legend. A plan (:func:`plan_figure`) adds each robot's path in the robot's colour, the kind of option
that made a step as the line style (``go_to`` solid, primitive actions dashed, ``avoid_obstacle``
dotted), the arrival time of every step, the waits (``wait t=0–4``), the loop of a lasso (``↻``) and
marks on cells (:class:`CellMark`: the ✗ of a counterexample at the cell and time where it fails, the ↻
where a violating loop starts). Plan labels never overlap (each takes the first free spot along its
arrow; where paths crowd some step numbers are left out, and the legend says so), and big grids are
drawn with smaller cells so that a picture is at most :data:`MAX_PICTURE_WIDTH_IN` inches (1240 pixels)
wide: it fits a screen or a projector.

The SVG elements carry ids the step-through page (:mod:`ltlrl.render.page`) moves and highlights:
``cell-R-C`` (every cell), ``robot-I`` and ``robot-I-label`` (robot ``I``'s disc and number),
``mark-K`` (the ``K``-th mark).
"""

from __future__ import annotations

import io
import os
import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltlrl._io import atomic_write_bytes
from ltlrl._style import VIOLATION, robot_colour
from ltlrl.envs.ascii import scene_parts, to_ascii
from ltlrl.envs.grid import ACTIONS, Cell, GridMap
from ltlrl.envs.scenario import Scenario
from ltlrl.envs.world import GridWorld
from ltlrl.errors import DependencyNotInstalled, LtlrlError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "KIND_LINESTYLES",
    "PICTURE_FORMATS",
    "CellMark",
    "draw_plan",
    "draw_scenario",
    "option_kind",
    "plan_figure",
    "region_legend",
    "scenario_figure",
    "slip_marks",
    "to_ascii",
]

#: File suffixes matplotlib writes here.
PICTURE_FORMATS = ("png", "svg", "pdf")

#: Line style per option kind (the colour is the robot's).
KIND_LINESTYLES: Mapping[str, Any] = {
    "go_to": "-",
    "primitive": (0, (4, 2)),
    "avoid_obstacle": (0, (1, 1.5)),
    "unknown": "-",
}
_KIND_NAMES = {"go_to": "go_to option", "primitive": "primitive action", "avoid_obstacle": "avoid_obstacle",
               "unknown": "(no option recorded)"}

_WALL = "#3a3a3a"
_OBSTACLE_FACE, _OBSTACLE_EDGE = "#f2c6b4", "#a0522d"
_SHARED_REGION = "#d9d9d9"  # a region whose propositions belong to no single robot


@dataclass(frozen=True)
class CellMark:
    """A mark on a cell: ``symbol`` (✗ by default) in ``colour``, with a short ``note`` under it.

    ``legend`` is the mark's entry in the legend (marks with the same legend text share one entry).
    Other pictures can mark cells the same way (a slip's outcome, a cell's probability).

    Examples
    --------
    >>> CellMark((1, 1), note="t=2").symbol
    '✗'
    """

    cell: Cell
    symbol: str = "✗"
    note: str = ""
    colour: str = VIOLATION
    legend: str = "✗ where the run fails"


#: The colour of the cells where a slip can make success impossible.
SLIP_RISK = "#d98c00"


def slip_marks(risk: Sequence[Mapping[str, Any]]) -> list[CellMark]:
    """Marks ``⚠`` on the cells of a slippery policy's most likely run where a slip can make success
    impossible (the ``risk`` entries of the slippery planner or learner: ``{"t", "p_fail", "cells"}``);
    a cell met several times keeps its largest risk.

    Examples
    --------
    >>> [(m.cell, m.note) for m in slip_marks([{"t": 3, "p_fail": 0.025, "cells": [[1, 2]]}])]
    [((1, 2), 'slip 2.5%')]
    """
    worst: dict[tuple[int, int], float] = {}
    for r in risk:
        for c in r.get("cells", ()):
            cell = (int(c[0]), int(c[1]))
            worst[cell] = max(worst.get(cell, 0.0), float(r.get("p_fail", 0.0)))
    return [CellMark(cell, symbol="⚠", note=f"slip {100 * p:.2g}%", colour=SLIP_RISK,
                     legend="a slip here can make success impossible")
            for cell, p in sorted(worst.items())]


def option_kind(name: str | None) -> str:
    """``"primitive"``, ``"go_to"``, ``"avoid_obstacle"`` or ``"unknown"`` from an option name.

    Examples
    --------
    >>> [option_kind(n) for n in ("up", "go_to(G1)", "avoid_obstacle", None)]
    ['primitive', 'go_to', 'avoid_obstacle', 'unknown']
    """
    if name is None:
        return "unknown"
    if name in ACTIONS:
        return "primitive"
    if name.startswith("go_to("):
        return "go_to"
    if name == "avoid_obstacle":
        return "avoid_obstacle"
    return "unknown"


def _mpl() -> Any:
    try:
        import matplotlib
    except ImportError:
        raise DependencyNotInstalled("pictures need matplotlib: pip install 'ltlrl[plot]' "
                                     "(or use the ASCII rendering, ltlrl render --ascii)") from None
    return matplotlib


def _tint(colour: str, amount: float = 0.6) -> str:
    """``colour`` mixed with white (``amount`` of white): the pastel of a robot's colour for its regions."""
    r, g, b = (int(colour[k:k + 2], 16) for k in (1, 3, 5))
    mix = [round(v + (255 - v) * amount) for v in (r, g, b)]
    return "#" + "".join(f"{v:02x}" for v in mix)


def region_legend(world_or_scenario: GridWorld | Scenario) -> list[tuple[str, str, str, str]]:
    """Per region: ``(region, text in the cell, fill colour, legend text)``.

    The text names the propositions true there (``goal1``), else the region's name; the fill is a tint of
    the owning robot's colour when every proposition of the region belongs to one robot, else grey; the
    legend says when each proposition holds (``goal1: r1 in G1``).

    Examples
    --------
    >>> from ltlrl.envs import load_scenario
    >>> from pathlib import Path
    >>> ex = Path(__file__).resolve().parents[2] / "examples"
    >>> region_legend(load_scenario(ex / "warehouse.toml"))[3]
    ('PICK2', 'pick2', '#f5d999', 'pick2: r2 in PICK2')
    """
    sc = world_or_scenario.scenario if isinstance(world_or_scenario, GridWorld) else world_or_scenario
    grid = world_or_scenario.grid
    names = list(sc.agent_names) if sc is not None else []
    out = []
    for region, _cells in grid.region_cells:
        props = [p for p in (sc.propositions if sc is not None else ()) if p.region == region]
        owners = {p.agent for p in props}
        fill = _SHARED_REGION
        owner = next(iter(owners)) if len(owners) == 1 else None
        if owner is not None and owner in names:
            fill = _tint(robot_colour(names.index(owner)))
        text = ", ".join(p.name for p in props) if props else region
        legend = (", ".join(f"{p.name}: {p.agent or 'a robot'} in {region}" for p in props)
                  or f"region {region}")
        out.append((region, text, fill, legend))
    return out


def _draw_grid(ax: Axes, world_or_scenario: GridWorld | Scenario, starts: Sequence[Cell]) -> None:
    from matplotlib.patches import Circle, Rectangle

    grid: GridMap = world_or_scenario.grid
    h, w = grid.height, grid.width
    fills: dict[Cell, str] = {}
    texts: dict[Cell, str] = {}
    for (_region, text, fill, _legend), (_r, cells) in zip(region_legend(world_or_scenario),
                                                           grid.region_cells, strict=True):
        for cell in cells:
            fills[cell] = fill
        texts[min(cells)] = text
    for r in range(h):
        for c in range(w):
            face = _WALL if (r, c) in grid.walls else fills.get((r, c), "#ffffff")
            kw: dict[str, Any] = {}
            if (r, c) in grid.obstacles:
                kw = {"hatch": "xx", "edgecolor": _OBSTACLE_EDGE}
                face = _OBSTACLE_FACE
            style: dict[str, Any] = {"edgecolor": "#c8c8c8", **kw}
            rect = Rectangle((c, r), 1, 1, facecolor=face, linewidth=0.6, zorder=1, **style)
            rect.set_gid(f"cell-{r}-{c}")
            ax.add_patch(rect)
    for (r, c), text in texts.items():
        ax.text(c + 0.5, r + 0.82, "\n".join(textwrap.wrap(text, 9)[:2]), ha="center", va="center",
                fontsize=7.5, color="#222222", zorder=6)
    for i, (r, c) in enumerate(starts):
        disc = Circle((c + 0.5, r + 0.5), 0.26, facecolor=robot_colour(i), edgecolor="black", zorder=12)
        disc.set_gid(f"robot-{i}")
        ax.add_patch(disc)
        label = ax.text(c + 0.5, r + 0.5, str(i + 1), ha="center", va="center", fontsize=9, color="white",
                        fontweight="bold", zorder=13)
        label.set_gid(f"robot-{i}-label")
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)
    ax.set_aspect("equal")
    every = 1 if cell_inches(grid) >= 0.25 else 5  # small cells: every 5th coordinate, 2-digit ones fit
    ax.set_xticks([x + 0.5 for x in range(0, w, every)], [str(x) for x in range(0, w, every)], fontsize=7)
    ax.set_yticks([y + 0.5 for y in range(0, h, every)], [str(y) for y in range(0, h, every)], fontsize=7)
    ax.tick_params(length=0)
    for spine in ax.spines.values():
        spine.set_visible(False)


#: The largest grid drawn as a picture (one patch per cell; the figure grows with the grid).
MAX_PICTURE_CELLS = 200 * 200

#: The widest picture in inches (at 100 dpi: pixels / 100): a map or plan of a big grid still fits a
#: 1280-pixel screen or projector, its cells drawn smaller.
MAX_PICTURE_WIDTH_IN = 12.4


def cell_inches(grid: GridMap) -> float:
    """The side of a cell in the pictures, in inches: small grids drawn larger, big ones within
    :data:`MAX_PICTURE_WIDTH_IN` (the legend takes 2.8 inches beside the grid).

    Examples
    --------
    >>> from ltlrl.envs.grid import GridMap
    >>> small, big = GridMap.from_rows(["." * 5] * 5), GridMap.from_rows(["." * 32] * 32)
    >>> cell_inches(small), round(cell_inches(big), 4)
    (0.85, 0.3)
    """
    cell = min(0.85, max(0.55, 5.4 / max(grid.width, grid.height)))
    return min(cell, (MAX_PICTURE_WIDTH_IN - 2.8) / grid.width)


def _figure(grid: GridMap) -> tuple[Figure, Axes]:
    if grid.height * grid.width > MAX_PICTURE_CELLS:
        from ltlrl.errors import LtlrlError

        cells = grid.height * grid.width
        raise LtlrlError(f"the grid has {grid.height} x {grid.width} = {cells:,} cells, too many to draw (at "
                         f"most {MAX_PICTURE_CELLS:,}); the ASCII rendering (ltlrl render SCENARIO) shows it")
    _mpl()
    from matplotlib.figure import Figure

    cell = cell_inches(grid)
    size = (cell * grid.width + 2.8, cell * grid.height + 1.2)
    fig = Figure(figsize=size, dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    return fig, ax


def _map_handles(world_or_scenario: GridWorld | Scenario, names: Sequence[str]) -> list[Any]:
    """Legend entries of a map: the robots, walls, obstacles, and every region's propositions."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    grid = world_or_scenario.grid
    out: list[Any] = [Line2D([], [], marker="o", linestyle="", markersize=9, markerfacecolor=robot_colour(i),
                             markeredgecolor="black", label=f"{i + 1}: {n}") for i, n in enumerate(names)]
    if grid.walls:
        out.append(Patch(facecolor=_WALL, label="wall"))
    if grid.obstacles:
        out.append(Patch(facecolor=_OBSTACLE_FACE, edgecolor=_OBSTACLE_EDGE, hatch="xx",
                         label="obstacle (obs)"))
    for _region, _text, fill, legend in region_legend(world_or_scenario):
        out.append(Patch(facecolor=fill, edgecolor="#c8c8c8", label="\n".join(textwrap.wrap(legend, 30))))
    return out


def _title(ax: Axes, world_or_scenario: GridWorld | Scenario, title: str) -> None:
    """The title, with the scenario's task in smaller type under it."""
    sc = world_or_scenario.scenario if isinstance(world_or_scenario, GridWorld) else world_or_scenario
    task = "\n".join(textwrap.wrap(f"task: {sc.task}", 72)) if sc is not None else ""
    if task:
        ax.annotate(task, xy=(0.5, 1.0), xycoords="axes fraction", xytext=(0, 5), textcoords="offset points",
                    ha="center", va="bottom", fontsize=8, color="#333333")
    ax.set_title(title, fontsize=10, pad=8 + 10.5 * (task.count("\n") + 1) if task else 6)


def _legend(ax: Axes, handles: list[Any]) -> None:
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False,
              handlelength=2.6, borderaxespad=0.0)


def scenario_figure(world_or_scenario: GridWorld | Scenario, *, title: str | None = None,
                    marks: Sequence[CellMark] = ()) -> Figure:
    """A matplotlib Figure of the scenario (not attached to pyplot; no display needed)."""
    grid, names, starts, name = scene_parts(world_or_scenario)
    fig, ax = _figure(grid)
    _draw_grid(ax, world_or_scenario, starts)
    handles = _map_handles(world_or_scenario, names) + _draw_marks(ax, marks)
    _title(ax, world_or_scenario, title if title is not None else name)
    _legend(ax, handles)
    fig.tight_layout()
    return fig


def _draw_marks(ax: Axes, marks: Sequence[CellMark]) -> list[Any]:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    handles: dict[str, Any] = {}
    for k, m in enumerate(marks):
        r, c = m.cell
        ring = Rectangle((c + 0.04, r + 0.04), 0.92, 0.92, facecolor="none", edgecolor=m.colour,
                         linewidth=2.5, zorder=8)  # over the paths (7), under their numbers (9)
        ring.set_gid(f"mark-{k}")
        ax.add_patch(ring)
        ax.text(c + 0.82, r + 0.2, m.symbol, ha="center", va="center", fontsize=13, color=m.colour,
                fontweight="bold", zorder=15)
        if m.note:  # beside the symbol, on the cell's top line (clear of the region's name at the bottom
            # and of a robot's disc in the middle)
            ax.text(c + 0.68, r + 0.14, m.note, ha="right", va="center", fontsize=7, color=m.colour,
                    fontweight="bold", zorder=15, bbox={"boxstyle": "round,pad=0.1", "facecolor": "white",
                                                       "edgecolor": "none", "alpha": 0.85})
        if m.legend and m.legend not in handles:
            handles[m.legend] = Line2D([], [], marker="$" + m.symbol + "$", linestyle="", markersize=9,
                                       color=m.colour, label=m.legend)
    return list(handles.values())


def _step_positions(step: Mapping[str, Any]) -> list[Cell]:
    return [(int(p[0]), int(p[1])) for p in step["positions"]]


def _waits(cells: Sequence[Cell], loop_start: int | None) -> list[tuple[int, int, bool]]:
    """Runs of staying put in one robot's cell sequence: ``(first t, last t, forever)``.

    Examples
    --------
    >>> _waits([(0, 0), (0, 0), (0, 0), (0, 1), (0, 1)], loop_start=4)
    [(0, 2, False), (3, 4, True)]
    """
    out = []
    t = 0
    n = len(cells)
    while t < n:
        u = t
        while u + 1 < n and cells[u + 1] == cells[t]:
            u += 1
        forever = loop_start is not None and u == n - 1 and all(cells[k] == cells[t]
                                                                  for k in range(loop_start, n))
        if u > t or forever:
            out.append((t, u, forever))
        t = u + 1
    return out


class _Labels:
    """Where the plan's small labels go: the first free spot among the candidates, so that none overlaps.

    Sizes are estimated from the font size and the cell size (data units are cells; the estimate errs on
    the large side). A label that finds no free spot is left out and counted, unless ``must`` (the wait
    notes): then it goes to its first spot. Boxes are kept in buckets by cell, so a long run is placed in
    linear time.
    """

    def __init__(self, cell_in: float, width: int, height: int) -> None:
        self.cell_in = cell_in
        self.width, self.height = width, height
        self.buckets: dict[tuple[int, int], list[tuple[float, float, float, float]]] = {}
        self.left_out = 0

    def size(self, text: str, fontsize: float) -> tuple[float, float]:
        lines = text.split("\n")
        width_pt = 0.62 * fontsize * max(len(line) for line in lines) + 0.3 * fontsize + 2.0  # bold, padded
        height_pt = 1.3 * fontsize * len(lines) + 3.0
        return width_pt / 72 / self.cell_in, height_pt / 72 / self.cell_in

    def _cells(self, box: tuple[float, float, float, float]) -> list[tuple[int, int]]:
        return [(cx, cy) for cx in range(int(box[0] // 1), int(box[2] // 1) + 1)
                for cy in range(int(box[1] // 1), int(box[3] // 1) + 1)]

    def _free(self, box: tuple[float, float, float, float]) -> bool:
        gap = 2.0 / 72 / self.cell_in  # 2 points between labels: "4" and "20" must not read "420"
        x0, y0, x1, y1 = box[0] - gap, box[1] - gap, box[2] + gap, box[3] + gap
        return all(x1 <= b[0] or b[2] <= x0 or y1 <= b[1] or b[3] <= y0
                   for cell in self._cells((x0, y0, x1, y1)) for b in self.buckets.get(cell, ()))

    def block(self, text: str, fontsize: float, x: float, y: float) -> None:
        """Keep the labels off a text drawn elsewhere, centred at ``(x, y)``."""
        w, h = self.size(text, fontsize)
        self._add((x - w / 2, y - h / 2, x + w / 2, y + h / 2))

    def block_disc(self, cell: Cell) -> None:
        """Keep the labels off a robot's disc (radius 0.26) at the centre of ``cell``."""
        r, c = cell
        self._add((c + 0.24, r + 0.24, c + 0.76, r + 0.76))

    def _add(self, box: tuple[float, float, float, float]) -> None:
        for cell in self._cells(box):
            self.buckets.setdefault(cell, []).append(box)

    def place(self, text: str, fontsize: float, spots: Sequence[tuple[float, float]], *, va: str = "center",
              must: bool = False) -> tuple[float, float] | None:
        w, h = self.size(text, fontsize)
        for k, (x, y) in enumerate([*spots, spots[0]] if must else spots):
            x = min(max(x, w / 2), self.width - w / 2)  # inside the grid (a wide note is pushed in)
            top = y - h / 2 if va == "center" else y
            top = min(max(top, 0.0), self.height - h)
            y = top + h / 2 if va == "center" else top
            box = (x - w / 2, top, x + w / 2, top + h)
            if k == len(spots) or self._free(box):
                self._add(box)
                return x, y
        self.left_out += 1
        return None


def plan_figure(world_or_scenario: GridWorld | Scenario, steps: Sequence[Mapping[str, Any]], *,
                title: str | None = None, loop_start: int | None = None,
                marks: Sequence[CellMark] = ()) -> Figure:
    """A Figure with each robot's path of ``steps`` (STEP dicts) on the map.

    Arrows are in the robot's colour, their line style says the option kind; each arrow is numbered with
    its arrival time; a robot that stays put gets a ``wait t=a–b`` note in its cell (``stays from t=a``
    when the lasso ends there forever). With ``loop_start`` (the index where the lasso's cycle starts)
    the step from the last state back to ``steps[loop_start]`` is drawn too and marked ``↻``.

    Labels never overlap: each goes to the first free spot along its arrow (or beside it); where the
    paths are too dense, some step numbers are left out, and the legend says how many. A robot's first
    and last step, every fifth and the ``↻`` one are placed first, so they are the last to go.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyArrowPatch

    grid, names, starts, name = scene_parts(world_or_scenario)
    n = len(names)
    for k, st in enumerate(steps):
        pos = st.get("positions")
        if not isinstance(pos, list) or len(pos) != n:
            raise LtlrlError(f"step {k}: 'positions' must list one [row, col] per agent ({n})")
    if loop_start is not None and not 0 <= loop_start < len(steps):
        raise LtlrlError(f"loop_start {loop_start} is not a step index (0..{len(steps) - 1})")
    if steps:
        starts = tuple(_step_positions(steps[0]))
    fig, ax = _figure(grid)
    _draw_grid(ax, world_or_scenario, starts)
    path = [_step_positions(s) for s in steps]
    opts = [list(s.get("options") or [None] * n) for s in steps]
    moves = list(range(len(steps) - 1))
    if loop_start is not None:
        moves.append(len(steps) - 1)  # the step back into the cycle
    used: set[str] = set()
    labels = _Labels(cell_inches(grid), grid.width, grid.height)
    for (_region, text, _fill, _entry), (_r, cells) in zip(region_legend(world_or_scenario),
                                                          grid.region_cells, strict=True):
        r, c = min(cells)  # where _draw_grid writes the region's propositions
        labels.block("\n".join(textwrap.wrap(text, 9)[:2]), 7.5, c + 0.5, r + 0.82)
    for cell in starts:
        labels.block_disc(cell)
    for m in marks:  # the ✗ and its note, on the cell's top line (_draw_marks)
        labels.block(f"{m.note} {m.symbol}", 10, m.cell[1] + 0.55, m.cell[0] + 0.17)
    wait_notes = []  # placed first: they are fewer and say more
    for i in range(n):
        for t0, t1, forever in _waits([p[i] for p in path], loop_start):
            r, c = path[t0][i]
            text = f"stays from t={t0}" if forever else f"wait t={t0}–{t1}"
            spots = [(c + 0.5, r + 0.04 + 0.18 * ((i + j) % 5)) for j in range(5)]
            at = labels.place(text, 6, spots, va="top", must=True)
            wait_notes.append((at, text, robot_colour(i)))
    for at, text, colour in wait_notes:
        if at is None:  # cannot happen with must=True; keeps the type checker informed
            continue
        ax.text(at[0], at[1], text, ha="center", va="top", fontsize=6, color=colour, fontweight="bold",
                zorder=14,
                bbox={"boxstyle": "round,pad=0.12", "facecolor": "white", "edgecolor": colour,
                      "linewidth": 0.6, "alpha": 0.95})
    numbers: list[tuple[bool, int, int, str, list[tuple[float, float]], str]] = []
    after = [*range(1, len(steps)), loop_start]  # the step each move arrives at
    ends = [[t for t in moves if path[t][i] != path[after[t]][i]] for i in range(n)]  # type: ignore[index]
    first = [e[0] if e else -1 for e in ends]  # each robot's first and last move: numbered first
    last = [e[-1] if e else -1 for e in ends]
    for t in moves:
        a = path[t]
        b = path[t + 1] if t + 1 < len(steps) else path[loop_start]  # type: ignore[index]
        back = t + 1 == len(steps)
        for i in range(n):
            if a[i] == b[i]:
                continue  # a wait: drawn as a note below
            name_i = opts[t][i] if i < len(opts[t]) else None
            kind = option_kind(name_i)
            used.add(kind)
            colour = robot_colour(i)
            off = (i - (n - 1) / 2) * 0.12  # robots side by side
            (r0, c0), (r1, c1) = a[i], b[i]
            norm = max(1e-9, ((c1 - c0) ** 2 + (r1 - r0) ** 2) ** 0.5)
            lane = (-(r1 - r0) / norm * 0.07, (c1 - c0) / norm * 0.07)  # there and back: two lanes
            p0 = (c0 + 0.5 + off + lane[0], r0 + 0.5 + off + lane[1])
            p1 = (c1 + 0.5 + off + lane[0], r1 + 0.5 + off + lane[1])
            ax.add_patch(FancyArrowPatch(p0, p1, arrowstyle="-", color=colour, linewidth=1.8,
                                         linestyle=KIND_LINESTYLES[kind], shrinkA=3, shrinkB=3, zorder=7))
            head = (p0[0] + 0.6 * (p1[0] - p0[0]), p0[1] + 0.6 * (p1[1] - p0[1]))
            ax.add_patch(FancyArrowPatch(head, p1, arrowstyle="-|>", mutation_scale=10, color=colour,
                                         linewidth=0, shrinkA=0, shrinkB=3, zorder=7))
            label = f"↻{t + 1}" if back else str(t + 1)
            side = (lane[0] / 0.07 * 0.3, lane[1] / 0.07 * 0.3)  # beside the arrow, on its own lane's side
            key = back or t == first[i] or t == last[i] or (t + 1) % 5 == 0
            spots = [(p0[0] + f * (p1[0] - p0[0]) + s * side[0], p0[1] + f * (p1[1] - p0[1]) + s * side[1])
                     for s in ((0, 1, -1, 2, -2, 3, -3) if key else (0, 1, -1, 2, -2))
                     for f in (0.42, 0.25, 0.58, 0.1, 0.75)]  # 0.42: apart from a way back; then along
            # the arrow, then beside it
            numbers.append((not key, t, i, label, spots, colour))
    for _other, _t, _i, label, spots, colour in sorted(numbers, key=lambda x: x[:3]):  # key numbers first
        at = labels.place(label, 6.5, spots)
        if at is not None:
            ax.text(*at, label, ha="center", va="center", fontsize=6.5, color=colour, fontweight="bold",
                    zorder=9, bbox={"boxstyle": "round,pad=0.12", "facecolor": "white",
                                    "edgecolor": colour, "linewidth": 0.6})
    handles = _map_handles(world_or_scenario, names)
    handles += [Line2D([], [], color="black", linewidth=1.6, linestyle=KIND_LINESTYLES[k],
                       label=_KIND_NAMES[k]) for k in KIND_LINESTYLES if k in used]
    if labels.left_out:
        note = f"numbers: arrival times\n({labels.left_out} left out where\npaths crowd)"
        handles.append(Line2D([], [], linestyle="", label=note))
    handles += _draw_marks(ax, marks)
    steps_n = max(len(moves), 0)
    default = f"{name}: plan ({steps_n} step{'s' if steps_n != 1 else ''})"
    _title(ax, world_or_scenario, title if title is not None else default)
    _legend(ax, handles)
    fig.tight_layout()
    return fig


def _save(fig: Figure, path: str | os.PathLike[str]) -> Path:
    p = Path(path)
    fmt = p.suffix.lower().lstrip(".")
    if fmt not in PICTURE_FORMATS:
        raise LtlrlError(f"cannot write a picture to {str(p)!r}: the suffix must be one of "
                         f"{', '.join('.' + f for f in PICTURE_FORMATS)}")
    atomic_write_bytes(p, figure_bytes(fig, fmt))
    return p


def figure_bytes(fig: Figure, fmt: str) -> bytes:
    """The figure as ``png``, ``svg`` or ``pdf`` bytes, identical on every run (no dates, fixed ids)."""
    mpl = _mpl()
    buf = io.BytesIO()
    metadata: dict[str, Any] = {"Software": None} if fmt == "png" else {"Creator": None}
    if fmt in ("svg", "pdf"):
        metadata["Date"] = None
    with mpl.rc_context({"svg.hashsalt": "ltlrl", "svg.fonttype": "path"}):
        fig.savefig(buf, format=fmt, metadata=metadata, bbox_inches="tight")
    return buf.getvalue()


def draw_scenario(world_or_scenario: GridWorld | Scenario, path: str | os.PathLike[str], *,
                  title: str | None = None, marks: Sequence[CellMark] = ()) -> Path:
    """Write a picture of the scenario (suffix ``.png``, ``.svg`` or ``.pdf``); deterministic bytes.

    Raises
    ------
    DependencyNotInstalled
        When matplotlib is missing (``pip install 'ltlrl[plot]'``).
    """
    return _save(scenario_figure(world_or_scenario, title=title, marks=marks), path)


def draw_plan(world_or_scenario: GridWorld | Scenario, steps: Sequence[Mapping[str, Any]],
              path: str | os.PathLike[str], *, title: str | None = None, loop_start: int | None = None,
              marks: Sequence[CellMark] = ()) -> Path:
    """Write :func:`plan_figure` to ``path`` (``.png``, ``.svg`` or ``.pdf``); deterministic bytes.

    ``steps[t]["options"][i]`` is the option robot ``i`` runs in the step leaving ``steps[t]``; the arrow
    from ``steps[t]`` to ``steps[t + 1]`` gets that option's line style (:data:`KIND_LINESTYLES`).
    """
    fig = plan_figure(world_or_scenario, steps, title=title, loop_start=loop_start, marks=marks)
    return _save(fig, path)
