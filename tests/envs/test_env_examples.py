"""The shipped scenario files: they load, their tasks fit, and the layouts have the promised shape."""

from __future__ import annotations

from pathlib import Path

import pytest

from ltlrl.cli import main
from ltlrl.envs import GridWorld, load_scenario
from ltlrl.ltl.formula import atoms

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
REQUIRED = [
    "reach_avoid_3x3",
    "reach_avoid_5x5",
    "reach_avoid_8x8",
    "reach_avoid_12x12",
    "warehouse",
    "patrol",
    "patrol_two",
    "three_agents",
    "single_agent_3x3",
    "single_agent_5x5",
    "single_agent_8x8",
    "single_agent_12x12",
]
ALL = sorted(p.stem for p in EXAMPLES.glob("*.toml"))


def test_required_examples_exist() -> None:
    assert set(REQUIRED) <= set(ALL)


def go_to_path(w: GridWorld, agent: int, region: str) -> list[int]:
    o = w.option_index(agent, f"go_to({region})")
    cell, path = w.start[agent], [w.start[agent]]
    while True:
        cell = int(w.move[cell, w.option_action(agent)[cell, o]])
        path.append(cell)
        if w.option_terminates(agent)[cell, o]:
            return path


@pytest.mark.parametrize("name", ALL)
def test_example_loads_and_regions_reachable(name: str) -> None:
    sc = load_scenario(EXAMPLES / f"{name}.toml")
    assert sc.name == name
    assert atoms(sc.formula) <= set(sc.aps)
    w = GridWorld.from_scenario(sc)
    for i, agent in enumerate(sc.agents):
        for opt in agent.options:
            if opt.startswith("go_to("):
                region = opt[len("go_to(") : -1]
                assert w.free_path_length(i, region, avoid_obstacles=True) is not None
                path = go_to_path(w, i, region)
                assert w.cells[path[-1]] in sc.grid.regions[region]
                assert not any(w.obstacle[c] for c in path)
    for p in sc.propositions:  # every per-agent region proposition can be made true by its agent
        if p.kind == "region" and p.agent is not None:
            i = sc.agent_names.index(p.agent)
            assert p.region is not None
            assert w.free_path_length(i, p.region, avoid_obstacles=True) is not None


@pytest.mark.parametrize("size", ["3x3", "5x5", "8x8", "12x12"])
def test_reach_avoid_layouts(size: str) -> None:
    sc = load_scenario(EXAMPLES / f"reach_avoid_{size}.toml")
    assert sc.task == "F goal1 & F goal2 & G !obs & G !collision"
    assert sc.agent_names == ("r1", "r2")
    w = GridWorld.from_scenario(sc)
    for i in range(2):
        assert set(w.option_names(i)) >= {
            "up",
            "down",
            "left",
            "right",
            "stay",
            f"go_to(G{i + 1})",
            "avoid_obstacle",
        }
    detours = [
        w.free_path_length(i, f"G{i + 1}", avoid_obstacles=False)  # type: ignore[operator]
        < w.free_path_length(i, f"G{i + 1}", avoid_obstacles=True)
        for i in range(2)
    ]
    assert any(detours), "the obstacles must force a detour for at least one agent"
    p1, p2 = go_to_path(w, 0, "G1"), go_to_path(w, 1, "G2")
    assert set(p1) & set(p2), "the agents' shortest paths must cross"


@pytest.mark.parametrize("size", [3, 5, 8, 12])
def test_single_agent_construction(size: int) -> None:
    sc = load_scenario(EXAMPLES / f"single_agent_{size}x{size}.toml")
    assert sc.task == "F goal & G !obs"
    g = sc.grid
    assert (g.height, g.width) == (size, size)
    assert sc.agents[0].start == (0, 0)
    assert g.regions["G"] == frozenset({(size - 1, size - 1)})
    mid = size // 2
    assert g.obstacles == frozenset((mid, c) for c in range(size - 1))


def test_three_agents_and_others() -> None:
    three = load_scenario(EXAMPLES / "three_agents.toml")
    assert len(three.agents) == 3 and (three.grid.height, three.grid.width) == (8, 8)
    assert load_scenario(EXAMPLES / "patrol.toml").task == "G F a & G F b & G !obs"
    assert len(load_scenario(EXAMPLES / "patrol_two.toml").agents) == 2
    wh = load_scenario(EXAMPLES / "warehouse.toml")
    assert {"pick1", "drop1", "pick2", "drop2"} <= set(wh.aps)


@pytest.mark.parametrize("name", ALL)
def test_cli_render_ascii(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["render", str(EXAMPLES / f"{name}.toml")]) == 0
    out = capsys.readouterr().out
    sc = load_scenario(EXAMPLES / f"{name}.toml")
    assert out.splitlines()[0] == f"{name}: {sc.task}"
    assert len(out.splitlines()) >= sc.grid.height + 2


def test_examples_readme_mentions_every_example() -> None:
    readme = (EXAMPLES / "README.md").read_text()
    for name in ALL:
        assert f"{name}.toml" in readme
