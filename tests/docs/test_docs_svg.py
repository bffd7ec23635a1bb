"""Jupyter display (ltlrl.render.notebook.svg_of): every supported object becomes a readable SVG picture."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ltlrl.automata import translate
from ltlrl.envs import GridWorld, load_scenario
from ltlrl.plan import plan
from ltlrl.render.graphviz import dot_available
from ltlrl.render.notebook import MAX_NOTEBOOK_STATES, compact_nodes, svg_of, wrap_rows
from ltlrl.verify import certificate_to_dot, verify_run

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "verify" / "cases"

needs_dot = pytest.mark.skipif(not dot_available(), reason="Graphviz's dot is not installed")


def _nodes(svg: str) -> int:
    return svg.count('class="node"')


@needs_dot
def test_automaton_svg_shows_states_and_formula() -> None:
    svg = svg_of(translate("F a & F b & G !c"))
    assert svg is not None and svg.lstrip().startswith("<?xml") and "</svg>" in svg
    assert _nodes(svg) == 4 and "F a &amp; F b &amp; G !c" in svg


def test_scenario_and_gridworld_svg() -> None:
    pytest.importorskip("matplotlib")
    sc = load_scenario(ROOT / "examples" / "reach_avoid_5x5.toml")
    for obj in (sc, GridWorld.from_scenario(sc)):
        svg = svg_of(obj)
        assert svg is not None and "<svg" in svg and "</svg>" in svg


@needs_dot
def test_certificate_svg_highlights_the_lasso_in_rows() -> None:
    cert = verify_run(CASES / "reach_avoid_5x5_ok")
    svg = svg_of(cert)
    assert svg is not None and cert.certified
    assert _nodes(svg) == cert.product_states == 13
    assert "#e31a1c" in svg and "certified" in svg
    width = float(re.search(r'<svg width="([\d.]+)pt"', svg).group(1))  # type: ignore[union-attr]
    assert width < 900  # rows, not one chain 13 states wide


@needs_dot
def test_certificate_svg_of_a_large_counterexample_is_truncated() -> None:
    cert = verify_run(CASES / "patrol_never_returns")
    assert not cert.certified and cert.negation_product_states > MAX_NOTEBOOK_STATES
    svg = svg_of(cert)
    assert svg is not None
    assert _nodes(svg) <= MAX_NOTEBOOK_STATES + 1  # the drawn states and the "… more states" node
    assert "more states" in svg and "¬φ" in svg


def test_plan_result_svg() -> None:
    pytest.importorskip("matplotlib")
    result = plan(load_scenario(ROOT / "examples" / "reach_avoid_3x3.toml"))
    svg = svg_of(result)
    assert svg is not None and "<svg" in svg


def test_matplotlib_figure_svg() -> None:
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    fig = Figure()
    fig.add_subplot(1, 1, 1).plot([0, 1], [1, 0])
    svg = svg_of(fig)
    assert svg is not None and "<svg" in svg


def test_unknown_object_is_a_clear_type_error() -> None:
    with pytest.raises(TypeError, match="cannot draw a int; expected a BuchiAutomaton"):
        svg_of(3)


def test_without_dot_graph_pictures_are_none(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("ltlrl.render.graphviz.dot_available", lambda: False)
    assert svg_of(translate("G F a")) is None
    assert svg_of(verify_run(CASES / "tiny_ok")) is None


def test_wrap_rows_keeps_every_state_and_edge() -> None:
    cert = verify_run(CASES / "reach_avoid_5x5_ok")
    dot = compact_nodes(certificate_to_dot(cert))
    wrapped = wrap_rows(dot, per_row=4)
    states = set(re.findall(r"^  (p\d+) \[", dot, flags=re.M))
    assert states == set(re.findall(r"^  (p\d+) \[", wrapped, flags=re.M))
    edges = re.findall(r"^  (p\d+ -> p\d+) \[(?!style=invis)", dot, flags=re.M)
    wrapped_edges = re.findall(r"^  (p\d+ -> p\d+) \[(?!style=invis)", wrapped, flags=re.M)
    assert sorted(edges) == sorted(wrapped_edges)
    assert wrapped.count("{rank=same;") == 4  # 13 states in rows of 4
    assert "shape=circle" not in wrapped and "peripheries=2" in wrapped
    with pytest.raises(ValueError, match="per_row"):
        wrap_rows(dot, per_row=0)


@needs_dot
def test_domain_objects_display_themselves_in_jupyter() -> None:
    """The issue's list: automata, scenarios (grid) and certificates (products) have ``_repr_svg_``."""
    pytest.importorskip("matplotlib")
    sc = load_scenario(ROOT / "examples" / "reach_avoid_5x5.toml")
    cert = verify_run(CASES / "tiny_ok")
    for obj in (translate("G F a"), sc, GridWorld.from_scenario(sc), cert):
        method = getattr(obj, "_repr_svg_", None)
        assert method is not None, (f"{type(obj).__name__} has no _repr_svg_: add one that returns "
                                    f"ltlrl.render.notebook.svg_of(self)")
        svg = method()
        assert svg is not None and "<svg" in svg, type(obj).__name__
