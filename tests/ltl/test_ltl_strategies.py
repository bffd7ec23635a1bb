"""The shared strategies (tests/strategies.py) are importable and reach every node type."""

from __future__ import annotations

from hypothesis import given, settings
from strategies import formulas, lasso_words, letters, propositional_formulas

from ltlrl.ltl import (
    And,
    Atom,
    Const,
    Equiv,
    Finally,
    Formula,
    Globally,
    Implies,
    Next,
    Not,
    Or,
    Release,
    StrongRelease,
    Until,
    WeakUntil,
    Xor,
    atoms,
    is_propositional,
    subformulas,
)

ALL_NODES = [Const, Atom, Not, Next, Finally, Globally, And, Or, Implies, Equiv, Xor, Until, Release,
             WeakUntil, StrongRelease]


def _depth(f: object) -> int:
    kids = [getattr(f, n) for n in ("arg", "left", "right") if hasattr(f, n)]
    return 1 + max(map(_depth, kids)) if kids else 0


def test_formulas_reach_every_node_type() -> None:
    seen: set[type] = set()

    @settings(max_examples=200, database=None)
    @given(formulas())
    def collect(f: Formula) -> None:
        seen.update(type(g) for g in subformulas(f))

    collect()
    assert seen == set(ALL_NODES)


@settings(max_examples=50)
@given(formulas(aps=("p", "q"), max_depth=3))
def test_formulas_respect_aps_and_depth(f: object) -> None:
    assert atoms(f) <= {"p", "q"}  # type: ignore[arg-type]
    assert _depth(f) <= 3


@settings(max_examples=50)
@given(formulas(constants=False, operators=(Not, And, Until)))
def test_formulas_can_be_restricted(f: object) -> None:
    assert all(isinstance(g, Atom | Not | And | Until) for g in subformulas(f))  # type: ignore[arg-type]


@settings(max_examples=50)
@given(propositional_formulas())
def test_propositional_formulas_are_propositional(f: object) -> None:
    assert is_propositional(f)  # type: ignore[arg-type]


@settings(max_examples=50)
@given(letters(("a", "b")))
def test_letters_are_frozensets(letter: frozenset[str]) -> None:
    assert isinstance(letter, frozenset) and letter <= {"a", "b"}


@settings(max_examples=50)
@given(lasso_words(("a",), max_prefix=2, max_cycle=3))
def test_lasso_words_shape(word: tuple[list[frozenset[str]], list[frozenset[str]]]) -> None:
    prefix, cycle = word
    assert len(prefix) <= 2 and 1 <= len(cycle) <= 3
    assert all(isinstance(x, frozenset) and x <= {"a"} for x in prefix + cycle)
