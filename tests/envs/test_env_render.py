"""Rendering scenarios and plans: ASCII, deterministic PNG/SVG with matplotlib (Agg), CLI, doc pictures."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from ltlrl.cli import main
from ltlrl.envs import GridWorld, load_scenario
from ltlrl.errors import DependencyNotInstalled, LtlrlError
from ltlrl.render.grid import KIND_COLOURS, draw_plan, draw_scenario, option_kind, plan_figure, to_ascii

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
HAS_MPL = importlib.util.find_spec("matplotlib") is not None
needs_mpl = pytest.mark.skipif(not HAS_MPL, reason="matplotlib (ltlrl[plot]) not installed")


def test_ascii_shows_walls_obstacles_regions_agents() -> None:
    sc = load_scenario(EXAMPLES / "warehouse.toml")
    text = to_ascii(sc)
    rows = text.splitlines()[: sc.grid.height]
    assert rows[0].split() == ["1", ".", ".", ".", ".", ".", ".", ".", "2"]
    assert rows[2].split()[2] == "P" and rows[4].split()[4] == "o" and rows[1].split()[1] == "#"
    assert "PICK1=Q" in text and "1=r1 (0, 0)" in text
    moved = to_ascii(sc, [[6, 2], [6, 6]], legend=False)
    assert moved.splitlines()[6].split()[2] == "1" and moved.splitlines()[6].split()[6] == "2"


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
        assert b"<svg" in a.read_bytes()


@needs_mpl
def test_draw_plan_colours_by_option_kind(tmp_path: Path) -> None:
    w = GridWorld.from_scenario(load_scenario(EXAMPLES / "reach_avoid_3x3.toml"))
    steps = [
        {"t": 0, "positions": [[0, 0], [2, 0]], "options": ["down", "go_to(G2)"]},
        {"t": 1, "positions": [[1, 0], [1, 0]], "options": ["avoid_obstacle", "go_to(G2)"]},
        {"t": 2, "positions": [[1, 1], [1, 1]], "options": [None, None]},
    ]
    fig = plan_figure(w, steps, title="t")
    colours = set()
    for patch in fig.axes[0].patches:
        if type(patch).__name__ == "FancyArrowPatch":
            from matplotlib.colors import to_hex

            colours.add(to_hex(patch.get_edgecolor()))
    assert colours == {KIND_COLOURS["primitive"], KIND_COLOURS["go_to"], KIND_COLOURS["avoid_obstacle"]}
    legend = fig.axes[0].get_legend()
    assert legend is not None
    labels = [t.get_text() for t in legend.get_texts()]
    assert {"primitive action", "go_to", "avoid_obstacle"} <= set(labels)
    p = draw_plan(w, steps, tmp_path / "plan.png")
    assert p.exists() and p.read_bytes() == draw_plan(w, steps, tmp_path / "again.png").read_bytes()
    with pytest.raises(LtlrlError, match="one \\[row, col\\] per agent"):
        plan_figure(w, [{"positions": [[0, 0]]}])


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
        if committed.exists():  # regenerate with: python docs/make_scenario_pictures.py
            assert committed.read_bytes() == (tmp_path / "img" / name).read_bytes()
