"""Shared Hypothesis strategies: LTL formulas, letters and lasso words (``from strategies import ...``)."""

from __future__ import annotations

from collections.abc import Sequence

from hypothesis import strategies as st

from ltlrl.ltl import (
    FALSE,
    TRUE,
    And,
    Atom,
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
)

__all__ = [
    "BINARY_BOOLEAN",
    "BINARY_TEMPORAL",
    "UNARY_TEMPORAL",
    "formulas",
    "lasso_words",
    "letters",
    "propositional_formulas",
]

UNARY_TEMPORAL = (Next, Finally, Globally)
BINARY_BOOLEAN = (And, Or, Implies, Equiv, Xor)
BINARY_TEMPORAL = (Until, Release, WeakUntil, StrongRelease)


def _tree(
    leaves: st.SearchStrategy[Formula],
    unary: Sequence[type],
    binary: Sequence[type],
    max_depth: int,
) -> st.SearchStrategy[Formula]:
    """Formulas of depth at most ``max_depth`` over ``leaves``, built level by level.

    At each level a node is a leaf (1/4), a unary node (1/4) or a binary node (1/2), which keeps the
    average size moderate (about 11 nodes at depth 5) while every operator appears; shrinking goes
    towards leaves and towards the first operator of each list.
    """
    strategy = leaves
    for _ in range(max_depth):
        sub = strategy
        choices: list[st.SearchStrategy[Formula]] = [leaves]
        if unary:
            choices.append(st.builds(lambda cls, a: cls(a), st.sampled_from(list(unary)), sub))
        if binary:
            node = st.builds(lambda cls, a, b: cls(a, b), st.sampled_from(list(binary)), sub, sub)
            choices += [node, node]
        strategy = st.one_of(choices)
    return strategy


def _leaves(aps: Sequence[str], constants: bool) -> st.SearchStrategy[Formula]:
    if not aps and not constants:
        raise ValueError("need at least one atomic proposition or constants=True")
    atoms = [Atom(a) for a in aps]
    return st.sampled_from(atoms + ([TRUE, FALSE] if constants else []))


def formulas(
    aps: Sequence[str] = ("a", "b", "c", "d"),
    max_depth: int = 5,
    *,
    constants: bool = True,
    operators: Sequence[type] | None = None,
) -> st.SearchStrategy[Formula]:
    """Random LTL formulas over ``aps`` of depth at most ``max_depth``, using every node type.

    Parameters
    ----------
    aps : sequence of str
        The atomic propositions that may appear.
    max_depth : int
        Maximal nesting depth (an atom has depth 0).
    constants : bool
        Whether ``true`` and ``false`` may appear as leaves.
    operators : sequence of node classes, optional
        Restrict the operators (e.g. ``(Not, And, Or, Next, Until)``); default: all of
        ``Not X F G & | -> <-> xor U R W M``.
    """
    ops = list(operators) if operators is not None else [Not, *UNARY_TEMPORAL, *BINARY_BOOLEAN,
                                                          *BINARY_TEMPORAL]
    unary = [c for c in ops if c in (Not, *UNARY_TEMPORAL)]
    binary = [c for c in ops if c in (*BINARY_BOOLEAN, *BINARY_TEMPORAL)]
    return _tree(_leaves(aps, constants), unary, binary, max_depth)


def propositional_formulas(
    aps: Sequence[str] = ("a", "b", "c", "d"),
    max_depth: int = 4,
    *,
    constants: bool = True,
) -> st.SearchStrategy[Formula]:
    """Random formulas without temporal operators (``! & | -> <-> xor``, atoms, constants)."""
    return _tree(_leaves(aps, constants), [Not], list(BINARY_BOOLEAN), max_depth)


def letters(aps: Sequence[str] = ("a", "b", "c", "d")) -> st.SearchStrategy[frozenset[str]]:
    """Letters: the set of propositions true at a step, as a frozenset (possibly empty)."""
    return st.frozensets(st.sampled_from(list(aps))) if aps else st.just(frozenset())


def lasso_words(
    aps: Sequence[str] = ("a", "b", "c", "d"),
    max_prefix: int = 4,
    max_cycle: int = 4,
) -> st.SearchStrategy[tuple[list[frozenset[str]], list[frozenset[str]]]]:
    """Lasso words ``(prefix, cycle)``: lists of letters, ``len(prefix) <= max_prefix``,
    ``1 <= len(cycle) <= max_cycle``; the word is prefix · cycle^ω."""
    letter = letters(aps)
    return st.tuples(
        st.lists(letter, max_size=max_prefix),
        st.lists(letter, min_size=1, max_size=max_cycle),
    )
