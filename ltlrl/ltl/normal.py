"""Normal forms and cheap simplification: negation normal form and sound bottom-up rewriting."""

from __future__ import annotations

from collections.abc import Callable

from ltlrl.ltl.formula import (
    FALSE,
    TRUE,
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

__all__ = ["is_nnf", "nnf", "simplify", "structurally_equal"]

_NNF_NODES = (And, Or, Next, Finally, Globally, Until, Release, WeakUntil, StrongRelease)


def structurally_equal(f: Formula, g: Formula) -> bool:
    """``f == g``, computed without recursion (safe on formulas nested thousands deep).

    Examples
    --------
    >>> structurally_equal(Not(Atom("a")), Not(Atom("a"))), structurally_equal(Atom("a"), TRUE)
    (True, False)
    """
    stack = [(f, g)]
    while stack:
        x, y = stack.pop()
        if x is y:
            continue
        if type(x) is not type(y):
            return False
        if isinstance(x, BinaryOp):
            assert isinstance(y, BinaryOp)
            stack.append((x.right, y.right))
            stack.append((x.left, y.left))
        elif isinstance(x, UnaryOp):
            assert isinstance(y, UnaryOp)
            stack.append((x.arg, y.arg))
        elif x != y:
            return False
    return True


def _eq(f: Formula, g: Formula) -> bool:
    if f is g:
        return True
    try:
        return f == g
    except RecursionError:
        return structurally_equal(f, g)


def _children(node: Formula) -> tuple[Formula, ...]:
    if isinstance(node, BinaryOp):
        return (node.left, node.right)
    if isinstance(node, UnaryOp):
        return (node.arg,)
    if isinstance(node, Atom | Const):
        return ()
    raise TypeError(f"not a formula node: {node!r}")


def _fold(root: Formula, build: Callable[[Formula, tuple[Formula, ...]], Formula]) -> Formula:
    """Bottom-up rebuild of ``root`` without recursion: ``build(node, new_children)`` per node."""
    done: dict[int, Formula] = {}
    stack: list[tuple[Formula, bool]] = [(root, False)]
    while stack:
        node, expanded = stack.pop()
        if id(node) in done:
            continue
        kids = _children(node)
        if kids and not expanded:
            stack.append((node, True))
            stack.extend((k, False) for k in reversed(kids) if id(k) not in done)
            continue
        done[id(node)] = build(node, tuple(done[id(k)] for k in kids))
    return done[id(root)]


# --------------------------------------------------------------------------------------------- NNF

def _nnf_tasks(node: Formula, neg: bool) -> tuple[tuple[Formula, bool], ...]:
    """The (subformula, negated?) pairs the NNF of ``node`` under polarity ``neg`` is built from."""
    if isinstance(node, Not):
        return ((node.arg, not neg),)
    if isinstance(node, Implies):
        return ((node.left, not neg), (node.right, neg))
    if isinstance(node, Equiv | Xor):
        return ((node.left, False), (node.right, False), (node.left, True), (node.right, True))
    if isinstance(node, BinaryOp):
        return ((node.left, neg), (node.right, neg))
    if isinstance(node, UnaryOp):
        return ((node.arg, neg),)
    return ()


_DUAL: dict[type, type] = {
    And: Or, Or: And, Until: Release, Release: Until, WeakUntil: StrongRelease, StrongRelease: WeakUntil,
    Finally: Globally, Globally: Finally, Next: Next,
}


def _nnf_build(node: Formula, neg: bool, parts: list[Formula]) -> Formula:
    if isinstance(node, Atom):
        return Not(node) if neg else node
    if isinstance(node, Const):
        return Const(not node.value) if neg else node
    if isinstance(node, Not):
        return parts[0]
    if isinstance(node, Implies):  # a -> b = !a | b ; !(a -> b) = a & !b
        return And(parts[0], parts[1]) if neg else Or(parts[0], parts[1])
    if isinstance(node, Equiv | Xor):
        lp, rp, ln, rn = parts
        same = Or(And(lp, rp), And(ln, rn))  # a <-> b
        differ = Or(And(lp, rn), And(ln, rp))  # a xor b
        return differ if neg == isinstance(node, Equiv) else same
    cls = _DUAL[type(node)] if neg else type(node)
    if isinstance(node, BinaryOp):
        return cls(parts[0], parts[1])
    return cls(parts[0])


def nnf(f: Formula) -> Formula:
    """Negation normal form: negations only on atomic propositions.

    ``->``, ``<->`` and ``xor`` are expanded into ``&``, ``|`` and ``!``; negations are pushed inwards
    with the dualities ``!X a = X !a``, ``!F a = G !a``, ``!G a = F !a``, ``!(a U b) = !a R !b``,
    ``!(a R b) = !a U !b``, ``!(a W b) = !a M !b``, ``!(a M b) = !a W !b``; ``!true`` becomes ``false``.
    The result only uses ``true false``, atoms, negated atoms, ``& | X F G U R W M``. (``<->`` and
    ``xor`` duplicate their operands, so nesting them can make the text grow exponentially; shared
    subformulas stay shared in memory.)

    Examples
    --------
    >>> from ltlrl.ltl.parser import parse
    >>> str(nnf(parse("!(a U (b -> X c))")))
    '!a R (b & X !c)'
    >>> str(nnf(parse("!G F a"))), str(nnf(parse("!(a W b)"))), str(nnf(parse("a xor b")))
    ('F G !a', '!a M !b', 'a & !b | !a & b')
    """
    done: dict[tuple[int, bool], Formula] = {}
    stack: list[tuple[Formula, bool, bool]] = [(f, False, False)]
    while stack:
        node, neg, expanded = stack.pop()
        key = (id(node), neg)
        if key in done:
            continue
        tasks = _nnf_tasks(node, neg)
        if tasks and not expanded:
            stack.append((node, neg, True))
            stack.extend((g, p, False) for g, p in reversed(tasks) if (id(g), p) not in done)
            continue
        if not isinstance(node, Formula):
            raise TypeError(f"not a formula node: {node!r}")
        done[key] = _nnf_build(node, neg, [done[(id(g), p)] for g, p in tasks])
    return done[(id(f), False)]


def is_nnf(f: Formula) -> bool:
    """True when ``f`` is in negation normal form (the shape :func:`nnf` returns).

    Examples
    --------
    >>> is_nnf(Not(Atom("a")) & Finally(Atom("b"))), is_nnf(Not(Finally(Atom("b"))))
    (True, False)
    """
    stack = [f]
    while stack:
        node = stack.pop()
        if isinstance(node, Not):
            if not isinstance(node.arg, Atom):
                return False
        elif isinstance(node, _NNF_NODES):
            stack.extend(_children(node))
        elif not isinstance(node, Atom | Const):
            return False
    return True


# ---------------------------------------------------------------------------------------- simplify

def _negation_pair(a: Formula, b: Formula) -> bool:
    """``a`` is ``!b`` or ``b`` is ``!a`` (syntactically)."""
    return (isinstance(a, Not) and _eq(a.arg, b)) or (isinstance(b, Not) and _eq(b.arg, a))


def _suffix_invariant(f: Formula) -> bool:
    """``G F x`` and ``F G x``: their truth is the same at every position of a word."""
    return isinstance(f, Globally | Finally) and isinstance(f.arg, Finally | Globally) and \
        type(f) is not type(f.arg)


def _rule(node: Formula) -> Formula | None:
    """One rewrite at the root of ``node`` (whose children are already simplified), or None."""
    if isinstance(node, Not):
        a = node.arg
        if isinstance(a, Const):
            return Const(not a.value)
        if isinstance(a, Not):
            return a.arg
        return None
    if isinstance(node, Next):
        a = node.arg
        if isinstance(a, Const) or _suffix_invariant(a):
            return a  # X true = true, X false = false, X G F a = G F a, X F G a = F G a
        return None
    if isinstance(node, Finally):
        a = node.arg
        if isinstance(a, Const | Finally) or _suffix_invariant(a):
            return a  # F F a = F a, F G F a = G F a
        if isinstance(a, Until):
            return Finally(a.right)  # F(a U b) = F b
        if isinstance(a, StrongRelease):
            return Finally(_root(And(a.left, a.right)))  # F(a M b) = F(a & b)
        return None
    if isinstance(node, Globally):
        a = node.arg
        if isinstance(a, Const | Globally) or _suffix_invariant(a):
            return a
        if isinstance(a, Release):
            return Globally(a.right)  # G(a R b) = G b
        if isinstance(a, WeakUntil):
            return Globally(_root(Or(a.left, a.right)))  # G(a W b) = G(a | b)
        return None
    if not isinstance(node, BinaryOp):
        return None
    a, b = node.left, node.right
    ca = a.value if isinstance(a, Const) else None
    cb = b.value if isinstance(b, Const) else None
    if isinstance(node, And):
        if ca is not None:
            return b if ca else FALSE
        if cb is not None:
            return a if cb else FALSE
        if _eq(a, b):
            return a
        if _negation_pair(a, b):
            return FALSE
        if isinstance(a, Globally) and isinstance(b, Globally):
            return Globally(_root(And(a.arg, b.arg)))  # G a & G b = G(a & b)
        return None
    if isinstance(node, Or):
        if ca is not None:
            return TRUE if ca else b
        if cb is not None:
            return TRUE if cb else a
        if _eq(a, b):
            return a
        if _negation_pair(a, b):
            return TRUE
        if isinstance(a, Finally) and isinstance(b, Finally):
            return Finally(_root(Or(a.arg, b.arg)))  # F a | F b = F(a | b)
        return None
    if isinstance(node, Implies):
        if ca is not None:
            return b if ca else TRUE
        if cb is not None:
            return TRUE if cb else _root(Not(a))
        if _eq(a, b):
            return TRUE
        return None
    if isinstance(node, Equiv | Xor):
        polarity = isinstance(node, Equiv)  # a <-> true = a ; a xor true = !a
        if ca is not None:
            return b if ca == polarity else _root(Not(b))
        if cb is not None:
            return a if cb == polarity else _root(Not(a))
        if _eq(a, b):
            return Const(polarity)
        if _negation_pair(a, b):
            return Const(not polarity)
        return None
    if isinstance(node, Until):
        if cb is not None or _eq(a, b):
            return b  # a U true = true, a U false = false, a U a = a
        if ca is not None:
            return Finally(b) if ca else b  # true U b = F b, false U b = b
        if isinstance(b, Finally):
            return b  # a U F b = F b
        return None
    if isinstance(node, Release):
        if cb is not None or _eq(a, b):
            return b  # a R true = true, a R false = false, a R a = a
        if ca is not None:
            return b if ca else Globally(b)  # true R b = b, false R b = G b
        if isinstance(b, Globally):
            return b  # a R G b = G b
        return None
    if isinstance(node, WeakUntil):
        if cb is not None:
            return TRUE if cb else Globally(a)  # a W true = true, a W false = G a
        if ca is not None:
            return TRUE if ca else b  # true W b = true, false W b = b
        if _eq(a, b):
            return a
        return None
    if isinstance(node, StrongRelease):
        if cb is not None:
            return Finally(a) if cb else FALSE  # a M true = F a, a M false = false
        if ca is not None:
            return b if ca else FALSE  # true M b = b, false M b = false
        if _eq(a, b):
            return a
        return None
    return None


def _root(node: Formula) -> Formula:
    """Apply root rewrites until none applies (children of ``node`` must already be simplified)."""
    while True:
        new = _rule(node)
        if new is None:
            return node
        node = new


def _simplify_build(node: Formula, kids: tuple[Formula, ...]) -> Formula:
    if isinstance(node, BinaryOp):
        if kids[0] is not node.left or kids[1] is not node.right:
            node = type(node)(kids[0], kids[1])
    elif isinstance(node, UnaryOp) and kids[0] is not node.arg:
        node = type(node)(kids[0])
    return _root(node)


def simplify(f: Formula) -> Formula:
    """Cheap, semantics-preserving rewrites applied bottom-up until none applies.

    The rules: constant folding for every operator (``a & true = a``, ``X false = false``,
    ``a U true = true``, ``false U b = b``, ``true U b = F b``, ``false R b = G b``, ``a W false = G a``,
    ``a M true = F a``, ...); idempotence and complements (``a & a = a``, ``a | !a = true``,
    ``a U a = a``, ``a <-> a = true``, ``a xor a = false``); ``!!a = a``; ``F F a = F a``,
    ``G G a = G a``; ``F G F a = G F a``, ``G F G a = F G a``, ``X G F a = G F a``, ``X F G a = F G a``;
    ``F(a U b) = F b``, ``F(a M b) = F(a & b)``, ``G(a R b) = G b``, ``G(a W b) = G(a | b)``,
    ``a U F b = F b``, ``a R G b = G b``; ``F a | F b = F(a | b)``, ``G a & G b = G(a & b)``.
    Every rule is an LTL equivalence (a property test checks each against :func:`evaluate` on random
    lasso words). Rules may remove propositions (``a | !a`` becomes ``true``): take the alphabet from
    the original formula.

    Examples
    --------
    >>> from ltlrl.ltl.parser import parse
    >>> str(simplify(parse("F F (a & true) | false")))
    'F a'
    >>> str(simplify(parse("G F G b & X F G b"))), str(simplify(parse("F (c U (a & !!b))")))
    ('F G b', 'F(a & b)')
    >>> str(simplify(parse("a U false | (true R b)")))
    'b'
    """
    return _fold(f, _simplify_build)
