"""Merges checked against the negation's automaton (stage 6 of the built-in translator) and the product
emptiness check they rest on; accepting flags dropped where every cycle has another (stage 4)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import formulas

from ltlrl.automata import _builtin, _reduce
from ltlrl.automata._bdd import algebra, no_cycle_gc
from ltlrl.automata._builtin import _atoms, _translate_ba, translate_builtin
from ltlrl.automata._reduce import (
    Ba,
    _collapse,
    _pair_graph,
    _quotient_meets,
    intersection_nonempty,
    merge_checked,
    thin_acceptance,
)
from ltlrl.automata._translate_expand import DEFAULT_MAX_EDGES, DEFAULT_MAX_STATES
from ltlrl.ltl import evaluate, parse
from ltlrl.ltl.formula import And, Formula, Not

APS = ("a", "b", "c")
LIMITS = {"max_states": DEFAULT_MAX_STATES, "max_edges": DEFAULT_MAX_EDGES}
LETTERS = st.frozensets(st.sampled_from(APS))
WORDS = st.lists(st.tuples(st.lists(LETTERS, max_size=4), st.lists(LETTERS, min_size=1, max_size=4)),
                 min_size=1, max_size=8)


def _index(*fs: Formula) -> dict[str, int]:
    return {ap: j for j, ap in enumerate(sorted(set().union(*(_atoms(f) for f in fs))))}


def _accepts(ba: Ba, g, index: dict[str, int], prefix: list, cycle: list) -> bool:
    """Whether ``ba`` accepts the lasso ``prefix cycle^ω`` (runs over (state, position) pairs)."""
    codes = [sum(1 << index[x] for x in w if x in index) for w in [*prefix, *cycle]]
    k, n = len(prefix), len(prefix) + len(cycle)
    nxt = [j + 1 if j + 1 < n else k for j in range(n)]
    start = (ba.initial, 0)
    seen = {start}
    order = [start]
    edges: dict[tuple[int, int], list[tuple[int, int]]] = {}
    while order:
        q, j = order.pop()
        out = [(d, nxt[j]) for d, m in ba.succ[q].items() if g.evaluate(m, codes[j])]
        edges[(q, j)] = out
        for y in out:
            if y not in seen:
                seen.add(y)
                order.append(y)
    # an accepting node (on the cycle part) that reaches itself
    for x in seen:
        if not ba.acc[x[0]] or x[1] < k:
            continue
        stack, reach = list(edges[x]), set()
        while stack:
            y = stack.pop()
            if y == x:
                return True
            if y not in reach:
                reach.add(y)
                stack.extend(edges[y])
    return False


@settings(max_examples=200, deadline=None)
@given(formulas(APS, max_depth=4), WORDS)
def test_checked_merges_keep_the_language(f: Formula, words: list) -> None:
    index = _index(f)
    g = algebra(None)
    with no_cycle_gc():
        ba = _translate_ba(f, index, g, LIMITS)
        neg = _translate_ba(Not(f), index, g, LIMITS)
        merged = merge_checked(ba, neg, g)
        assert merged.n <= ba.n
        for prefix, cycle in words:
            assert _accepts(merged, g, index, prefix, cycle) == evaluate(f, prefix, cycle), (str(f), prefix,
                                                                                              cycle)


@settings(max_examples=200, deadline=None)
@given(formulas(APS, max_depth=3), formulas(APS, max_depth=3))
def test_intersection_is_nonempty_iff_the_conjunction_is_satisfiable(f: Formula, h: Formula) -> None:
    index = _index(f, h)
    g = algebra(None)
    with no_cycle_gc():
        both = _translate_ba(And(f, h), index, g, LIMITS)
        satisfiable = any(both.acc)  # the tableau's result is trim: no accepting state iff empty
        assert intersection_nonempty(_translate_ba(f, index, g, LIMITS), _translate_ba(h, index, g, LIMITS),
                                     g) is satisfiable


@settings(max_examples=200, deadline=None)
@given(formulas(APS, max_depth=4), st.data())
def test_the_on_the_fly_check_of_a_quotient_agrees_with_the_product(f: Formula, data: st.DataObject) -> None:
    index = _index(f)
    g = algebra(None)
    with no_cycle_gc():
        ba = _translate_ba(f, index, g, LIMITS)
        neg = _translate_ba(Not(f), index, g, LIMITS)
        base = _pair_graph(ba, neg, g)
        for _ in range(4):
            rep: list[int] = []  # a random partition: each state joins an earlier one's class or its own
            for s in range(ba.n):
                r = data.draw(st.integers(0, s))
                rep.append(s if r == s else rep[r])
            assert _quotient_meets(ba, neg, base, rep) is intersection_nonempty(_collapse(ba, rep, ba.acc, g),
                                                                                 neg, g)


def test_a_merge_that_adds_words_is_refused() -> None:
    f = parse("X X a")  # four states in a chain; any merge of two of them accepts more words
    index = _index(f)
    g = algebra(None)
    with no_cycle_gc():
        ba = _translate_ba(f, index, g, LIMITS)
        neg = _translate_ba(Not(f), index, g, LIMITS)
        everything = _collapse(ba, [0] * ba.n, ba.acc, g)
        assert intersection_nonempty(everything, neg, g)
        assert merge_checked(ba, neg, g) == ba


def test_merges_no_simulation_finds() -> None:
    # sb-21: after the tableau, degeneralization and simulation 11 states; Spot's ltl2tgba -B needs 6
    f = parse("G(p1 | G F p0) & G(p2 | G F !p0) | G p1 | G p2")
    index = _index(f)
    g = algebra(None)
    with no_cycle_gc():
        ba = _translate_ba(f, index, g, LIMITS)
        merged = merge_checked(ba, _translate_ba(Not(f), index, g, LIMITS), g)
    assert (ba.n, merged.n) == (11, 6)


@settings(max_examples=200, deadline=None)
@given(formulas(APS, max_depth=4), WORDS)
def test_thinned_acceptance_keeps_the_language(f: Formula, words: list) -> None:
    index = _index(f)
    g = algebra(None)
    with no_cycle_gc():
        ba = _translate_ba(f, index, g, LIMITS)
        thin = thin_acceptance(ba) or ba
        assert all(ba.acc[q] or not thin.acc[q] for q in range(ba.n))  # flags only go
        for prefix, cycle in words:
            assert _accepts(thin, g, index, prefix, cycle) == evaluate(f, prefix, cycle), (str(f), prefix,
                                                                                            cycle)


def test_thinning_checks_each_flag_against_the_flags_left() -> None:
    g = algebra(None)
    with no_cycle_gc():
        # 0 -> 1 -> 0 -> 0, all accepting: either flag of the 2-cycle may go, not both; 0's self-loop keeps
        # 0's; then 1 needs none (its only cycle visits 0)
        two = Ba(2, 0, (True, True), ({1: g.true, 0: g.true}, {0: g.true}))
        assert thin_acceptance(two) == Ba(2, 0, (True, False), two.succ)
        ring = Ba(2, 0, (True, True), ({1: g.true}, {0: g.true}))  # only the 2-cycle: one flag stays
        assert sum(thin_acceptance(ring).acc) == 1
        assert thin_acceptance(Ba(1, 0, (True,), ({0: g.true},))) is None  # the only accepting state


def test_flags_not_needed_stop_hiding_a_simulation(monkeypatch: pytest.MonkeyPatch) -> None:
    # hkrss-30: the state waiting for X !p1 is accepting only because its successor is; the state of the
    # until chain simulates it once the flag is gone (Spot's ltl2tgba -B: 5 states)
    # (stage 8's checked deterministic choices reach 5 states another way: kept out here)
    f = parse("G(p0 & p1 & !p2 & X p2 -> X(X !p1 | p2 U !p2 U p2 U (!p1 | p3)))")
    monkeypatch.setattr(_builtin, "deterministic_choice", lambda ba, g, limit: None)
    assert translate_builtin(f).n_states == 5
    monkeypatch.setattr(_reduce, "thin_acceptance", lambda ba: None)
    assert translate_builtin(f).n_states == 6
