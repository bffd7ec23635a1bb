"""Guards as letter sets: bit-parallel evaluation vs brute force; compact Quine–McCluskey formulas."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ltlrl.automata._guards import ap_masks, guard_formula, guard_letters, merge_edges
from ltlrl.errors import InvalidAutomatonError
from ltlrl.ltl import evaluate, parse, to_string
from ltlrl.ltl.formula import FALSE, TRUE, And, Atom, Formula, Not, Or, atoms

APS4 = ("a", "b", "c", "d")


def letter(aps: tuple[str, ...], code: int) -> frozenset[str]:
    return frozenset(ap for j, ap in enumerate(aps) if code >> j & 1)


def props(aps: tuple[str, ...]) -> st.SearchStrategy[Formula]:
    leaves = st.sampled_from([TRUE, FALSE, *(Atom(x) for x in aps)])
    return st.recursive(
        leaves,
        lambda inner: st.one_of(
            inner.map(Not),
            st.tuples(inner, inner).map(lambda t: And(*t)),
            st.tuples(inner, inner).map(lambda t: Or(*t)),
            st.tuples(inner, inner).map(lambda t: parse(f"({to_string(t[0])}) -> ({to_string(t[1])})")),
            st.tuples(inner, inner).map(lambda t: parse(f"({to_string(t[0])}) <-> ({to_string(t[1])})")),
            st.tuples(inner, inner).map(lambda t: parse(f"({to_string(t[0])}) xor ({to_string(t[1])})")),
        ),
        max_leaves=6,
    )


@given(props(APS4))
def test_guard_letters_matches_the_semantics(f: Formula) -> None:
    got = guard_letters(APS4, f)
    want = {k for k in range(16) if evaluate(f, [], [letter(APS4, k)])}
    assert got == want


@given(st.integers(0, 4).flatmap(lambda n: st.tuples(st.just(n), st.frozensets(st.integers(0, 2 ** n - 1)))))
def test_guard_formula_is_exact(case: tuple[int, frozenset[int]]) -> None:
    n, letters = case
    aps = APS4[:n]
    f = guard_formula(aps, letters)
    assert guard_letters(aps, f) == letters
    assert atoms(f) <= set(aps)
    assert parse(to_string(f)) == f  # printable and re-parsable
    if not letters:
        assert f == FALSE
    if len(letters) == 2 ** n:
        assert f == TRUE


@pytest.mark.parametrize(
    ("letters", "expect"),
    [
        ([1, 5], "a & !b"),  # over (a, b, c): a & !b, c free
        ([0, 1, 2, 3], "!c"),
        ([3, 4, 5, 6, 7], "(a & b) | c"),
        ([0, 1, 2, 3, 4, 5, 6, 7], "true"),
        ([], "false"),
        ([7], "a & b & c"),
        ([0, 1, 2, 4, 5, 6, 3], "!a | !b | !c"),
    ],
)
def test_guard_formula_is_compact_and_ordered(letters: list[int], expect: str) -> None:
    assert guard_formula(("a", "b", "c"), letters) == parse(expect)


def test_guard_formula_accepts_a_bitset_and_checks_range() -> None:
    assert guard_formula(("a",), 0b10) == Atom("a")
    with pytest.raises(InvalidAutomatonError, match="out of range"):
        guard_formula(("a",), [2])


def test_guard_errors() -> None:
    with pytest.raises(InvalidAutomatonError, match="temporal"):
        guard_letters(("a",), parse("F a"))
    with pytest.raises(InvalidAutomatonError, match="'b'"):
        guard_letters(("a",), Atom("b"))


def test_ap_masks() -> None:
    masks = ap_masks(3)
    for j, m in enumerate(masks):
        assert {k for k in range(8) if m >> k & 1} == {k for k in range(8) if k >> j & 1}


def test_merge_edges() -> None:
    edges = merge_edges(("a", "b"), {(1, 0): [0, 1, 2, 3], (0, 1): [1, 3], (0, 0): [0, 2], (0, 2): []})
    assert edges == ((0, Not(Atom("a")), 0), (0, Atom("a"), 1), (1, TRUE, 0))


def test_many_aps_guard_formula_is_exact() -> None:
    aps = tuple(f"p{i}" for i in range(8))
    letters = {k for k in range(256) if (k & 3) == 1 or k >> 7}
    f = guard_formula(aps, letters)
    assert guard_letters(aps, f) == letters
    assert to_string(f).count("|") == 1  # p0 & !p1 | p7
