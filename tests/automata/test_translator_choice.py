"""Deterministic choices checked by inclusion (stage 8 of the built-in translator) and the inclusion test
against a deterministic automaton they rest on."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import formulas

from ltlrl.automata import BuchiAutomaton, _reduce
from ltlrl.automata._bdd import GuardAlgebra, algebra, no_cycle_gc
from ltlrl.automata._builtin import CHOICE_LIMIT, _atoms, _translate_ba, translate_builtin
from ltlrl.automata._reduce import (
    Ba,
    deterministic,
    deterministic_choice,
    included_in_deterministic,
    reduce_ba,
)
from ltlrl.automata._translate_expand import DEFAULT_MAX_EDGES, DEFAULT_MAX_STATES
from ltlrl.automata.patterns import spot_suite
from ltlrl.ltl import evaluate, parse
from ltlrl.ltl.formula import And, Formula, Not

APS = ("a", "b", "c")
LIMITS = {"max_states": DEFAULT_MAX_STATES, "max_edges": DEFAULT_MAX_EDGES}
LETTERS = st.frozensets(st.sampled_from(APS))
WORDS = st.lists(st.tuples(st.lists(LETTERS, max_size=4), st.lists(LETTERS, min_size=1, max_size=4)),
                 min_size=1, max_size=8)
HKRSS_30 = "G(p0 & p1 & !p2 & X p2 -> X(X !p1 | p2 U !p2 U p2 U (!p1 | p3)))"


def _index(*fs: Formula) -> dict[str, int]:
    return {ap: j for j, ap in enumerate(sorted(set().union(*(_atoms(f) for f in fs))))}


def _automaton(ba: Ba, g: GuardAlgebra, index: dict[str, int]) -> BuchiAutomaton:
    pairs = {(q, d): m for q, out in enumerate(ba.succ) for d, m in out.items()}
    accepting = (q for q in range(ba.n) if ba.acc[q])
    return BuchiAutomaton.from_guard_bdds(tuple(index), ba.n, ba.initial, accepting, pairs, "", guards=g)


@settings(max_examples=200, deadline=None)
@given(formulas(APS, max_depth=4), WORDS)
def test_deterministic_choices_keep_the_language(f: Formula, words: list) -> None:
    index = _index(f)
    g = algebra(None)
    with no_cycle_gc():
        ba = _translate_ba(f, index, g, LIMITS)
        chosen = deterministic_choice(ba, g, limit=CHOICE_LIMIT)
        if chosen is None:
            return
        assert deterministic(chosen, g) and chosen.n <= ba.n
        aut = _automaton(chosen, g, index)
    for prefix, cycle in words:
        assert aut.accepts(prefix, cycle) == evaluate(f, prefix, cycle), (str(f), prefix, cycle)


@settings(max_examples=200, deadline=None)
@given(formulas(APS, max_depth=3), formulas(APS, max_depth=3))
def test_inclusion_in_a_deterministic_automaton_is_implication(f: Formula, h: Formula) -> None:
    index = _index(f, h)
    g = algebra(None)
    with no_cycle_gc():
        d = _translate_ba(h, index, g, LIMITS)
        if not deterministic(d, g):
            d = deterministic_choice(d, g, limit=CHOICE_LIMIT) or d
        if not deterministic(d, g):
            return
        implies = not any(_translate_ba(And(f, Not(h)), index, g, LIMITS).acc)  # trim: empty iff no acc
        a = _translate_ba(f, index, g, LIMITS)
        assert included_in_deterministic(a, d, g) is implies, (str(f), str(h))


def test_a_choice_that_loses_words_is_refused() -> None:
    # F G a: 0 -true-> 0, 0 -a-> 1 -a-> 1 (accepting). Keeping 0 on the letter a accepts nothing, keeping 1
    # accepts only the words that never see !a after their first a: both deterministic, both smaller
    f = parse("F G a")
    index = _index(f)
    g = algebra(None)
    with no_cycle_gc():
        ba = _translate_ba(f, index, g, LIMITS)
        assert (ba.n, deterministic(ba, g)) == (2, False)
        a = g.var(0)
        stay = Ba(2, 0, ba.acc, ({0: ~a, 1: a}, {1: a}))
        assert not included_in_deterministic(ba, reduce_ba(stay, g), g)
        assert deterministic_choice(ba, g, limit=CHOICE_LIMIT) is None


def test_hkrss_30_reaches_spots_size(monkeypatch: pytest.MonkeyPatch) -> None:
    # an accepting state waiting for !p1 beside a non-accepting one that accepts !p1 and more: no direct
    # simulation relates them (one accepts, the other does not), the inclusion check drops the first.
    # Stage 4's dropping of needless accepting flags reaches the same size another way: kept out here.
    monkeypatch.setattr(_reduce, "thin_acceptance", lambda ba: None)
    f = parse(HKRSS_30)
    index = _index(f)
    g = algebra(None)
    with no_cycle_gc():
        # after stages 1-4 (7 states, 2^8 ways to choose) and reverse simulation
        ba = reduce_ba(_translate_ba(f, index, g, LIMITS), g, backward=True)
        chosen = deterministic_choice(ba, g, limit=CHOICE_LIMIT)
        assert chosen is not None
        assert (ba.n, deterministic(ba, g), chosen.n, deterministic(chosen, g)) == (6, False, 5, True)
        assert included_in_deterministic(ba, chosen, g) and included_in_deterministic(chosen, chosen, g)
        assert deterministic_choice(ba, g, limit=1) is None  # two ways to choose: past the limit


SUITE = {label: f for label, f, _ in spot_suite()}


@pytest.mark.parametrize(("f", "states"), [
    (SUITE["hkrss-30"], 5), (SUITE["dac-46"], 5), (SUITE["sb-21"], 6), (SUITE["!eh-12"], 8),
    (parse("!F G((b R c) R a)"), 2),  # a G F formula: 4 nondeterministic states before stage 8
], ids=["hkrss-30", "dac-46", "sb-21", "!eh-12", "GF"])
def test_translations_that_the_choices_make_deterministic(f: Formula, states: int) -> None:
    a = translate_builtin(f)
    assert (a.n_states, a.is_deterministic()) == (states, True)
