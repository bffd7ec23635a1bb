"""The pictures of a verified run (ltlrl.render.pictures): one source, readable widths, failures drawn.

Issue 15's cases: the product of reach_avoid_5x5, warehouse and three_agents was one row 2000-3400 pt
wide; failing runs (an obstacle entered, a collision) were drawn as a few black nodes; ¬φ pictures were
titled with φ and showed levels; recurrence tasks read L=0 everywhere.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ltlrl._style import CYCLE, PREFIX, VIOLATION
from ltlrl.cli import main
from ltlrl.render.graphviz import dot_available
from ltlrl.render.pictures import product_dot, run_marks, run_title
from ltlrl.verify import verify_run

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "verify" / "cases"

needs_dot = pytest.mark.skipif(not dot_available(), reason="Graphviz's dot is not installed")


def _width_pt(svg: Path) -> float:
    m = re.search(r'<svg width="([\d.]+)pt"', svg.read_text(encoding="utf-8"))
    assert m is not None
    return float(m.group(1))


@needs_dot
@pytest.mark.parametrize("example", ["reach_avoid_5x5", "warehouse", "three_agents"])
def test_cli_product_pictures_fit_a_page(example: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    assert main(["plan", str(ROOT / "examples" / f"{example}.toml"), "--out", str(run)]) == 0
    svg, dot = tmp_path / "product.svg", tmp_path / "product.dot"
    assert main(["verify", str(run), "-o", str(svg), "--dot", str(dot)]) == 0
    capsys.readouterr()
    assert _width_pt(svg) <= 900, f"{example}: the product is {_width_pt(svg)} pt wide"  # was 2000-3400
    assert dot.read_text(encoding="utf-8") == product_dot(verify_run(run))  # what the docs draw
    text = svg.read_text(encoding="utf-8")
    assert "r1 (0,0)" in text and "q=0" in text and "prefix" in text and "Lato" not in text


@pytest.mark.parametrize(("case", "note"), [
    ("tiny_enters_obstacle", "agent r1 enters obstacle"),
    ("two_collide", "agents r1 and r2 collide"),
    ("two_swap", "agents r1 and r2 swap cells"),
    ("tiny_incomplete", "the policy has no decision here"),
    ("tiny_memory_stuck", "the policy's memory cannot follow"),
])
def test_failures_are_drawn_in_the_product(case: str, note: str) -> None:
    cert = verify_run(CASES / case)
    cex = cert.counterexample
    assert cex is not None and cex.at is not None
    dot = product_dot(cert)
    assert f"✗ t={cex.at}" in dot and note in " ".join(dot.replace("\\n", " ").split())
    assert VIOLATION in dot and PREFIX in dot and "the offending step" in dot
    red_edges = [ln for ln in dot.splitlines() if "->" in ln and f'color="{VIOLATION}"' in ln]
    if cex.kind in ("invariant", "stuck"):  # the step itself is wrong: a vermillion edge with its letter
        letter = "{" + ", ".join(cex.steps[[s.t for s in cex.steps].index(cex.at)].label) + "}"
        assert red_edges and all(f'label="{letter}"' in ln for ln in red_edges)


@pytest.mark.parametrize("case", ["tiny_enters_obstacle", "two_collide", "two_swap"])
def test_failures_are_marked_on_the_grid(case: str) -> None:
    cert = verify_run(CASES / case)
    marks = run_marks(cert)
    cex = cert.counterexample
    assert cex is not None and marks
    step = next(s for s in cex.steps if s.t == cex.at)
    assert {m.cell for m in marks} <= set(step.positions) | {s for s in cex.steps[cex.at - 1].positions}
    assert all(m.note == f"t={cex.at}" and m.symbol == "✗" for m in marks)
    if case == "two_swap":
        assert len(marks) == 2  # both cells of the swap
    assert run_title(cert).startswith(f"violated — t={cex.at}")
    assert run_marks(verify_run(CASES / "tiny_ok")) == []
    loop = verify_run(CASES / "tiny_loops_before_goal")  # a loop is wrong, not a step: ↻ where it starts
    assert loop.counterexample is not None and loop.counterexample.kind == "task"
    start = loop.counterexample.steps[len(loop.counterexample.prefix)]
    assert [(m.cell, m.symbol, m.note) for m in run_marks(loop)] == \
        [(tuple(start.positions[0]), "↻", f"t={start.t}…")]


def test_product_with_not_phi_is_titled_so_and_has_no_levels() -> None:
    dot = product_dot(verify_run(CASES / "tiny_loops_before_goal"))
    assert "product with the automaton of ¬φ, φ = F goal &amp; G !obs" in dot
    assert "q¬φ=" in dot and "L=" not in dot and "q=" not in dot
    assert f'color="{VIOLATION}"' in dot  # the violating cycle


def test_levels_only_where_they_mean_something() -> None:
    patrol = product_dot(verify_run(CASES / "patrol_ok"))  # G F a & G F b: one SCC, every level 0
    assert "L=" not in patrol and "q=" in patrol and CYCLE in patrol
    reach = product_dot(verify_run(CASES / "reach_avoid_5x5_ok"))
    assert "L=0" in reach and "L=2" in reach


def test_prefix_and_cycle_look_different() -> None:
    dot = product_dot(verify_run(CASES / "patrol_ok"))
    assert f'color="{PREFIX}"' in dot and f'color="{CYCLE}"' in dot and "cycle, repeated forever" in dot


def test_verify_checks_picture_suffixes_before_writing(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    product = tmp_path / "product.svg"
    gif = tmp_path / "p.gif"
    assert main(["verify", str(CASES / "tiny_ok"), "-o", str(product), "--plan-png", str(gif)]) == 2
    assert "--plan-png" in capsys.readouterr().err and not product.exists()  # nothing half-written
    assert main(["verify", str(CASES / "tiny_ok"), "-o", str(tmp_path / "p.jpg")]) == 2
    assert "expected a file ending in .svg" in capsys.readouterr().err
