"""Built-in translator on Spot's benchmark families (genltl dac, eh, sb, hkrss, p and their negations).

Every one of the 320 formulas of Spot's own size table is pinned: at most Spot's ``ltl2tgba -B`` size, except
the formulas listed in ``LARGER_THAN_SPOT`` (with the size the built-in translator reaches today, which may
only go down). Each automaton is also checked semantically against the lasso evaluator.
"""

from __future__ import annotations

from functools import cache

import pytest

from ltlrl.automata import BuchiAutomaton
from ltlrl.automata._bdd import available_bdd_backends
from ltlrl.automata._builtin import translate_builtin
from ltlrl.automata.patterns import FAMILIES, SPOT_SIZES, pattern, spot_suite
from ltlrl.ltl import evaluate
from ltlrl.ltl.formula import Formula, Not

# label -> states the built-in translator needs where it is still above Spot's size (keep it shrinking).
LARGER_THAN_SPOT = {
    "dac-45": 10,
}
SUITE = spot_suite()


@cache
def aut(f: Formula) -> BuchiAutomaton:
    return translate_builtin(f)


def test_the_suite_is_spots_table() -> None:
    assert {k: len(v) for k, v in FAMILIES.items()} == {"dac": 55, "eh": 12, "sb": 27, "hkrss": 55, "p": 20}
    assert len(SUITE) == 320 and sum(s for _, _, s in SUITE) == 1206
    assert set(LARGER_THAN_SPOT) <= {label for label, _, _ in SUITE}


@pytest.mark.parametrize(("label", "f", "spot"), SUITE, ids=[label for label, _, _ in SUITE])
def test_size_at_most_spot_or_pinned(label: str, f: Formula, spot: int) -> None:
    a = aut(f)
    limit = LARGER_THAN_SPOT.get(label, spot)
    assert a.n_states <= limit, f"{label} {f}: {a.n_states} states, pinned {limit} (Spot {spot})"
    if label in LARGER_THAN_SPOT:  # the exceptions stay honest: drop an entry once it reaches Spot's size
        assert a.n_states > spot, f"{label} now has {a.n_states} <= Spot's {spot}: remove it from the list"


def test_totals() -> None:
    ours = sum(aut(f).n_states for _, f, _ in SUITE)
    spot = sum(s for _, _, s in SUITE)
    pinned = sum(LARGER_THAN_SPOT.get(label, s) for label, _, s in SUITE)
    # 1280 before the BDD rewrite, 1260 before co-simulation, 1232 before validity checks, 1224 before
    # suspended transient states, 1223 before weak-until rewriting, 1219 before merges checked against the
    # negation, 1194 before deterministic choices; Spot 1206
    assert ours <= pinned and ours <= 1193
    assert spot == 1206


@pytest.mark.parametrize(("label", "f", "spot"), SUITE, ids=[label for label, _, _ in SUITE])
def test_witness_lassos_agree_with_the_evaluator(label: str, f: Formula, spot: int) -> None:
    a, na = aut(f), aut(Not(f))
    for automaton, formula, truth in ((a, f, True), (na, f, False)):
        lasso = automaton.accepting_lasso()
        if lasso is None:
            continue
        assert evaluate(formula, *lasso) is truth, (label, lasso)
        assert a.accepts(*lasso) is truth and na.accepts(*lasso) is not truth, (label, lasso)


@pytest.mark.skipif("autoref" not in available_bdd_backends(), reason="dd not installed")
@pytest.mark.parametrize("family", ["eh", "sb", "p"])
def test_pure_python_bdds_give_the_same_automata(family: str) -> None:
    for n in range(1, len(FAMILIES[family]) + 1):
        if (family, n, False) not in SPOT_SIZES:
            continue
        f = pattern(family, n)
        assert translate_builtin(f, bdd="autoref") == aut(f), (family, n)
