"""DOT drawings: Spot conventions, highlights, SCC clusters with levels, escaping, truncation, stability."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from ltlrl.automata import BuchiAutomaton, progress_levels
from ltlrl.automata.dot import MAX_DRAWN_STATES, SCC_COLORS, to_dot
from ltlrl.ltl.formula import TRUE, Atom

A = Atom("a")


def sample() -> BuchiAutomaton:
    # 0 -a-> 1 (accepting loop), 0 -!a-> 2 (dead sink), 0 loops on true
    return BuchiAutomaton(("a",), 3, 0, frozenset({1}),
                          ((0, TRUE, 0), (0, A, 1), (1, TRUE, 1), (0, ~A, 2), (2, TRUE, 2)))


def test_spot_conventions() -> None:
    text = sample().to_dot()
    assert text.startswith("digraph G {") and text.rstrip().endswith("}")
    assert "rankdir=LR" in text and "I -> 0" in text and 'I [label="", style=invis' in text
    assert '1 [label="1", shape=doublecircle]' in text and '0 [label="0"]' in text
    assert '0 -> 1 [label="a"]' in text and '0 -> 2 [label="!a"]' in text and '0 -> 0 [label="true"]' in text
    assert "cluster" not in text


def test_title_and_highlights() -> None:
    text = sample().to_dot(title='F "quoted" a', highlight_states=[1], highlight_edges=[(0, 1)])
    assert 'label="F \\"quoted\\" a"' in text and "labelloc=t" in text
    assert '1 [label="1", shape=doublecircle, penwidth=3' in text
    assert '0 -> 1 [label="a", penwidth=3' in text
    assert '0 -> 2 [label="!a"]' in text  # not highlighted


def test_levels_draw_scc_clusters_with_spot_colours() -> None:
    aut = sample()
    text = aut.to_dot(levels=progress_levels(aut))
    assert text.count("subgraph cluster_") == 3
    assert SCC_COLORS["accepting"] in text and SCC_COLORS["dead"] in text and SCC_COLORS["rejecting"] in text
    assert 'label="0\\nL=0"' in text and 'label="1\\nL=1", shape=doublecircle' in text
    assert 'label="2\\nL=dead"' in text


def test_output_is_deterministic() -> None:
    a = sample()
    b = BuchiAutomaton(a.aps, a.n_states, a.initial, a.accepting, tuple(reversed(a.edges)))
    assert to_dot(a, levels=progress_levels(a)) == to_dot(a, levels=progress_levels(a))
    assert set(to_dot(a).splitlines()) == set(to_dot(b).splitlines())


def test_quoted_propositions_are_escaped() -> None:
    aut = BuchiAutomaton(('x "y"',), 1, 0, frozenset({0}), ((0, Atom('x "y"'), 0),))
    text = aut.to_dot()
    assert '\\"' in text
    if shutil.which("dot"):
        subprocess.run(["dot", "-Tsvg"], input=text.encode(), check=True, capture_output=True, timeout=60)


def test_big_automata_are_truncated() -> None:
    n = MAX_DRAWN_STATES + 20
    edges = (*((q, TRUE, q + 1) for q in range(n - 1)), (n - 1, TRUE, n - 1))
    aut = BuchiAutomaton((), n, 0, frozenset({n - 1}), edges)
    text = aut.to_dot(levels=progress_levels(aut))
    assert "…" in text and "(20 more states)" in text
    assert f"  {MAX_DRAWN_STATES - 1} -> more [style=dashed]" in text
    assert f" {MAX_DRAWN_STATES} [" not in text


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz dot is not installed")
def test_dot_accepts_the_drawings_and_repr_svg() -> None:
    aut = sample()
    for text in (aut.to_dot(), aut.to_dot(title="t", levels=progress_levels(aut), highlight_states=[0],
                                          highlight_edges=[(0, 0)])):
        subprocess.run(["dot", "-Tsvg"], input=text.encode(), check=True, capture_output=True, timeout=60)
    svg = aut._repr_svg_()
    assert svg is not None and "<svg" in svg


def test_repr_svg_is_none_without_dot(monkeypatch: pytest.MonkeyPatch) -> None:
    from ltlrl.render.notebook import PictureUnavailableWarning

    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.warns(PictureUnavailableWarning, match="apt-get install graphviz"):
        assert sample()._repr_svg_() is None


def test_many_propositions_print_common_literals_once() -> None:
    """A task's ``G !obs & G !collision`` is said once under the title, not on every edge."""
    from ltlrl.automata import translate
    from ltlrl.automata.dot import common_literals
    from ltlrl.ltl import evaluate, parse

    task = "F(pick1 & F drop1) & F(pick2 & F drop2) & G !obs & G !collision"
    aut = translate(task, backend="builtin")
    text = aut.to_dot(title=task)
    assert "every edge also requires !collision & !obs" in text
    edge_labels = [line for line in text.splitlines() if " -> " in line and "label=" in line]
    assert len(edge_labels) == len(aut.edges)
    assert not any("obs" in line or "collision" in line for line in edge_labels)
    assert '8 -> 8 [label="true"]' in text and '6 -> 8 [label="drop2"]' in text
    common, rest = common_literals(aut)
    for (_src, guard, _dst), short in zip(aut.edges, rest, strict=True):  # the same letters as before
        for bits in range(1 << len(aut.aps)):
            letter = frozenset(p for j, p in enumerate(aut.aps) if bits >> j & 1)
            assert evaluate(guard, [], [letter]) == evaluate(common & short, [], [letter])
    assert common == parse("!collision & !obs")
    # few propositions: whole guards, as before; and factor=False keeps them for any automaton
    small = translate("F goal & G !obs", backend="builtin")
    assert "every edge" not in small.to_dot() and "every edge" not in aut.to_dot(factor=False)
    assert "every edge also requires !obs" in small.to_dot(factor=True)


@pytest.mark.parametrize("task", ["G (a -> F b) & G (c -> F d) & G !e", "G F a & G F b & G !(a & b & c)",
                                  "F(pick1 & F drop1) & F(pick2 & F drop2) & G !obs & G !collision"])
def test_picture_guards_are_compact_and_mean_the_same(task: str) -> None:
    """Each drawn guard is the shorter of its DNF and CNF, and, with the common literals, the same letters."""
    import re

    from ltlrl.automata import translate
    from ltlrl.automata._bdd import algebra
    from ltlrl.automata.dot import common_literals, compact_guard_text
    from ltlrl.ltl import parse

    aut = translate(task, backend="builtin")
    text = aut.to_dot(id_prefix="q_")
    labels = {int(k): v for v, k in re.findall(r'label="([^"]*)", id="q_e(\d+)"', text)}
    assert len(labels) == len(aut.edges)
    common, _ = common_literals(aut)
    alg = algebra()
    index = {ap: j for j, ap in enumerate(aut.aps)}
    for k, (_src, guard, _dst) in enumerate(aut.edges):
        assert alg.from_formula(parse(labels[k]) & common, index) == alg.from_formula(guard, index)
        assert len(labels[k]) <= len(str(guard))
    assert compact_guard_text(("a", "b", "c", "d", "e"),
                              parse("!a & !c & !e | !a & d & !e | b & !c & !e | b & d & !e")) == \
        "(!a | b) & (!c | d) & !e"
