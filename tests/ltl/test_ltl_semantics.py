"""The lasso evaluator: hand-checked verdicts, an independent quantifier-based reference, dualities."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from strategies import formulas, lasso_words, letters, propositional_formulas

from ltlrl.ltl import (
    And,
    Atom,
    BinaryOp,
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
    UnaryOp,
    Until,
    WeakUntil,
    Xor,
    evaluate,
    evaluate_positions,
    holds,
    parse,
)

Lasso = tuple[list[frozenset[str]], list[frozenset[str]]]

E: frozenset[str] = frozenset()
A = frozenset({"a"})
B = frozenset({"b"})
AB = frozenset({"a", "b"})


# An independent reference: the textbook quantifier semantics over the infinite word, where position
# i >= p + c is position p + (i - p) % c. From any position the suffix visits at most n = p + c distinct
# positions, so "exists j >= i" only needs j < i + n.
def _reference(f: Formula, prefix: list[frozenset[str]], cycle: list[frozenset[str]]) -> bool:
    p, n = len(prefix), len(prefix) + len(cycle)
    word = prefix + cycle

    def norm(i: int) -> int:
        return i if i < n else p + (i - p) % len(cycle)

    def sat(g: Formula, i: int) -> bool:
        i = norm(i)
        if isinstance(g, Const):
            return g.value
        if isinstance(g, Atom):
            return g.name in word[i]
        if isinstance(g, Not):
            return not sat(g.arg, i)
        if isinstance(g, Next):
            return sat(g.arg, i + 1)
        if isinstance(g, Finally):
            return any(sat(g.arg, j) for j in range(i, i + n))
        if isinstance(g, Globally):
            return all(sat(g.arg, j) for j in range(i, i + n))
        assert isinstance(g, BinaryOp)
        a, b = g.left, g.right
        if isinstance(g, And):
            return sat(a, i) and sat(b, i)
        if isinstance(g, Or):
            return sat(a, i) or sat(b, i)
        if isinstance(g, Implies):
            return not sat(a, i) or sat(b, i)
        if isinstance(g, Equiv):
            return sat(a, i) == sat(b, i)
        if isinstance(g, Xor):
            return sat(a, i) != sat(b, i)
        until = any(sat(b, j) and all(sat(a, k) for k in range(i, j)) for j in range(i, i + n))
        always_a = all(sat(a, j) for j in range(i, i + n))
        if isinstance(g, Until):
            return until
        if isinstance(g, WeakUntil):
            return until or always_a
        # a R b = !(!a U !b): b holds up to and including the first a, or forever
        release = not any(not sat(b, j) and all(not sat(a, k) for k in range(i, j)) for j in range(i, i + n))
        if isinstance(g, Release):
            return release
        assert isinstance(g, StrongRelease)
        return release and any(sat(a, j) for j in range(i, i + n))

    return sat(f, 0)


CASES = [
    # (formula, prefix, cycle, expected)
    ("a", [A], [E], True),
    ("a", [], [E, A], False),
    ("true", [], [E], True),
    ("false", [], [E], False),
    ("!a", [], [E], True),
    # X, including across the loop-back point: the successor of the last position is the cycle start
    ("X a", [E], [A], True),
    ("X a", [], [E, A], True),
    ("X X a", [], [E, A], False),
    ("X X a", [E], [A, E], False),
    ("X X X a", [E], [A, E], True),
    # F, G, and their combinations on cycles
    ("F a", [E, E], [E, A], True),
    ("F a", [A], [E], True),
    ("G a", [A, A], [A], True),
    ("G a", [A], [A, E], False),
    ("G F a", [A, A], [E], False),
    ("G F a", [E], [E, A], True),
    ("F G a", [E, E], [A], True),
    ("F G a", [A], [A, E], False),
    ("G F a & F G !a", [], [A, E], False),
    # U: b only in the cycle; a must hold all the way
    ("a U b", [A, A], [B], True),
    ("a U b", [A, E], [B], False),
    ("a U b", [], [A], False),
    ("a U b", [B], [E], True),
    # R: b forever is enough; otherwise b holds until (and including) a
    ("a R b", [], [B], True),
    ("a R b", [B, AB], [E], True),
    ("a R b", [B, A], [E], False),
    ("a R b", [E], [B], False),
    # W vs U: W also holds when b never comes but a holds forever
    ("a W b", [], [A], True),
    ("a U b", [], [A], False),
    ("a W b", [A], [E], False),
    # M vs R: M also needs a to come
    ("a M b", [], [B], False),
    ("a R b", [], [B], True),
    ("a M b", [B], [AB], True),
    ("a M b", [B, E], [AB], False),
    # Boolean connectives
    ("a -> b", [A], [E], False),
    ("a -> b", [E], [E], True),
    ("a <-> b", [AB], [E], True),
    ("a <-> b", [A], [E], False),
    ("a xor b", [A], [E], True),
    ("a xor b", [AB], [E], False),
    # nesting
    ("G (a -> X b)", [], [A, B], True),
    ("G (a -> X b)", [], [A, E], False),
    ("F (a & X !a)", [], [A], False),
    ("G (a -> F b)", [A, E, E], [A, E, B], True),
    ("G (a -> F b)", [B], [A, E], False),
]


@pytest.mark.parametrize(("text", "prefix", "cycle", "expected"), CASES)
def test_hand_checked(text: str, prefix: list[frozenset[str]], cycle: list[frozenset[str]],
                      expected: bool) -> None:
    f = parse(text)
    assert evaluate(f, prefix, cycle) is expected
    assert _reference(f, prefix, cycle) is expected  # the reference agrees with the hand-checked truth


def test_positions_and_string_input() -> None:
    assert evaluate_positions("F b", [E, E], [A, B]) == (True, True, True, True)
    assert evaluate_positions("a U b", [A, E], [A, B]) == (False, False, True, True)
    assert evaluate_positions("X a", [E], [A, E]) == (True, False, True)
    assert evaluate("G F a", [], [{"a"}, set()])
    assert evaluate(parse("a"), [], [["a"]])  # any iterable of names is a letter


def test_bad_inputs() -> None:
    with pytest.raises(ValueError, match=r"cycle .* at least one letter"):
        evaluate("a", [A], [])
    with pytest.raises(TypeError, match="string 'a'"):
        evaluate("a", [], ["a"])
    with pytest.raises(TypeError, match="not strings"):
        evaluate("a", [], "a")
    with pytest.raises(TypeError, match="Formula"):
        evaluate(42, [], [E])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="propositional"):
        holds("X a", A)


def test_holds() -> None:
    assert holds("a & !b", {"a"}) and not holds("a & !b", {"a", "b"})
    assert holds("a xor b", ["b"]) and holds("true", set()) and not holds("false", set())


def test_long_word_and_deep_formula() -> None:
    # F over a long cycle, and deep X chains without recursion problems
    cycle = [E] * 500 + [A]
    assert evaluate("G F a", [E] * 300, cycle)
    f: Formula = Atom("a")
    for _ in range(2000):
        f = Next(f)
    assert evaluate(f, [E] * 2000, [A])
    assert not evaluate(f, [E] * 2001, [A])


@given(formulas(aps=("a", "b", "c"), max_depth=4), lasso_words(("a", "b", "c"), 3, 3))
def test_matches_reference(f: Formula, word: Lasso) -> None:
    assert evaluate(f, *word) == _reference(f, *word)


@settings(max_examples=150)
@given(formulas(aps=("a", "b"), max_depth=4), lasso_words(("a", "b")))
def test_negation_flips(f: Formula, word: Lasso) -> None:
    assert evaluate(Not(f), *word) is not evaluate(f, *word)


@given(formulas(aps=("a", "b"), max_depth=3), formulas(aps=("a", "b"), max_depth=3), lasso_words(("a", "b")))
def test_expansion_laws(f: Formula, g: Formula, word: Lasso) -> None:
    def same(x: Formula, y: Formula) -> bool:
        return evaluate_positions(x, *word) == evaluate_positions(y, *word)

    assert same(Until(f, g), Or(g, And(f, Next(Until(f, g)))))
    assert same(Release(f, g), And(g, Or(f, Next(Release(f, g)))))
    assert same(WeakUntil(f, g), Or(Until(f, g), Globally(f)))
    assert same(StrongRelease(f, g), And(Release(f, g), Finally(f)))
    assert same(Not(Until(f, g)), Release(Not(f), Not(g)))
    assert same(Not(WeakUntil(f, g)), StrongRelease(Not(f), Not(g)))
    assert same(Finally(g), Until(Const(True), g))
    assert same(Globally(g), Not(Finally(Not(g))))
    assert same(Not(Next(g)), Next(Not(g)))


@settings(max_examples=150)
@given(formulas(aps=("a", "b"), max_depth=4), lasso_words(("a", "b"), 3, 3), lasso_words(("a", "b"), 0, 3))
def test_lasso_representation_does_not_matter(f: Formula, word: Lasso, extra: Lasso) -> None:
    # Unrolling the cycle once more, or rotating it into the prefix, denotes the same infinite word.
    prefix, cycle = word
    assert evaluate(f, prefix, cycle) == evaluate(f, prefix, cycle + cycle)
    assert evaluate(f, prefix, cycle) == evaluate(f, prefix + cycle[:1], cycle[1:] + cycle[:1])


@settings(max_examples=100)
@given(propositional_formulas(("a", "b", "c")), letters(("a", "b", "c")))
def test_holds_is_evaluate_on_one_letter(f: Formula, letter: frozenset[str]) -> None:
    assert holds(f, letter) == evaluate(f, [], [letter]) == evaluate(f, [letter], [E])


def test_every_operator_is_covered() -> None:
    used = {type(parse(text)) for text, *_ in CASES}
    assert used >= {Const, Atom, Not, Next, Finally, Globally, And, Implies, Equiv, Xor, Until, Release,
                    WeakUntil, StrongRelease}
    assert all(issubclass(c, UnaryOp | BinaryOp | Atom | Const) for c in used)
