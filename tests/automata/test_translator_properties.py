"""Built-in translator vs the lasso evaluator: random formulas (all operators) on random lasso words."""

from __future__ import annotations

from functools import lru_cache

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import formulas, lasso_words

from ltlrl.automata import BuchiAutomaton
from ltlrl.automata._builtin import translate_builtin
from ltlrl.ltl import evaluate
from ltlrl.ltl.formula import FALSE, And, Finally, Formula, Globally, Next, Not, Or, Release, Until

APS = ("a", "b", "c", "d")
# Under the ci profile (max_examples=300) the main property runs 3000 formulas; under dev (100) 300.
MAIN_EXAMPLES = 3000 if settings().max_examples >= 300 else 300
SIDE_EXAMPLES = max(settings().max_examples, 100)
WORDS = st.lists(lasso_words(APS, max_prefix=4, max_cycle=4), min_size=1, max_size=6)
# The main property draws letters as integers (bit j <=> APS[j]): the same words, much cheaper to generate.
_LETTER = st.integers(0, 2 ** len(APS) - 1).map(
    lambda k: frozenset(x for j, x in enumerate(APS) if k >> j & 1))
FAST_WORDS = st.lists(st.tuples(st.lists(_LETTER, max_size=4), st.lists(_LETTER, min_size=1, max_size=4)),
                      min_size=1, max_size=6)


@lru_cache(maxsize=4096)
def aut(f: Formula) -> BuchiAutomaton:
    return translate_builtin(f)


@settings(max_examples=MAIN_EXAMPLES)
@given(formulas(APS, max_depth=5), FAST_WORDS)
def test_translation_agrees_with_the_evaluator(f: Formula, words: list) -> None:
    a = aut(f)
    assert a.aps == tuple(sorted(a.aps))
    for prefix, cycle in words:
        assert a.accepts(prefix, cycle) == evaluate(f, prefix, cycle), (str(f), prefix, cycle)


@settings(max_examples=SIDE_EXAMPLES)
@given(formulas(APS, max_depth=5), WORDS)
def test_negation_gives_the_complement_language(f: Formula, words: list) -> None:
    a, na = aut(f), aut(Not(f))
    for prefix, cycle in words:
        assert na.accepts(prefix, cycle) != a.accepts(prefix, cycle), (str(f), prefix, cycle)


@settings(max_examples=SIDE_EXAMPLES)
@given(formulas(APS, max_depth=5), FAST_WORDS)
def test_hoa_round_trip_preserves_acceptance(f: Formula, words: list) -> None:
    a = aut(f)
    b = BuchiAutomaton.from_hoa(a.to_hoa())
    assert b.n_states == a.n_states and b.accepting == a.accepting
    for prefix, cycle in words:
        assert b.accepts(prefix, cycle) == a.accepts(prefix, cycle)


@settings(max_examples=SIDE_EXAMPLES)
@given(formulas(APS, max_depth=5), st.lists(FAST_WORDS.map(lambda ws: ws[0]), min_size=4, max_size=8))
def test_accepting_lasso_is_a_model_and_empty_means_unsatisfiable(f: Formula, words: list) -> None:
    a = aut(f)
    lasso = a.accepting_lasso()
    if lasso is None:
        assert a.is_empty()
        for prefix, cycle in words:
            assert not evaluate(f, prefix, cycle), (str(f), prefix, cycle)
    else:
        assert evaluate(f, *lasso), (str(f), lasso)


@settings(max_examples=SIDE_EXAMPLES)
@given(formulas(APS, max_depth=4))
def test_output_is_trim_with_one_satisfiable_guard_per_edge(f: Formula) -> None:
    a = aut(f)
    assert all(guard != FALSE for _, guard, _ in a.edges)
    assert len({(src, dst) for src, _, dst in a.edges}) == len(a.edges)  # one guard per pair of states
    if a.is_empty():
        assert a.n_states == 1 and not a.accepting and not a.edges
    else:
        assert a.live_states() == frozenset(range(a.n_states))


def _weak_until_shapes(a: Formula, b: Formula, c: Formula) -> list[Formula]:
    """Formulas the translator rewrites into one ``a W b`` or ``a M b`` (and near misses to leave alone)."""
    return [
        Or(Globally(a), Until(a, b)),
        Or(Globally(a), Finally(And(Not(a), Finally(b)))),  # F(!a & e), e eventual
        Or(Globally(a), Finally(And(Not(a), b))),  # b not eventual: F(!a & b) is not a U (!a & b)
        Or(c, Or(Next(Globally(a)), Next(Finally(And(Not(a), Finally(b)))))),  # X merged first
        Globally(Or(c, Or(Next(Globally(Not(a))), Next(Until(Not(a), And(a, Finally(b))))))),
        Or(Next(Globally(a)), Next(c)),  # X c | X d with no W to make
        Until(a, Or(b, Globally(a))),  # a U (b | G a) = a W b
        Until(a, Or(b, Or(c, Globally(a)))),
        Until(a, Or(b, Globally(c))),  # near miss: G of another formula
        Release(a, And(b, Finally(a))),  # a R (b & F a) = a M b
        Release(a, And(b, And(c, Finally(a)))),
        Release(a, And(b, Finally(c))),
    ]


@settings(max_examples=SIDE_EXAMPLES)
@given(formulas(APS, max_depth=2), formulas(APS, max_depth=2), formulas(APS, max_depth=2), FAST_WORDS)
def test_weak_until_rewriting_keeps_the_language(a: Formula, b: Formula, c: Formula, words: list) -> None:
    for f in _weak_until_shapes(a, b, c):
        automaton = aut(f)
        for prefix, cycle in words:
            assert automaton.accepts(prefix, cycle) == evaluate(f, prefix, cycle), (str(f), prefix, cycle)


@pytest.mark.parametrize("text", ["G F a & G F b & G F c", "G (a -> F b) & G (c -> F d)", "F G a | G F b"])
def test_translation_is_deterministic_in_output(text: str) -> None:
    from ltlrl.ltl import parse

    assert translate_builtin(parse(text)) == translate_builtin(parse(text))
