"""The immutable LTL formula tree: one frozen dataclass per operator, binary for binary operators."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, ClassVar

__all__ = [
    "FALSE",
    "TRUE",
    "And",
    "Atom",
    "BinaryOp",
    "Const",
    "Equiv",
    "Finally",
    "Formula",
    "Globally",
    "Implies",
    "Next",
    "Not",
    "Or",
    "Release",
    "StrongRelease",
    "UnaryOp",
    "Until",
    "WeakUntil",
    "Xor",
    "atoms",
    "is_propositional",
    "subformulas",
]


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Formula:
    """Base class of formula nodes. Nodes compare and hash structurally.

    ``a & b``, ``a | b`` and ``~a`` build conjunctions, disjunctions and negations. Equality, hashing,
    ``repr`` and pickling never recurse, so formulas nested thousands deep are safe everywhere: the
    hash is computed once, when the node is built (from its children's hashes), and equality walks the
    two trees with an explicit stack.
    """

    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash(self._key()))

    def _key(self) -> tuple[Any, ...]:  # the node's own data plus its children's hashes
        raise TypeError("Formula is abstract: build Atom, Const, Not, And, ... nodes")

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if not isinstance(other, Formula):
            return NotImplemented
        stack: list[tuple[Formula, Formula]] = [(self, other)]
        while stack:
            x, y = stack.pop()
            if x is y:
                continue
            if type(x) is not type(y) or x._hash != y._hash:
                return False
            if isinstance(x, BinaryOp):
                stack.append((x.right, y.right))  # type: ignore[attr-defined]
                stack.append((x.left, y.left))  # type: ignore[attr-defined]
            elif isinstance(x, UnaryOp):
                stack.append((x.arg, y.arg))  # type: ignore[attr-defined]
            elif x._key() != y._key():
                return False
        return True

    def __ne__(self, other: object) -> bool:
        eq = self.__eq__(other)
        return eq if eq is NotImplemented else not eq

    def __repr__(self) -> str:
        """``And(left=Atom(name='a'), right=Not(arg=...))``, built without recursion."""
        parts: list[str] = []
        stack: list[Formula | str] = [self]
        while stack:
            node = stack.pop()
            if isinstance(node, str):
                parts.append(node)
            elif isinstance(node, Atom):
                parts.append(f"Atom(name={node.name!r})")
            elif isinstance(node, Const):
                parts.append(f"Const(value={node.value!r})")
            elif isinstance(node, UnaryOp):
                parts.append(f"{type(node).__name__}(arg=")
                stack.extend((")", node.arg))
            elif isinstance(node, BinaryOp):
                parts.append(f"{type(node).__name__}(left=")
                stack.extend((")", node.right, ", right=", node.left))
        return "".join(parts)

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # pickled as its text (printing then parsing gives the same formula): no recursion, and the hash
        # is recomputed in the receiving process, whose string hashing may differ
        from ltlrl.ltl.printer import to_string

        return (_from_text, (to_string(self),))

    def __and__(self, other: Formula) -> Formula:
        return And(self, other)

    def __or__(self, other: Formula) -> Formula:
        return Or(self, other)

    def __invert__(self) -> Formula:
        return Not(self)

    def __str__(self) -> str:
        from ltlrl.ltl.printer import to_string

        return to_string(self)

    def _repr_pretty_(self, p: Any, cycle: bool) -> None:
        """IPython's text: ``parse('F a & G !b')`` instead of the nested node constructors."""
        p.text(f"parse({str(self)!r})")

    def _repr_svg_(self) -> str | None:
        """Jupyter shows a formula as its Büchi automaton (None and a warning without Graphviz's dot)."""
        from ltlrl.render.notebook import svg_of

        return svg_of(self)


def _from_text(text: str) -> Formula:
    from ltlrl.ltl.parser import parse_unbounded

    return parse_unbounded(text)


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Const(Formula):
    """``true`` or ``false``."""

    value: bool

    def _key(self) -> tuple[Any, ...]:
        return ("Const", self.value)


TRUE = Const(value=True)
FALSE = Const(value=False)


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Atom(Formula):
    """An atomic proposition, e.g. ``goal1``."""

    name: str

    def _key(self) -> tuple[Any, ...]:
        return ("Atom", self.name)


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class UnaryOp(Formula):
    """A node with one operand; ``symbol`` is its Spot spelling."""

    arg: Formula
    symbol: ClassVar[str] = "?"

    def _key(self) -> tuple[Any, ...]:
        return (self.symbol, self.arg._hash)


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class BinaryOp(Formula):
    """A node with two operands; ``symbol`` is its Spot spelling."""

    left: Formula
    right: Formula
    symbol: ClassVar[str] = "?"

    def _key(self) -> tuple[Any, ...]:
        return (self.symbol, self.left._hash, self.right._hash)


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Not(UnaryOp):
    symbol: ClassVar[str] = "!"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Next(UnaryOp):
    symbol: ClassVar[str] = "X"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Finally(UnaryOp):
    symbol: ClassVar[str] = "F"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Globally(UnaryOp):
    symbol: ClassVar[str] = "G"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class And(BinaryOp):
    symbol: ClassVar[str] = "&"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Or(BinaryOp):
    symbol: ClassVar[str] = "|"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Implies(BinaryOp):
    symbol: ClassVar[str] = "->"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Equiv(BinaryOp):
    symbol: ClassVar[str] = "<->"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Xor(BinaryOp):
    symbol: ClassVar[str] = "xor"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Until(BinaryOp):
    """``left U right``: right eventually holds, left holds at every step before."""

    symbol: ClassVar[str] = "U"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class Release(BinaryOp):
    """``left R right``: right holds until and including the step where left holds (or forever)."""

    symbol: ClassVar[str] = "R"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class WeakUntil(BinaryOp):
    """``left W right``: ``left U right`` or ``G left``."""

    symbol: ClassVar[str] = "W"


@dataclass(frozen=True, slots=True, eq=False, repr=False)
class StrongRelease(BinaryOp):
    """``left M right``: ``left R right`` and ``F left``."""

    symbol: ClassVar[str] = "M"


def conjuncts(f: Formula) -> tuple[Formula, ...]:
    """The operands of a top-level conjunction, left to right (iterative: tasks may be 1000 conjuncts long).

    Examples
    --------
    >>> a, b, c = Atom("a"), Atom("b"), Atom("c")
    >>> conjuncts(And(And(a, b), Or(a, c))) == (a, b, Or(a, c))
    True
    """
    out: list[Formula] = []
    stack = [f]
    while stack:
        h = stack.pop()
        if isinstance(h, And):
            stack += [h.right, h.left]
        else:
            out.append(h)
    return tuple(out)


def with_invariants(f: Formula, props: Iterable[str]) -> Formula:
    """``f & G !p`` for every ``p`` of ``props`` whose ``G !p`` is not already a top-level conjunct of ``f``
    (the objective "the task, and no forbidden proposition ever holds").

    Examples
    --------
    >>> f = And(Finally(Atom("g")), Globally(Not(Atom("obs"))))
    >>> with_invariants(f, ("collision", "obs")) == And(f, Globally(Not(Atom("collision"))))
    True
    """
    have = set(conjuncts(f))
    out = f
    for p in props:
        g = Globally(Not(Atom(p)))
        if g not in have:
            out = And(out, g)
            have.add(g)
    return out


def subformulas(f: Formula) -> tuple[Formula, ...]:
    """All distinct subformulas of ``f``, children before parents (``f`` last).

    Examples
    --------
    >>> [str(g) for g in subformulas(Finally(Atom("a")) & Atom("a"))]
    ['a', 'F a', 'F a & a']
    """
    seen: dict[Formula, None] = {}
    stack: list[tuple[Formula, bool]] = [(f, False)]
    while stack:
        node, expanded = stack.pop()
        if node in seen:
            continue
        if expanded:
            seen[node] = None
            continue
        stack.append((node, True))
        if isinstance(node, BinaryOp):
            stack.append((node.right, False))
            stack.append((node.left, False))
        elif isinstance(node, UnaryOp):
            stack.append((node.arg, False))
    return tuple(seen)


def atoms(f: Formula) -> frozenset[str]:
    """The names of the atomic propositions in ``f``.

    Examples
    --------
    >>> sorted(atoms(Finally(Atom("b")) & Atom("a")))
    ['a', 'b']
    """
    return frozenset(g.name for g in subformulas(f) if isinstance(g, Atom))


_TEMPORAL = (Next, Finally, Globally, Until, Release, WeakUntil, StrongRelease)

# IPython prefers a class's own __repr__ (each dataclass node has one) to an inherited _repr_pretty_:
# give every node class the readable one.
for _cls in (Const, Atom, Not, Next, Finally, Globally, And, Or, Implies, Equiv, Xor, Until, Release,
             WeakUntil, StrongRelease):
    _cls._repr_pretty_ = Formula._repr_pretty_  # type: ignore[method-assign]


def is_propositional(f: Formula) -> bool:
    """True when ``f`` has no temporal operator.

    Examples
    --------
    >>> is_propositional(Atom("a") & ~Atom("b")), is_propositional(Next(Atom("a")))
    (True, False)
    """
    return not any(isinstance(g, _TEMPORAL) for g in subformulas(f))
