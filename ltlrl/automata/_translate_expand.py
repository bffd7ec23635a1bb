"""LTL to transition-based generalized Büchi automata by tableau expansion of hash-consed NNF obligations."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ltlrl.automata._guards import ap_masks
from ltlrl.ltl.formula import (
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
)

__all__ = ["Pool", "Tgba", "build_tgba"]

# Node kinds of the internal NNF. F b is U(true, b) and G b is R(false, b); W and M are rewritten
# (a W b = b R (b | a), a M b = b U (a & b)), so the expansion only knows U and R.
TT, FF, LIT, AND, OR, X, U, R = range(8)

Term = tuple[int, frozenset[int], frozenset[int]]  # (letter mask, next obligations, postponed eventualities)


class Pool:
    """Hash-consed NNF formulas over ``n_aps`` propositions; nodes are small integers.

    Constructors simplify on the fly (constants, flattening, duplicates, ``x & !x``, ``F F x``, ...).
    ``implies(f, g)`` is a sound syntactic implication check; ``expand(f)`` is the one-step expansion of
    ``f`` into terms ``(letters, next, postponed)`` whose disjunction is equivalent to ``f``.
    """

    def __init__(self, n_aps: int) -> None:
        self.n_aps = n_aps
        self.full = (1 << (1 << n_aps)) - 1
        self.ap_mask = ap_masks(n_aps)
        self.kind: list[int] = []
        self.a: list[object] = []
        self.b: list[int] = []
        self.size: list[int] = []
        self._table: dict[tuple[object, ...], int] = {}
        self._neg: dict[int, int] = {}
        self._imp: dict[tuple[int, int], bool] = {}
        self._exp: dict[int, list[Term]] = {}
        self.true = self._node(TT, None, -1, 1)
        self.false = self._node(FF, None, -1, 1)

    # -- construction -------------------------------------------------------------------------------
    def _node(self, kind: int, a: object, b: int, size: int) -> int:
        key = (kind, a, b)
        got = self._table.get(key)
        if got is not None:
            return got
        idx = len(self.kind)
        self.kind.append(kind)
        self.a.append(a)
        self.b.append(b)
        self.size.append(size)
        self._table[key] = idx
        return idx

    def lit(self, j: int, positive: bool) -> int:
        return self._node(LIT, j, int(positive), 1)

    def args(self, f: int) -> frozenset[int]:
        """The operands of an AND/OR node."""
        a = self.a[f]
        assert isinstance(a, frozenset)
        return a

    def left(self, f: int) -> int:
        a = self.a[f]
        assert isinstance(a, int)
        return a

    def _junction(self, kind: int, items: Iterable[int]) -> int:
        unit, zero = (self.true, self.false) if kind == AND else (self.false, self.true)
        flat: set[int] = set()
        for f in items:
            if f == zero:
                return zero
            if f == unit:
                continue
            if self.kind[f] == kind:
                flat |= self.args(f)
            else:
                flat.add(f)
        if not flat:
            return unit
        for f in flat:
            if self.neg(f) in flat:
                return zero
        if len(flat) <= 12:
            items = sorted(flat)
            for i, f in enumerate(items):
                for g in items[i + 1:]:
                    if kind == AND and self.implies(f, self.neg(g)):
                        return zero
                    if kind == OR and self.implies(self.neg(f), g):
                        return zero
        if len(flat) == 1:
            return next(iter(flat))
        # absorption: in a conjunction drop what another conjunct implies (dually for disjunctions)
        kept = self._absorb(flat, conj=kind == AND)
        if len(kept) == 1:
            return next(iter(kept))
        fs = frozenset(kept)
        return self._node(kind, fs, -1, 1 + sum(self.size[g] for g in fs))

    def _absorb(self, items: Iterable[int], *, conj: bool) -> list[int]:
        kept: list[int] = []
        for f in sorted(items, key=lambda g: (-self.size[g], g)):
            if conj:
                if any(self.implies(g, f) for g in kept):
                    continue
                kept = [g for g in kept if not self.implies(f, g)]
            else:
                if any(self.implies(f, g) for g in kept):
                    continue
                kept = [g for g in kept if not self.implies(g, f)]
            kept.append(f)
        return kept

    def and_(self, *items: int) -> int:
        return self._junction(AND, items)

    def or_(self, *items: int) -> int:
        return self._junction(OR, items)

    def next_(self, f: int) -> int:
        if f in (self.true, self.false):
            return f
        return self._node(X, f, -1, 1 + self.size[f])

    def until(self, a: int, b: int) -> int:
        if b in (self.true, self.false) or a == self.false or a == b:
            return b
        kb = self.kind[b]
        if a == self.true and kb == U and self.a[b] == self.true:  # F F x = F x
            return b
        if kb == U and self.a[b] == a:  # a U (a U x) = a U x
            return b
        if a == self.true and kb == R and self.a[b] == self.false:  # F G F x = G F x
            inner = self.b[b]
            if self.kind[inner] == U and self.a[inner] == self.true:
                return b
        if self.implies(a, b):  # a U b = b when a implies b
            return b
        return self._node(U, a, b, 1 + self.size[a] + self.size[b])

    def release(self, a: int, b: int) -> int:
        if b in (self.true, self.false) or a == self.true or a == b:
            return b
        kb = self.kind[b]
        if a == self.false and kb == R and self.a[b] == self.false:  # G G x = G x
            return b
        if kb == R and self.a[b] == a:  # a R (a R x) = a R x
            return b
        if a == self.false and kb == U and self.a[b] == self.true:  # G F G x = F G x
            inner = self.b[b]
            if self.kind[inner] == R and self.a[inner] == self.false:
                return b
        if self.implies(b, a):  # a R b = b when b implies a
            return b
        return self._node(R, a, b, 1 + self.size[a] + self.size[b])

    def neg(self, f: int) -> int:
        """The NNF of the negation of ``f``."""
        got = self._neg.get(f)
        if got is not None:
            return got
        k = self.kind[f]
        if k == TT:
            r = self.false
        elif k == FF:
            r = self.true
        elif k == LIT:
            r = self.lit(self.left(f), not self.b[f])
        elif k == AND:
            r = self.or_(*(self.neg(g) for g in self.args(f)))
        elif k == OR:
            r = self.and_(*(self.neg(g) for g in self.args(f)))
        elif k == X:
            r = self.next_(self.neg(self.left(f)))
        elif k == U:
            r = self.release(self.neg(self.left(f)), self.neg(self.b[f]))
        else:
            r = self.until(self.neg(self.left(f)), self.neg(self.b[f]))
        self._neg[f] = r
        self._neg[r] = f
        return r

    def from_formula(self, f: Formula, index: dict[str, int]) -> int:
        """The NNF node of ``f`` (atoms numbered by ``index``)."""
        memo: dict[tuple[Formula, bool], int] = {}

        def conv(g: Formula, negate: bool) -> int:
            key = (g, negate)
            got = memo.get(key)
            if got is not None:
                return got
            if isinstance(g, Const):
                r = self.true if g.value != negate else self.false
            elif isinstance(g, Atom):
                r = self.lit(index[g.name], not negate)
            elif isinstance(g, Not):
                r = conv(g.arg, not negate)
            elif isinstance(g, Next):
                r = self.next_(conv(g.arg, negate))
            elif isinstance(g, Finally):
                r = self.release(self.false, conv(g.arg, negate=True)) if negate else self.until(
                    self.true, conv(g.arg, negate=False))
            elif isinstance(g, Globally):
                r = self.until(self.true, conv(g.arg, negate=True)) if negate else self.release(
                    self.false, conv(g.arg, negate=False))
            elif isinstance(g, And):
                parts = (conv(g.left, negate), conv(g.right, negate))
                r = self.or_(*parts) if negate else self.and_(*parts)
            elif isinstance(g, Or):
                parts = (conv(g.left, negate), conv(g.right, negate))
                r = self.and_(*parts) if negate else self.or_(*parts)
            elif isinstance(g, Implies):
                if negate:
                    r = self.and_(conv(g.left, negate=False), conv(g.right, negate=True))
                else:
                    r = self.or_(conv(g.left, negate=True), conv(g.right, negate=False))
            elif isinstance(g, Equiv | Xor):
                same = isinstance(g, Equiv) != negate
                lp, ln = conv(g.left, negate=False), conv(g.left, negate=True)
                rp, rn = conv(g.right, negate=False), conv(g.right, negate=True)
                if same:
                    r = self.or_(self.and_(lp, rp), self.and_(ln, rn))
                else:
                    r = self.or_(self.and_(lp, rn), self.and_(ln, rp))
            elif isinstance(g, Until):
                if negate:
                    r = self.release(conv(g.left, negate=True), conv(g.right, negate=True))
                else:
                    r = self.until(conv(g.left, negate=False), conv(g.right, negate=False))
            elif isinstance(g, Release):
                if negate:
                    r = self.until(conv(g.left, negate=True), conv(g.right, negate=True))
                else:
                    r = self.release(conv(g.left, negate=False), conv(g.right, negate=False))
            elif isinstance(g, WeakUntil):  # a W b = b R (b | a);  !(a W b) = !b U (!a & !b)
                if negate:
                    nb = conv(g.right, negate=True)
                    r = self.until(nb, self.and_(conv(g.left, negate=True), nb))
                else:
                    pb = conv(g.right, negate=False)
                    r = self.release(pb, self.or_(pb, conv(g.left, negate=False)))
            elif isinstance(g, StrongRelease):  # a M b = b U (a & b);  !(a M b) = !b R (!a | !b)
                if negate:
                    nb = conv(g.right, negate=True)
                    r = self.release(nb, self.or_(conv(g.left, negate=True), nb))
                else:
                    pb = conv(g.right, negate=False)
                    r = self.until(pb, self.and_(conv(g.left, negate=False), pb))
            else:
                raise TypeError(f"not an LTL formula node: {g!r}")
            memo[key] = r
            return r

        return conv(f, negate=False)

    # -- syntactic implication ------------------------------------------------------------------------
    def implies(self, f: int, g: int) -> bool:
        """A sound (incomplete) check that ``f`` implies ``g``."""
        if f == g or g == self.true or f == self.false:
            return True
        if f == self.true or g == self.false:
            return False
        key = (f, g)
        got = self._imp.get(key)
        if got is not None:
            return got
        self._imp[key] = False  # guards against (impossible in practice) cycles
        r = self._implies(f, g)
        self._imp[key] = r
        return r

    def _implies(self, f: int, g: int) -> bool:
        kf, kg = self.kind[f], self.kind[g]
        imp = self.implies
        if kg == OR and any(imp(f, h) for h in self.args(g)):
            return True
        if kf == AND and any(imp(h, g) for h in self.args(f)):
            return True
        if kf == OR and all(imp(h, g) for h in self.args(f)):
            return True
        if kg == AND and all(imp(f, h) for h in self.args(g)):
            return True
        if kf == LIT and kg == LIT:
            return False
        if kg == U:
            ga, gb = self.left(g), self.b[g]
            if imp(f, gb):
                return True
            if kf == U and imp(self.left(f), ga) and imp(self.b[f], gb):
                return True
        elif kg == R:
            ga, gb = self.left(g), self.b[g]
            if kf == R and imp(self.left(f), ga) and imp(self.b[f], gb):
                return True
            if imp(f, ga) and imp(f, gb):
                return True
        elif kg == X:
            if kf == X and imp(self.left(f), self.left(g)):
                return True
            if kf == R and self.left(f) == self.false and imp(f, self.left(g)):  # G x => X y if G x => y
                return True
        if kf == R and imp(self.b[f], g):  # a R b implies b
            return True
        return kf == U and imp(self.left(f), g) and imp(self.b[f], g)  # a U b implies a | b

    # -- expansion ----------------------------------------------------------------------------------
    def conjuncts(self, f: int) -> frozenset[int]:
        if f == self.true:
            return frozenset()
        if self.kind[f] == AND:
            return self.args(f)
        return frozenset((f,))

    def expand(self, f: int) -> list[Term]:
        """Terms ``(letters, next, postponed)`` with ``f ≡ ∨ letters ∧ X(∧ next)``."""
        got = self._exp.get(f)
        if got is not None:
            return got
        k = self.kind[f]
        full = self.full
        empty: frozenset[int] = frozenset()
        terms: list[Term]
        if k == TT:
            terms = [(full, empty, empty)]
        elif k == FF:
            terms = []
        elif k == LIT:
            m = self.ap_mask[self.left(f)]
            terms = [(m if self.b[f] else full ^ m, empty, empty)]
        elif k == AND:
            terms = [(full, empty, empty)]
            for g in sorted(self.args(f)):
                terms = product(terms, self.expand(g))
        elif k == OR:
            terms = reduce_terms([t for g in sorted(self.args(f)) for t in self.expand(g)])
        elif k == X:
            terms = [(full, self.conjuncts(self.left(f)), empty)]
        elif k == U:
            wait = [(full, frozenset((f,)), frozenset((f,)))]
            terms = reduce_terms(self.expand(self.b[f]) + product(self.expand(self.left(f)), wait))
        else:
            stay = [(full, frozenset((f,)), empty)]
            terms = product(self.expand(self.b[f]), reduce_terms(self.expand(self.left(f)) + stay))
        self._exp[f] = terms
        return terms

    def show(self, f: int, aps: Sequence[str]) -> str:
        """Spot-syntax text of node ``f`` (for debugging and documentation)."""
        k = self.kind[f]
        if k == TT:
            return "true"
        if k == FF:
            return "false"
        if k == LIT:
            name = aps[self.left(f)]
            return name if self.b[f] else "!" + name
        if k in (AND, OR):
            sep = " & " if k == AND else " | "
            return "(" + sep.join(sorted(self.show(g, aps) for g in self.args(f))) + ")"
        if k == X:
            return "X" + self._wrap(self.left(f), aps)
        a, b = self.left(f), self.b[f]
        if k == U and a == self.true:
            return "F" + self._wrap(b, aps)
        if k == R and a == self.false:
            return "G" + self._wrap(b, aps)
        op = " U " if k == U else " R "
        return "(" + self.show(a, aps) + op + self.show(b, aps) + ")"

    def _wrap(self, f: int, aps: Sequence[str]) -> str:
        text = self.show(f, aps)
        return text if text.startswith("(") or self.kind[f] == LIT else " " + text


def product(left: list[Term], right: list[Term]) -> list[Term]:
    """Pairwise conjunction of two term lists."""
    out: list[Term] = []
    for m1, n1, p1 in left:
        for m2, n2, p2 in right:
            m = m1 & m2
            if m:
                out.append((m, n1 | n2, p1 | p2))
    return reduce_terms(out)


def reduce_terms(terms: list[Term]) -> list[Term]:
    """Merge terms with equal futures and drop letters of dominated terms.

    A term ``(m2, n2, p2)`` is dominated on the letters it shares with ``(m1, n1, p1)`` when ``n1 ⊆ n2`` and
    ``p1 ⊆ p2``: weaker obligations and fewer postponed eventualities.
    """
    merged: dict[tuple[frozenset[int], frozenset[int]], int] = {}
    for m, n, p in terms:
        merged[(n, p)] = merged.get((n, p), 0) | m
    if len(merged) <= 1:
        return [(m, n, p) for (n, p), m in merged.items()]
    items = sorted(merged.items(), key=lambda item: (len(item[0][0]), len(item[0][1]), sorted(item[0][0])))
    out: list[Term] = []
    for (n, p), m in items:
        for m1, n1, p1 in out:
            if m & m1 and n1 <= n and p1 <= p:
                m &= ~m1
                if not m:
                    break
        if m:
            out.append((m, n, p))
    return out


@dataclass(frozen=True, slots=True)
class Tgba:
    """A transition-based generalized Büchi automaton over letter masks.

    ``edges[q]`` lists ``(letters, dst, postponed)`` where ``postponed`` is a bitmask over the
    ``n_sets`` eventualities; an edge belongs to acceptance set ``i`` iff bit ``i`` is clear.
    ``states[q]`` is the obligation set of state ``q`` (NNF nodes of ``pool``).
    """

    pool: Pool
    states: tuple[frozenset[int], ...]
    edges: tuple[tuple[tuple[int, int, int], ...], ...]
    n_sets: int
    initial: int


def build_tgba(pool: Pool, root: int) -> Tgba | None:
    """Explore the states reachable from ``root``; ``None`` when ``root`` is ``false``."""
    canon_memo: dict[frozenset[int], frozenset[int] | None] = {}

    def canon(obligations: frozenset[int]) -> frozenset[int] | None:
        got = canon_memo.get(obligations, ())
        if got != ():
            return got  # type: ignore[return-value]
        node = pool.and_(*obligations)
        res = None if node == pool.false else pool.conjuncts(node)
        canon_memo[obligations] = res
        return res

    start = canon(pool.conjuncts(root))
    if start is None:
        return None
    index: dict[frozenset[int], int] = {start: 0}
    states: list[frozenset[int]] = [start]
    ev_index: dict[int, int] = {}
    all_edges: list[tuple[tuple[int, int, int], ...]] = []
    i = 0
    while i < len(states):
        state = states[i]
        i += 1
        terms: list[Term] = [(pool.full, frozenset(), frozenset())]
        for f in sorted(state):
            terms = product(terms, pool.expand(f))
        canon_terms: list[Term] = []
        for m, n, p in terms:
            c = canon(n)
            if c is not None:
                canon_terms.append((m, c, p))
        out: list[tuple[int, int, int]] = []
        for m, n, p in reduce_terms(canon_terms):
            dst = index.get(n)
            if dst is None:
                dst = index[n] = len(states)
                states.append(n)
            bits = 0
            for e in p:
                j = ev_index.get(e)
                if j is None:
                    j = ev_index[e] = len(ev_index)
                bits |= 1 << j
            out.append((m, dst, bits))
        all_edges.append(tuple(out))
    return Tgba(pool, tuple(states), tuple(all_edges), len(ev_index), 0)
