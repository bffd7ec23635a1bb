"""Decide LTL formulas on lasso words prefix·cycle^ω straight from the semantics, without automata."""

from __future__ import annotations

from collections.abc import Iterable, Sequence, Set
from functools import lru_cache
from typing import TypeAlias

from ltlrl.ltl.formula import (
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
)

__all__ = ["LassoWord", "Letter", "Word", "evaluate", "evaluate_positions", "holds"]

#: The set of atomic propositions true at one step.
Letter: TypeAlias = frozenset[str]
#: A finite sequence of letters (the prefix or the cycle of a lasso word).
Word: TypeAlias = Sequence[Letter]
#: ``(prefix, cycle)``, meaning prefix · cycle^ω; the cycle is non-empty.
LassoWord: TypeAlias = tuple[Word, Word]

# Opcodes of the compiled program (one instruction per distinct subformula, children first).
_ATOM, _CONST, _NOT, _NEXT, _F, _G, _AND, _OR, _IMPL, _EQUIV, _XOR, _U, _R, _W, _M = range(15)
_OPCODE: dict[type, int] = {
    Not: _NOT, Next: _NEXT, Finally: _F, Globally: _G, And: _AND, Or: _OR, Implies: _IMPL,
    Equiv: _EQUIV, Xor: _XOR, Until: _U, Release: _R, WeakUntil: _W, StrongRelease: _M,
}

_TEMPORAL_OPS = frozenset({_NEXT, _F, _G, _U, _R, _W, _M})

_Instr = tuple[int, int, int]  # (opcode, atom number / const value / left index, right index)


def _compile_uncached(f: Formula) -> tuple[tuple[_Instr, ...], tuple[str, ...]]:
    index: dict[int, int] = {}
    program: list[_Instr] = []
    names: dict[str, int] = {}
    stack: list[tuple[Formula, bool]] = [(f, False)]
    while stack:
        node, expanded = stack.pop()
        if id(node) in index:
            continue
        if isinstance(node, Atom):
            instr: _Instr = (_ATOM, names.setdefault(node.name, len(names)), 0)
        elif isinstance(node, Const):
            instr = (_CONST, int(bool(node.value)), 0)
        elif not expanded:
            stack.append((node, True))
            if isinstance(node, BinaryOp):
                stack.append((node.right, False))
                stack.append((node.left, False))
            elif isinstance(node, UnaryOp):
                stack.append((node.arg, False))
            else:
                raise TypeError(f"not a formula node: {node!r}")
            continue
        elif isinstance(node, UnaryOp):
            instr = (_OPCODE[type(node)], index[id(node.arg)], 0)
        else:
            assert isinstance(node, BinaryOp)
            instr = (_OPCODE[type(node)], index[id(node.left)], index[id(node.right)])
        index[id(node)] = len(program)
        program.append(instr)
    return tuple(program), tuple(names)


@lru_cache(maxsize=8192)
def _compile_cached(f: Formula) -> tuple[tuple[_Instr, ...], tuple[str, ...]]:
    return _compile_uncached(f)


def _compile(f: Formula) -> tuple[tuple[_Instr, ...], tuple[str, ...]]:
    try:
        return _compile_cached(f)
    except RecursionError:  # hashing a very deep tree: skip the cache
        return _compile_uncached(f)


def _as_formula(formula: Formula | str) -> Formula:
    if isinstance(formula, str):
        from ltlrl.ltl.parser import parse

        return parse(formula)
    if not isinstance(formula, Formula):
        raise TypeError(f"expected a Formula or a formula string, got {type(formula).__name__}")
    return formula


def _letters(prefix: Iterable[Iterable[str]], cycle: Iterable[Iterable[str]]) -> tuple[list[Set[str]], int]:
    """All letters of the lasso as sets, and the length of the prefix."""
    if isinstance(prefix, str) or isinstance(cycle, str):
        raise TypeError("prefix and cycle must be sequences of letters (sets of proposition names), "
                        "not strings")
    pre = list(prefix)
    cyc = list(cycle)
    if not cyc:
        raise ValueError("the cycle of a lasso word must contain at least one letter (prefix · cycle^ω)")
    letters: list[Set[str]] = []
    for letter in pre + cyc:
        if isinstance(letter, frozenset | set):
            letters.append(letter)
        elif isinstance(letter, str):
            raise TypeError(
                f"a letter must be a set of proposition names, got the string {letter!r} "
                f"(write {{{letter!r}}} for the letter where only {letter!r} holds)"
            )
        else:
            letters.append(frozenset(letter))
    return letters, len(pre)


def _run(program: tuple[_Instr, ...], names: tuple[str, ...], letters: Sequence[Set[str]], loop: int) -> int:
    """Truth of the root at every position, as a bitmask (bit i = position i)."""
    n = len(letters)
    full = (1 << n) - 1
    last = n - 1
    atom_mask: list[int] = []
    for name in names:
        mask = 0
        for i, letter in enumerate(letters):
            if name in letter:
                mask |= 1 << i
        atom_mask.append(mask)

    def nxt(v: int) -> int:  # X: position i takes the value of its successor (last -> loop)
        return (v >> 1) | (((v >> loop) & 1) << last)

    vals: list[int] = []
    append = vals.append
    for op, a, b in program:
        if op == _ATOM:
            append(atom_mask[a])
        elif op == _CONST:
            append(full if a else 0)
        elif op == _AND:
            append(vals[a] & vals[b])
        elif op == _OR:
            append(vals[a] | vals[b])
        elif op == _NOT:
            append(full & ~vals[a])
        elif op == _NEXT:
            append(nxt(vals[a]))
        elif op == _IMPL:
            append((full & ~vals[a]) | vals[b])
        elif op == _EQUIV:
            append(full & ~(vals[a] ^ vals[b]))
        elif op == _XOR:
            append(vals[a] ^ vals[b])
        else:
            va = vals[a]
            if op == _F:  # least Z = a | X Z
                z = 0
                while True:
                    z2 = va | nxt(z)
                    if z2 == z:
                        break
                    z = z2
            elif op == _G:  # greatest Z = a & X Z
                z = full
                while True:
                    z2 = va & nxt(z)
                    if z2 == z:
                        break
                    z = z2
            else:
                vb = vals[b]
                if op == _U:  # least Z = b | (a & X Z)
                    z = 0
                    while True:
                        z2 = vb | (va & nxt(z))
                        if z2 == z:
                            break
                        z = z2
                elif op == _W:  # greatest Z = b | (a & X Z)
                    z = full
                    while True:
                        z2 = vb | (va & nxt(z))
                        if z2 == z:
                            break
                        z = z2
                elif op == _R:  # greatest Z = b & (a | X Z)
                    z = full
                    while True:
                        z2 = vb & (va | nxt(z))
                        if z2 == z:
                            break
                        z = z2
                else:  # _M: least Z = b & (a | X Z)
                    z = 0
                    while True:
                        z2 = vb & (va | nxt(z))
                        if z2 == z:
                            break
                        z = z2
            append(z)
    return vals[-1]


def evaluate(
    formula: Formula | str,
    prefix: Iterable[Iterable[str]],
    cycle: Iterable[Iterable[str]],
) -> bool:
    """Whether the lasso word prefix · cycle^ω satisfies ``formula`` (at its first position).

    Decided directly from the semantics of LTL, with no automaton: positions ``0 .. p+c-1`` (the
    successor of the last one is ``p``, the start of the cycle), one truth vector per subformula
    computed bottom-up; ``X`` shifts along the successor map, ``F``, ``U``, ``M`` are least and
    ``G``, ``R``, ``W`` greatest fixpoints of their one-step unfolding.

    Parameters
    ----------
    formula : Formula or str
        The formula (a string is parsed).
    prefix, cycle : sequences of letters
        A letter is the set of propositions true at that step (``frozenset[str]``; any iterable of
        ``str`` works). Propositions absent from a letter are false there. ``cycle`` is non-empty.

    Returns
    -------
    bool

    Raises
    ------
    ValueError
        If ``cycle`` is empty.
    TypeError
        If a letter is given as a plain string (write ``{"a"}``, not ``"a"``).

    Examples
    --------
    >>> from ltlrl.ltl.parser import parse
    >>> a, none = frozenset({"a"}), frozenset()
    >>> evaluate(parse("G F a"), [a, a], [none])
    False
    >>> evaluate(parse("G F a"), [], [none, a])
    True
    >>> evaluate("a U b", [{"a"}, {"a"}], [{"b"}])
    True
    """
    f = _as_formula(formula)
    letters, p = _letters(prefix, cycle)
    program, names = _compile(f)
    return bool(_run(program, names, letters, p) & 1)


def evaluate_positions(
    formula: Formula | str,
    prefix: Iterable[Iterable[str]],
    cycle: Iterable[Iterable[str]],
) -> tuple[bool, ...]:
    """Truth of ``formula`` at every position ``0 .. p+c-1`` of the lasso word prefix · cycle^ω.

    Position ``i`` stands for the suffix of the infinite word starting there.

    Examples
    --------
    >>> evaluate_positions("X a", [set()], [{"a"}, set()])
    (True, False, True)
    """
    f = _as_formula(formula)
    letters, p = _letters(prefix, cycle)
    program, names = _compile(f)
    bits = _run(program, names, letters, p)
    return tuple(bool(bits >> i & 1) for i in range(len(letters)))


def holds(formula: Formula | str, letter: Iterable[str]) -> bool:
    """Whether the propositional ``formula`` is true in ``letter`` (the set of true propositions).

    Raises
    ------
    ValueError
        If ``formula`` has a temporal operator.

    Examples
    --------
    >>> holds("a & !b", {"a"}), holds("a -> b", {"a"})
    (True, False)
    """
    f = _as_formula(formula)
    if isinstance(letter, str):
        raise TypeError(f"a letter must be a set of proposition names, got the string {letter!r}")
    program, names = _compile(f)
    if any(op in _TEMPORAL_OPS for op, _, _ in program):
        from ltlrl.ltl.printer import to_string

        raise ValueError(f"holds() needs a propositional formula (no X F G U R W M), got {to_string(f)!r}")
    s: Set[str] = letter if isinstance(letter, frozenset | set) else frozenset(letter)
    return bool(_run(program, names, [s], 0) & 1)
