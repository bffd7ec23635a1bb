"""Plain-text pictures of a grid with its regions and agents (for terminals, logs and doctests)."""

from __future__ import annotations

from collections.abc import Sequence

from ltlrl.envs.grid import OBSTACLE, WALL, Cell, GridMap
from ltlrl.envs.scenario import Scenario
from ltlrl.envs.world import GridWorld

__all__ = ["scene_parts", "to_ascii"]


def scene_parts(
    world_or_scenario: GridWorld | Scenario,
) -> tuple[GridMap, tuple[str, ...], tuple[Cell, ...], str]:
    """``(grid, agent names, start cells, scenario name)`` of a world or a scenario."""
    if isinstance(world_or_scenario, GridWorld):
        w = world_or_scenario
        name = w.scenario.name if w.scenario is not None else ""
        return w.grid, w.agent_names, w.positions(w.start), name
    sc = world_or_scenario
    return sc.grid, sc.agent_names, tuple(a.start for a in sc.agents), sc.name


def to_ascii(world_or_scenario: GridWorld | Scenario, positions: Sequence[Sequence[int]] | None = None, *,
             legend: bool = True) -> str:
    """The grid as text: ``#`` wall, ``o`` obstacle, region letters, agents as ``1``, ``2``, ...

    Agents are drawn at ``positions`` (``[[row, col], ...]``) or at their start cells. Cells of regions
    given as cell lists show the region name's first letter.

    Examples
    --------
    >>> from ltlrl.envs import parse_scenario
    >>> sc = parse_scenario('task = "true"\\nmap = ["1.o", "..A"]\\n[[agents]]\\nname = "r1"\\n')
    >>> print(to_ascii(sc))
    1 . o
    . . A
    agents: 1=r1 (0, 0)
    regions: A
    >>> print(to_ascii(sc, [[1, 1]], legend=False))
    . . o
    . 1 A
    """
    grid, names, starts, _ = scene_parts(world_or_scenario)
    pos = [tuple(int(v) for v in p) for p in positions] if positions is not None else list(starts)
    chars = [["." for _ in range(grid.width)] for _ in range(grid.height)]
    for name, cells in grid.regions.items():
        for r, c in cells:
            chars[r][c] = name[0].upper()
    for r, row in enumerate(grid.rows):
        for c, ch in enumerate(row):
            if ch in (WALL, OBSTACLE) or ch.isupper():
                chars[r][c] = ch
    for i, (r, c) in enumerate(pos):
        chars[r][c] = str(i + 1) if i < 9 else "*"
    lines = [" ".join(row) for row in chars]
    if legend:
        lines.append("agents: " + ", ".join(f"{i + 1}={n} {tuple(p)}" for i, (n, p) in
                                            enumerate(zip(names, pos, strict=True))))
        letters = {}
        for r, row in enumerate(grid.rows):
            for c, ch in enumerate(row):
                if ch.isupper():
                    letters[(r, c)] = ch
        descr = []
        for name, cells in sorted(grid.regions.items()):
            shown = {letters.get(c, name[0].upper()) for c in cells}
            letter = "/".join(sorted(shown))
            descr.append(name if letter == name else f"{name}={letter}")
        if descr:
            lines.append("regions: " + ", ".join(descr))
    return "\n".join(lines)
