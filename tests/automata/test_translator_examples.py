"""Built-in translator: size table (Spot ``ltl2tgba -B`` sizes), determinism, hand-checked words."""

from __future__ import annotations

import pytest

from ltlrl.automata._bdd import algebra, no_cycle_gc
from ltlrl.automata._builtin import translate_builtin
from ltlrl.automata._translate_expand import Pool
from ltlrl.errors import InvalidAutomatonError
from ltlrl.ltl import evaluate, parse
from ltlrl.ltl.formula import FALSE, TRUE, And, Atom, Finally

# formula -> (max states: the size Spot's `ltl2tgba -B` produces, must be deterministic)
SIZES = {
    "a U b": (2, True),
    "F a": (2, True),
    "G a": (1, True),
    "G F a": (2, True),
    "F G a": (2, False),
    "G F a & G F b": (3, True),
    "F a & F b & G !c": (4, True),
    "G (a -> F b)": (2, True),
    "F (a & F b)": (3, True),
    "G !c & F (a & F b)": (3, True),
    "a U (b U c)": (3, True),
    "G (a -> X b)": (2, True),
    "X X a": (4, True),
    "true": (1, True),
    "false": (1, True),
}


@pytest.mark.parametrize("text", SIZES)
def test_size_at_most_spot(text: str) -> None:
    aut = translate_builtin(parse(text))
    limit, deterministic = SIZES[text]
    assert aut.n_states <= limit, str(aut)
    if deterministic:
        assert aut.is_deterministic(), str(aut)


@pytest.mark.parametrize(
    ("text", "states"),
    [
        ("F r -> (!p U r)", 3),  # obligations get a minimal weak deterministic automaton
        ("G !q | F (q & F p)", 3),
        ("F a | G b", 3),
        ("G (q -> G p)", 2),
        ("!p W (p W (!p W (p W G !p)))", 5),
    ],
)
def test_obligations_become_minimal_weak_deterministic(text: str, states: int) -> None:
    aut = translate_builtin(parse(text))
    assert aut.is_deterministic() and aut.n_states <= states, str(aut)


@pytest.mark.parametrize("text", ["F G a", "G F a | F G b"])
def test_non_obligations_keep_their_nondeterministic_automaton(text: str) -> None:
    aut = translate_builtin(parse(text))
    assert not aut.is_deterministic()  # no deterministic Büchi automaton exists for F G a
    for prefix, cycle in [([{"b"}], [{"a"}]), ([], [{"a"}, set()]), ([], [{"b"}]), ([{"a"}], [set()])]:
        assert aut.accepts(prefix, cycle) == evaluate(parse(text), prefix, cycle)


def test_exact_shapes() -> None:
    gfa = translate_builtin(parse("G F a"))
    assert (gfa.n_states, len(gfa.accepting), gfa.is_complete()) == (2, 1, True)
    ga = translate_builtin(parse("G a"))
    assert ga.edges == ((0, Atom("a"), 0),) and ga.accepting == {0}
    xxa = translate_builtin(parse("X X a"))
    assert (xxa.initial, xxa.n_states) == (0, 4)
    assert (2, Atom("a"), 3) in xxa.edges and (3, TRUE, 3) in xxa.edges and 3 in xxa.accepting
    false = translate_builtin(FALSE)
    assert (false.n_states, false.accepting, false.edges) == (1, frozenset(), ())
    true = translate_builtin(TRUE)
    assert (true.n_states, true.accepting, true.edges) == (1, frozenset({0}), ((0, TRUE, 0),))


def test_guards_are_compact() -> None:
    aut = translate_builtin(parse("F a & F b & G !c"))
    guards = {str(g) for _, g, _ in aut.edges}
    assert "a & b & !c" in guards and "!c" in guards
    assert all(str(g).count("|") <= 1 for g in guards)


def test_aps_are_the_formula_atoms_even_when_simplified_away() -> None:
    aut = translate_builtin(parse("G (b | !b) & F a"))
    assert aut.aps == ("a", "b")
    assert aut.accepts([], [{"a"}]) and not aut.accepts([], [{"b"}])


def test_too_many_aps_is_a_clear_error() -> None:
    f = Finally(Atom("p0"))
    for i in range(1, 64):
        f = And(f, Atom(f"p{i}"))
    with pytest.raises(InvalidAutomatonError, match="at most 63"):
        translate_builtin(f)


A, B, AB, E = {"a"}, {"b"}, {"a", "b"}, set()

# (formula, prefix, cycle, expected) -- decided by hand from the semantics
HAND = [
    # W: a holds until b, or forever
    ("a W b", [A, A], [A], True),
    ("a W b", [A, B], [E], True),
    ("a W b", [A, E], [B], False),
    ("a W b", [], [B], True),
    # M: b holds until and including a step where a holds, which must come
    ("a M b", [B, B], [AB], True),
    ("a M b", [], [B], False),
    ("a M b", [B, A], [E], False),
    ("a M b", [AB], [E], True),
    # R: b holds until and including a step where a holds, or forever
    ("a R b", [], [B], True),
    ("a R b", [B, AB], [E], True),
    ("a R b", [B, A], [E], False),
    ("a R b", [E], [AB], False),
    # U
    ("a U b", [A, A, B], [E], True),
    ("a U b", [], [A], False),
    # xor and <->, also under temporal operators
    ("a xor b", [], [A], True),
    ("a xor b", [], [AB], False),
    ("G (a xor b)", [A, B], [A, B], True),
    ("G (a xor b)", [A, B], [AB], False),
    ("a <-> X b", [A, B], [E], True),
    ("a <-> X b", [E, B], [E], False),
    ("G (a <-> X b)", [], [A, B], True),
    ("G (a <-> X b)", [], [A, AB], False),
    ("G (a <-> X a)", [], [A], True),
    ("G (a <-> X a)", [A], [E], False),
    ("F a <-> G b", [], [B], False),
    ("F a <-> G b", [], [AB], True),
    ("F a <-> G b", [B], [E], True),
    ("F a <-> G b", [A, E], [B], False),
    ("F a <-> G b", [E], [E], True),
    # -> chains
    ("G (a -> X X b)", [A, E, B], [E], True),
    ("G (a -> X X b)", [A, B, E], [E], False),
    # X chains
    ("X X X a", [E, E, E], [A], True),
    ("X X X a", [A, A, A], [E], False),
    ("X !X a", [E, E], [A], False),
    ("X !X a", [E], [A, E], True),
    ("X (a & X b)", [E, A, B], [E], True),
    ("X (a & X b)", [A, E, B], [E], False),
    # constants
    ("true", [], [E], True),
    ("false", [], [E], False),
    ("a U false", [], [A], False),
    ("true U a", [E, E], [A], True),
    ("false R a", [], [A], True),
    ("G true & F false", [], [A], False),
    ("X true", [], [E], True),
    ("X false | a", [A], [E], True),
    # nesting
    ("G F a -> G F b", [], [A, E], False),
    ("G F a -> G F b", [], [AB], True),
    ("G F a -> G F b", [A], [E], True),
    ("F G a | G F b", [B], [A], True),
    ("F G a | G F b", [], [A, E], False),
    ("(a U b) W G !a", [A, A], [E], False),
    ("(a U b) W G !a", [A, B], [E], True),
    ("(a U b) M F a", [E, A], [E], False),
    ("(a U b) M F a", [E, A], [B], True),
    ("!(a U b) R (b M a)", [AB], [E], False),
    ("!(a U b) R (b M a)", [], [AB], True),
    ("F a W !X a", [], [E], True),  # valid: its weak deterministic automaton has a single block
    ("F a W !X a", [A], [A, E], True),
]


@pytest.mark.parametrize(("text", "prefix", "cycle", "expected"), HAND)
def test_hand_checked_words(text: str, prefix: list, cycle: list, expected: bool) -> None:
    f = parse(text)
    assert evaluate(f, prefix, cycle) == expected  # the hand verdict is right
    assert translate_builtin(f).accepts(prefix, cycle) == expected


@pytest.mark.parametrize(
    ("text", "other"),
    [
        ("a W b", "(a U b) | G a"),
        ("a M b", "b U (a & b)"),
        ("a R b", "!(!a U !b)"),
        ("a xor b", "!(a <-> b)"),
        ("a -> b", "!a | b"),
        ("F F a", "F a"),
        ("G G a", "G a"),
        ("F G F a", "G F a"),
        ("X a & X b", "X (a & b)"),
    ],
)
def test_equivalent_formulas_give_equal_languages(text: str, other: str) -> None:
    a1, a2 = translate_builtin(parse(text)), translate_builtin(parse(other))
    assert a1.n_states <= a2.n_states  # the left one is the (no larger) canonical form
    letters = [E, A, B, AB]
    for x in letters:
        for y in letters:
            for z in letters:
                assert a1.accepts([x, y], [z]) == a2.accepts([x, y], [z])
                assert a1.accepts([x], [y, z]) == a2.accepts([x], [y, z])


@pytest.mark.parametrize(
    ("text", "canonical"),
    [
        ("a U (b | G a)", "a W b"),  # Spot's rules: the G a / F a branch is the weak form's other case
        ("a U (b | c | G a)", "a W (b | c)"),
        ("a U G a", "G a"),
        ("a R (b & F a)", "a M b"),
        ("a R (b & c & F a)", "a M (b & c)"),
        ("a R F a", "F a"),
        ("G(a -> (b U (c | G b)))", "G(a -> b W c)"),
    ],
)
def test_weak_and_strong_forms_are_recognized(text: str, canonical: str) -> None:
    aps = {"a": 0, "b": 1, "c": 2}
    with no_cycle_gc():
        pool = Pool(len(aps), algebra())
        assert pool.from_formula(parse(text), aps) == pool.from_formula(parse(canonical), aps)
