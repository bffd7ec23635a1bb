"""Map and plan pictures: what a student sees: task, legend, regions by owner, robot colours, time, ✗."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from ltlrl._style import VIOLATION, robot_colour
from ltlrl.cli import main
from ltlrl.envs import GridWorld, load_scenario
from ltlrl.errors import DependencyNotInstalled, LtlrlError
from ltlrl.render.grid import (
    KIND_LINESTYLES,
    CellMark,
    draw_plan,
    draw_scenario,
    option_kind,
    plan_figure,
    region_legend,
    scenario_figure,
    to_ascii,
)

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
HAS_MPL = importlib.util.find_spec("matplotlib") is not None
needs_mpl = pytest.mark.skipif(not HAS_MPL, reason="matplotlib (ltlrl[plot]) not installed")


def _texts(fig: Any) -> list[str]:
    ax = fig.axes[0]
    out = [t.get_text() for t in ax.texts] + [ax.get_title()]
    legend = ax.get_legend()
    if legend is not None:
        out += [t.get_text() for t in legend.get_texts()]
    return out


def _arrows(fig: Any) -> list[Any]:
    return [p for p in fig.axes[0].patches if type(p).__name__ == "FancyArrowPatch"]


def test_ascii_shows_walls_obstacles_regions_agents() -> None:
    sc = load_scenario(EXAMPLES / "warehouse.toml")
    text = to_ascii(sc)
    rows = text.splitlines()[: sc.grid.height]
    assert rows[0].split() == ["1", ".", ".", ".", ".", ".", ".", ".", "2"]
    assert rows[2].split()[2] == "P" and rows[4].split()[4] == "o" and rows[1].split()[1] == "#"
    assert "PICK1=Q" in text and "1=r1 (0, 0)" in text
    moved = to_ascii(sc, [[6, 2], [6, 6]], legend=False)
    assert moved.splitlines()[6].split()[2] == "1" and moved.splitlines()[6].split()[6] == "2"


def test_regions_are_coloured_by_owner_and_labelled_with_propositions() -> None:
    """Issue 15, item 5: warehouse PICK2 belongs to r2, so it gets r2's colour, and reads 'pick2'."""
    legend = {region: (text, fill, words) for region, text, fill, words in
              region_legend(load_scenario(EXAMPLES / "warehouse.toml"))}
    assert legend["PICK2"][0] == "pick2" and legend["PICK2"][2] == "pick2: r2 in PICK2"
    assert legend["PICK2"][1] == legend["DROP2"][1] != legend["PICK1"][1] == legend["DROP1"][1]
    shared = {r: f for r, _t, f, _w in region_legend(load_scenario(EXAMPLES / "patrol_two.toml"))}
    assert shared["S"] not in (legend["PICK1"][1], legend["PICK2"][1])  # a and b: two owners, neutral


@needs_mpl
def test_map_shows_task_legend_and_propositions() -> None:
    sc = load_scenario(EXAMPLES / "warehouse.toml")
    texts = _texts(scenario_figure(sc))
    assert any(t.startswith("task: F (pick1 & F drop1)") for t in texts)
    for entry in ("wall", "obstacle (obs)", "pick2: r2 in PICK2", "1: r1", "2: r2"):
        assert entry in texts, entry
    assert "pick1" in texts and "PICK1" not in texts  # cells name the proposition, not the region


@needs_mpl
@pytest.mark.parametrize("suffix", ["png", "svg"])
def test_draw_scenario_deterministic(tmp_path: Path, suffix: str) -> None:
    sc = load_scenario(EXAMPLES / "reach_avoid_5x5.toml")
    a = draw_scenario(sc, tmp_path / f"a.{suffix}")
    b = draw_scenario(GridWorld.from_scenario(sc), tmp_path / f"b.{suffix}")
    assert a.read_bytes() == b.read_bytes() and a.stat().st_size > 1000
    if suffix == "png":
        assert a.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    else:
        svg = a.read_text(encoding="utf-8")
        assert 'id="robot-0"' in svg and 'id="cell-4-2"' in svg  # ids the step-through page uses


@needs_mpl
def test_plan_colours_by_robot_styles_by_option_numbers_steps_shows_waits(tmp_path: Path) -> None:
    w = GridWorld.from_scenario(load_scenario(EXAMPLES / "reach_avoid_3x3.toml"))
    steps = [
        {"t": 0, "positions": [[0, 0], [2, 0]], "options": ["down", "stay"]},
        {"t": 1, "positions": [[1, 0], [2, 0]], "options": ["avoid_obstacle", "stay"]},
        {"t": 2, "positions": [[1, 1], [2, 0]], "options": ["stay", "go_to(G2)"]},
        {"t": 3, "positions": [[1, 1], [2, 1]], "options": [None, None]},
    ]
    fig = plan_figure(w, steps, title="t")
    from matplotlib.colors import to_hex

    colours = {to_hex(p.get_edgecolor()) for p in _arrows(fig)}
    assert colours == {robot_colour(0).lower(), robot_colour(1).lower()}  # by robot, not by option kind
    styles = {(to_hex(p.get_edgecolor()), str(p.get_linestyle())) for p in _arrows(fig)
              if p.get_linewidth() > 0}
    assert len(styles) == 3  # r1: primitive (dashed), avoid_obstacle (dotted); r2: go_to (solid)
    texts = _texts(fig)
    assert {"1", "2", "3"} <= set(texts)  # every step numbered by its arrival time
    assert "wait t=0–2" in texts  # r2 stays on its start cell for two steps: drawn, not hidden
    assert "wait t=2–3" in texts
    assert {"primitive action", "avoid_obstacle", "go_to option"} <= set(texts)
    p = draw_plan(w, steps, tmp_path / "plan.png")
    assert p.exists() and p.read_bytes() == draw_plan(w, steps, tmp_path / "again.png").read_bytes()
    with pytest.raises(LtlrlError, match="one \\[row, col\\] per agent"):
        plan_figure(w, [{"positions": [[0, 0]]}])
    with pytest.raises(LtlrlError, match="loop_start 9 is not a step index"):
        plan_figure(w, steps, loop_start=9)
    assert set(KIND_LINESTYLES) == {"go_to", "primitive", "avoid_obstacle", "unknown"}


@needs_mpl
def test_big_grid_fits_a_screen_and_labels_never_overlap() -> None:
    """Two robots crossing a 32 x 32 grid, down opposite sides, then home along neighbouring rows."""
    w = GridWorld.from_scenario(load_scenario(EXAMPLES / "two_agents_32x32.toml"))
    r1 = [[r, 0] for r in range(31)] + [[30, c] for c in range(1, 32)] + [[31, 31]] * 2  # to goal1
    r2 = [[r, 31] for r in range(32)] + [[31, c] for c in range(30, -1, -1)] + [[31, 0]]  # to goal2
    steps = [{"t": t, "positions": [a, b], "options": ["go_to(G1)", "go_to(G2)"]}
             for t, (a, b) in enumerate(zip(r1, r2, strict=True))]
    fig = plan_figure(w, steps, loop_start=len(steps) - 1)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()  # places the labels' boxes
    renderer = canvas.get_renderer()
    boxes = [t.get_bbox_patch().get_window_extent(renderer) if t.get_bbox_patch() else
             t.get_window_extent(renderer) for t in fig.axes[0].texts]
    for j, a in enumerate(boxes):
        for b in boxes[j + 1:]:
            overlap = min(a.x1, b.x1) - max(a.x0, b.x0), min(a.y1, b.y1) - max(a.y0, b.y0)
            assert min(overlap) <= 1.0, "two labels of the plan picture overlap"  # 1 pixel of rounding
    texts = _texts(fig)
    assert {"1", "5", "10", "30", "35", "60", "62", "stays from t=62"} <= set(texts)  # first, every 5th, last
    assert any("left out where" in t for t in texts)  # and the legend says some numbers are missing
    width = fig.get_tightbbox(renderer).width * fig.dpi  # as saved (bbox_inches="tight")
    assert width <= 1280, f"the plan picture is {width:.0f} px wide"


@needs_mpl
def test_loop_and_marks() -> None:
    w = GridWorld.from_scenario(load_scenario(EXAMPLES / "patrol.toml"))
    a, b = w.positions(w.start)[0], w.cells[w.move[w.start[0], 3]]
    steps = [{"t": 0, "positions": [list(a)], "options": ["right"]},
             {"t": 1, "positions": [list(b)], "options": ["left"]}]
    fig = plan_figure(w, steps, loop_start=0, marks=[CellMark(b, note="t=1")])
    texts = _texts(fig)
    assert "↻2" in texts and "✗" in texts and "t=1" in texts and "✗ where the run fails" in texts
    ring = [p for p in fig.axes[0].patches if p.get_gid() == "mark-0"]
    from matplotlib.colors import to_hex

    assert len(ring) == 1 and to_hex(ring[0].get_edgecolor()) == VIOLATION.lower()
    assert "stays from t=" not in " ".join(texts)
    still = plan_figure(w, [steps[0], {**steps[0], "t": 1}], loop_start=1)
    assert "stays from t=0" in _texts(still)


def test_option_kind() -> None:
    assert [option_kind(n) for n in ("stay", "go_to(X)", "avoid_obstacle", "mystery")] == [
        "primitive",
        "go_to",
        "avoid_obstacle",
        "unknown",
    ]


@needs_mpl
def test_bad_suffix(tmp_path: Path) -> None:
    with pytest.raises(LtlrlError, match="suffix must be one of"):
        draw_scenario(load_scenario(EXAMPLES / "patrol.toml"), tmp_path / "x.jpg")


def test_missing_matplotlib(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(DependencyNotInstalled, match=r"pip install 'ltlrl\[plot\]'"):
        draw_scenario(load_scenario(EXAMPLES / "patrol.toml"), tmp_path / "x.png")
    assert main(["render", str(EXAMPLES / "patrol.toml"), "-o", str(tmp_path / "x.png")]) == 2
    assert not (tmp_path / "x.png").exists()


@needs_mpl
def test_cli_render_picture(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "w.svg"
    assert main(["render", str(EXAMPLES / "warehouse.toml"), "-o", str(out)]) == 0
    assert out.exists() and "wrote" in capsys.readouterr().out
    assert main(["render", str(EXAMPLES / "warehouse.toml"), "-o", str(tmp_path / "w.gif")]) == 2
    assert "suffix must be one of" in capsys.readouterr().err


def _load_script() -> Any:
    spec = importlib.util.spec_from_file_location(
        "make_scenario_pictures", ROOT / "docs" / "make_scenario_pictures.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
@needs_mpl
def test_doc_pictures_script_all(tmp_path: Path) -> None:
    script = ROOT / "docs" / "make_scenario_pictures.py"
    cmd = [sys.executable, str(script), "--out", str(tmp_path / "img")]
    subprocess.run(cmd, check=True, timeout=600, capture_output=True, env={**os.environ, "MPLBACKEND": "Agg"})
    made = {p.name for p in (tmp_path / "img").iterdir()}
    assert {f"{p.stem}.png" for p in EXAMPLES.glob("*.toml")} <= made
    assert {"warehouse_plan.png", "three_agents_plan.png", "patrol_two_plan.png"} <= made
    for name in made:
        committed = ROOT / "docs" / "img" / name
        assert committed.exists(), f"docs/img/{name} is missing: run python docs/make_scenario_pictures.py"
        assert committed.read_bytes() == (tmp_path / "img" / name).read_bytes(), name


@needs_mpl
def test_doc_pictures_script(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _load_script().main(["--out", str(tmp_path / "img"), "--only", "reach_avoid_5x5"]) == 0
    names = {p.name for p in (tmp_path / "img").iterdir()}
    assert names == {"reach_avoid_5x5.png", "reach_avoid_5x5_go_to.png"}
    assert "wrote" in capsys.readouterr().out
    # the committed pictures are the ones this script makes
    for name in ("reach_avoid_5x5.png", "reach_avoid_5x5_go_to.png"):
        committed = ROOT / "docs" / "img" / name
        assert committed.read_bytes() == (tmp_path / "img" / name).read_bytes(), \
            f"regenerate with: python docs/make_scenario_pictures.py ({name})"
