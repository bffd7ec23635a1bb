"""LTL to transition-based generalized Büchi automata by tableau expansion of hash-consed NNF obligations.

Guards are BDDs of one :class:`~ltlrl.automata._bdd.GuardAlgebra`; nothing here enumerates letters.
Every walk over a formula is iterative (explicit stacks), so formulas nested thousands deep translate.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from ltlrl.automata._bdd import GuardAlgebra
from ltlrl.errors import AutomatonTooLarge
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

__all__ = ["DEFAULT_MAX_STATES", "Pool", "Tgba", "build_tgba"]

#: The default limit on the states of the generalized automaton explored by the tableau.
DEFAULT_MAX_STATES = 5000
#: ... and on its edges (the work of the expansion grows with them).
DEFAULT_MAX_EDGES = 200_000
#: Partial products of expansions remembered per sorted prefix of a state's obligations (at most this many).
PREFIX_MEMO_LIMIT = 20_000
#: Syntactic implication checks give up (answer "not proved") past this nesting depth.
IMPLIES_DEPTH = 64

# Node kinds of the internal NNF. F b is U(true, b) and G b is R(false, b); W and M are rewritten
# (a W b = b R (b | a), a M b = b U (a & b)), so the expansion only knows U and R.
TT, FF, LIT, AND, OR, X, U, R = range(8)

Term = tuple[Any, frozenset[int], frozenset[int]]  # (guard BDD, next obligations, postponed eventualities)


class Pool:
    """Hash-consed NNF formulas over ``n_aps`` propositions; nodes are small integers.

    Constructors simplify on the fly (constants, flattening, duplicates, ``x & !x``, ``F F x``, ...).
    ``implies(f, g)`` is a sound syntactic implication check; ``expand(f)`` is the one-step expansion of
    ``f`` into terms ``(letters, next, postponed)`` whose disjunction is equivalent to ``f``.
    """

    def __init__(self, n_aps: int, guards: GuardAlgebra) -> None:
        self.n_aps = n_aps
        self.g = guards
        self.full = guards.true
        self.empty = guards.false
        self.ap_mask = [guards.var(j) for j in range(n_aps)]
        for u in [self.full, *self.ap_mask, *(~v for v in self.ap_mask)]:
            guards.as_cube(u)  # the cubes the expansions start from (product extends the memo)
        self.kind: list[int] = []
        self.a: list[object] = []
        self.b: list[int] = []
        self.size: list[int] = []
        self.eventual: list[bool] = []  # syntactic pure eventualities: F f ≡ f (Etessami & Holzmann)
        self._table: dict[tuple[object, ...], int] = {}
        self._neg: dict[int, int] = {}
        self._imp: dict[tuple[int, int], bool] = {}
        self._exp: dict[int, list[Term]] = {}
        self._weak: dict[tuple[frozenset[int], frozenset[int]], bool] = {}
        self._order: dict[tuple[frozenset[int], frozenset[int]], tuple[int, int, list[int]]] = {}
        self.true = -1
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
        ev = self.eventual
        if kind in (TT, FF):
            e = True
        elif kind == LIT:
            e = False
        elif kind in (AND, OR):
            assert isinstance(a, frozenset)
            e = all(ev[g] for g in a)
        else:
            assert isinstance(a, int)
            if kind == X:
                e = ev[a]
            elif kind == U:
                e = a == self.true or ev[b]
            else:
                e = ev[a] and ev[b]
        ev.append(e)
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
        if kind == OR:
            flat = self._weak_untils(flat)
        if kind == OR:  # F a | F b | e = F(a | b | e) for pure eventualities e: one eventuality, not many
            fins = [f for f in flat if self.kind[f] == U and self.a[f] == self.true]
            inside = [self.b[f] for f in fins]
            if fins:
                evs = [f for f in flat if self.eventual[f] and f not in fins]
                fins += evs
                inside += evs
            if len(fins) >= 2:
                merged = self.until(self.true, self.or_(*sorted(inside)))
                flat -= set(fins)
                flat |= self.args(merged) if self.kind[merged] == OR else {merged}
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

    def _weak_untils(self, flat: set[int]) -> set[int]:
        """The disjuncts ``flat`` with ``G a | a U b`` and ``G a | F(!a & e)`` (``e`` a conjunction of pure
        eventualities) made one ``a W b``: the automaton then waits in one state instead of guessing
        between two branches. ``X c | X d`` becomes ``X(c | d)`` when that lets ``c | d`` make one
        (dac-41: ``!p3 | X G !p4 | X F(p4 & F p0)``); merged always, it makes other automata larger.

        ``F(!a & e) ≡ a U (!a & e)``: the first position where ``!a`` holds comes no later than one where
        ``!a & e`` holds, and ``e`` (``F e ≡ e``) holds at every earlier position too.
        """
        nexts = [f for f in flat if self.kind[f] == X]
        if len(nexts) >= 2:  # X a | X b = X(a | b) (Spot's rule), here only when it makes such an a W b
            inner: set[int] = set()
            for f in nexts:
                x = self.left(f)
                inner |= self.args(x) if self.kind[x] == OR else {x}
            if self._weak_untils(inner) != inner:
                return self._weak_untils((flat - set(nexts)) | {self.next_(self.or_(*inner))})
        globs = [f for f in flat if self.kind[f] == R and self.a[f] == self.false]
        if not globs:
            return flat
        for gf in globs:
            a = self.b[gf]
            na = self.neg(a)
            for f in sorted(flat):
                if self.kind[f] != U or f == gf:
                    continue
                b = self.b[f]
                if self.a[f] != a:  # else F(!a & e): b has the conjunct !a, every other one eventual
                    parts = self.conjuncts(b)
                    if self.a[f] != self.true or na not in parts or not all(
                            self.eventual[x] for x in parts if x != na):
                        continue
                out = set(flat) - {gf, f}
                out.add(self.release(b, self.or_(b, a)))  # a W b = b R (b | a)
                return self._weak_untils(out)
        return flat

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
        parts = self.args(b) if kb == OR else frozenset({b})
        # a U (b | G a) = a W b = b R (b | a) (Spot's rule): the automaton waits for b instead of guessing
        # when G a starts, and the until needs no acceptance set (dac-45: 10 states -> 6)
        if a != self.true and any(self.kind[p] == R and self.a[p] == self.false for p in parts):
            ga = self.release(self.false, a)
            if ga in parts:
                rest = self.or_(*(parts - {ga}))
                return self.release(rest, self.or_(rest, a))
        return self._node(U, a, b, 1 + self.size[a] + self.size[b])

    def _under_g(self, b: int) -> int:
        """``b`` rewritten by rules that hold under ``G`` (Spot's rules for pure eventualities ``e``):

        ``G(f & X e) = G(f & e)`` and ``G(f & F(g & e)) = G(f & F g & e)``, until nothing changes.
        """
        parts = set(self.conjuncts(b))
        changed = True
        while changed:
            changed = False
            for c in sorted(parts):
                k = self.kind[c]
                if k == X and self.eventual[self.left(c)]:
                    parts.discard(c)
                    parts |= self.conjuncts(self.left(c))
                    changed = True
                    break
                if k == U and self.a[c] == self.true:
                    inner = self.conjuncts(self.b[c])
                    evs = {x for x in inner if self.eventual[x]}
                    if evs and len(inner) > 1:
                        parts.discard(c)
                        parts.add(self.until(self.true, self.and_(*(inner - evs))))
                        parts |= evs
                        changed = True
                        break
        return self.and_(*parts)

    def release(self, a: int, b: int) -> int:
        if a == self.false and b not in (self.true, self.false):
            b = self._under_g(b)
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
        parts = self.args(b) if kb == AND else frozenset({b})
        # dually a R (b & F a) = a M b = b U (b & a) (Spot's rule)
        if a != self.false and any(self.kind[p] == U and self.a[p] == self.true for p in parts):
            fa = self.until(self.true, a)
            if fa in parts:
                rest = self.and_(*(parts - {fa}))
                return self.until(rest, self.and_(rest, a))
        return self._node(R, a, b, 1 + self.size[a] + self.size[b])

    def _kids(self, f: int) -> tuple[int, ...]:
        k = self.kind[f]
        if k in (AND, OR):
            return tuple(self.args(f))
        if k == X:
            return (self.left(f),)
        if k in (U, R):
            return (self.left(f), self.b[f])
        return ()

    @staticmethod
    def _bottom_up(f: int, memo: dict[int, Any], kids: Any, compute: Any) -> Any:
        """``memo[f]``, computing ``memo[x] = compute(x)`` for ``x`` after all of ``kids(x)`` (iterative)."""
        stack = [f]
        while stack:
            x = stack[-1]
            if x in memo:
                stack.pop()
                continue
            missing = [c for c in kids(x) if c not in memo]
            if missing:
                stack.extend(reversed(missing))  # the first operand first, as a recursion would
                continue
            stack.pop()
            memo[x] = compute(x)
        return memo[f]

    def neg(self, f: int) -> int:
        """The NNF of the negation of ``f`` (iterative: negations of the operands first)."""
        got = self._neg.get(f)
        if got is not None:
            return got
        return int(self._bottom_up(f, self._neg, self._kids, self._neg_one))

    def _neg_one(self, x: int) -> int:
        memo = self._neg
        k = self.kind[x]
        if k == TT:
            r = self.false
        elif k == FF:
            r = self.true
        elif k == LIT:
            r = self.lit(self.left(x), not self.b[x])
        elif k == AND:
            r = self.or_(*(memo[g] for g in self.args(x)))
        elif k == OR:
            r = self.and_(*(memo[g] for g in self.args(x)))
        elif k == X:
            r = self.next_(memo[self.left(x)])
        elif k == U:
            r = self.release(memo[self.left(x)], memo[self.b[x]])
        else:
            r = self.until(memo[self.left(x)], memo[self.b[x]])
        memo.setdefault(r, x)
        return r

    def from_formula(self, f: Formula, index: dict[str, int]) -> int:
        """The NNF node of ``f`` (atoms numbered by ``index``); iterative, so any nesting depth works."""
        memo: dict[tuple[int, bool], int] = {}
        keep: list[Formula] = []  # keeps the visited nodes alive, so their ids stay unique
        stack: list[tuple[Formula, bool]] = [(f, False)]
        while stack:
            g, negate = stack[-1]
            key = (id(g), negate)
            if key in memo:
                stack.pop()
                continue
            if isinstance(g, Const):
                memo[key] = self.true if g.value != negate else self.false
                stack.pop()
                continue
            if isinstance(g, Atom):
                memo[key] = self.lit(index[g.name], not negate)
                stack.pop()
                continue
            kids = _children(g, negate)
            missing = [kid for kid in kids if (id(kid[0]), kid[1]) not in memo]
            if missing:
                stack.extend(reversed(missing))  # the first operand first, as a recursion would
                continue
            stack.pop()
            keep.append(g)
            vals = [memo[(id(kid[0]), kid[1])] for kid in kids]
            memo[key] = self._combine(g, negate, vals)
        return memo[(id(f), False)]

    def _combine(self, g: Formula, negate: bool, v: list[int]) -> int:
        """One step of :meth:`from_formula`: the node of ``g`` (negated if asked) from its operands' nodes."""
        if isinstance(g, Not):
            return v[0]
        if isinstance(g, Next):
            return self.next_(v[0])
        if isinstance(g, Finally):
            return self.release(self.false, v[0]) if negate else self.until(self.true, v[0])
        if isinstance(g, Globally):
            return self.until(self.true, v[0]) if negate else self.release(self.false, v[0])
        if isinstance(g, And):
            return self.or_(*v) if negate else self.and_(*v)
        if isinstance(g, Or):
            return self.and_(*v) if negate else self.or_(*v)
        if isinstance(g, Implies):
            return self.and_(*v) if negate else self.or_(*v)
        if isinstance(g, Equiv | Xor):
            lp, ln, rp, rn = v
            if isinstance(g, Equiv) != negate:
                return self.or_(self.and_(lp, rp), self.and_(ln, rn))
            return self.or_(self.and_(lp, rn), self.and_(ln, rp))
        if isinstance(g, Until):
            return self.release(*v) if negate else self.until(*v)
        if isinstance(g, Release):
            return self.until(*v) if negate else self.release(*v)
        if isinstance(g, WeakUntil):  # a W b = b R (b | a);  !(a W b) = !b U (!a & !b)
            b, a = v
            return self.until(b, self.and_(a, b)) if negate else self.release(b, self.or_(b, a))
        if isinstance(g, StrongRelease):  # a M b = b U (a & b);  !(a M b) = !b R (!a | !b)
            b, a = v
            return self.release(b, self.or_(a, b)) if negate else self.until(b, self.and_(a, b))
        raise TypeError(f"not an LTL formula node: {g!r}")  # pragma: no cover - _children rejected it

    # -- syntactic classes ------------------------------------------------------------------------------
    def is_obligation(self, f: int) -> bool:
        """Whether ``f`` is a syntactic obligation (Černá & Pelánek 2003): built with ``&``, ``|``, ``X`` from
        syntactic safety formulas (literals, ``&``, ``|``, ``X``, ``R``) and syntactic guarantee formulas
        (literals, ``&``, ``|``, ``X``, ``U``). Such a formula's language is recognized by a weak
        deterministic automaton, and the subset construction of any automaton of it gives one."""
        memo: dict[int, tuple[bool, bool, bool]] = {}
        return bool(self._bottom_up(f, memo, self._kids, lambda x: self._classes(x, memo))[2])

    def is_suspendable(self, f: int) -> bool:
        """Whether ``f`` is syntactically both a pure eventuality (``F f ≡ f``) and purely universal
        (``G f ≡ f``); then ``X f ≡ f`` (Babiak et al. 2012), so ``f``'s language is closed under adding or
        removing a first letter."""
        if not self.eventual[f]:
            return False
        memo: dict[int, bool] = {}

        def universal(x: int) -> bool:
            k = self.kind[x]
            if k in (TT, FF):
                return True
            if k == LIT:
                return False
            if k in (AND, OR):
                return all(memo[c] for c in self.args(x))
            if k == X:
                return memo[self.left(x)]
            if k == U:  # a U b with a and b universal: b once, then always; before, a always
                return memo[self.left(x)] and memo[self.b[x]]
            return self.left(x) == self.false or memo[self.b[x]]  # a R u ≡ u when u ≡ G u

        return bool(self._bottom_up(f, memo, self._kids, universal))

    def _classes(self, x: int, memo: dict[int, tuple[bool, bool, bool]]) -> tuple[bool, bool, bool]:
        """(safety, guarantee, obligation) of node ``x`` from its operands' classes."""
        k = self.kind[x]
        if k in (TT, FF, LIT):
            return (True, True, True)
        kids = [memo[c] for c in self._kids(x)]
        safe = all(c[0] for c in kids)
        guar = all(c[1] for c in kids)
        if k == U:
            safe = False  # a U b is a safety formula only in cases left out here
        elif k == R:
            guar = False
        obl = safe or guar or (k in (AND, OR, X) and all(c[2] for c in kids))
        return (safe, guar, obl)

    # -- syntactic implication ------------------------------------------------------------------------
    def implies(self, f: int, g: int, depth: int = 0) -> bool:
        """A sound (incomplete) check that ``f`` implies ``g`` (gives up past :data:`IMPLIES_DEPTH`)."""
        if f == g or g == self.true or f == self.false:
            return True
        if f == self.true or g == self.false:
            return False
        key = (f, g)
        got = self._imp.get(key)
        if got is not None:
            return got
        if depth > IMPLIES_DEPTH:
            return False
        self._imp[key] = False  # guards against (impossible in practice) cycles
        r = self._implies(f, g, depth + 1)
        self._imp[key] = r
        return r

    def _implies(self, f: int, g: int, d: int) -> bool:
        kf, kg = self.kind[f], self.kind[g]

        def imp(x: int, y: int) -> bool:
            return self.implies(x, y, d)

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
        """Terms ``(guard, next, postponed)`` with ``f ≡ ∨ guard ∧ X(∧ next)`` (operands first)."""
        got = self._exp.get(f)
        if got is not None:
            return got
        return self._bottom_up(f, self._exp, lambda x: () if self.kind[x] == X else self._kids(x),
                               self._expand_one)

    def _expand_one(self, f: int) -> list[Term]:
        k = self.kind[f]
        full = self.full
        empty: frozenset[int] = frozenset()
        exp = self._exp
        terms: list[Term]
        if k == TT:
            terms = [(full, empty, empty)]
        elif k == FF:
            terms = []
        elif k == LIT:
            m = self.ap_mask[self.left(f)]
            terms = [(m if self.b[f] else ~m, empty, empty)]
        elif k == AND:
            terms = [(full, empty, empty)]
            for g in sorted(self.args(f)):
                terms = self.product(terms, exp[g])
        elif k == OR:
            terms = self.reduce_terms([t for g in sorted(self.args(f)) for t in exp[g]])
        elif k == X:
            terms = [(full, self.conjuncts(self.left(f)), empty)]
        elif k == U:
            wait = [(full, frozenset((f,)), frozenset((f,)))]
            terms = self.reduce_terms(exp[self.b[f]] + self.product(exp[self.left(f)], wait))
        else:
            stay = [(full, frozenset((f,)), empty)]
            terms = self.product(exp[self.b[f]], self.reduce_terms(exp[self.left(f)] + stay))
        return terms

    def weaker(self, n1: frozenset[int], n2: frozenset[int]) -> bool:
        """Whether the obligations ``n2`` imply the obligations ``n1`` (``n1 ⊆ n2``, or each element of ``n1``
        implied by one of ``n2``, by the syntactic check)."""
        if n1 <= n2:
            return True
        key = (n1, n2)
        got = self._weak.get(key)
        if got is None:
            got = all(o1 in n2 or any(self._entails(o2, o1) for o2 in n2) for o1 in n1)
            self._weak[key] = got
        return got

    def _entails(self, f: int, g: int) -> bool:
        """``implies``, plus: ``a U b`` implies a pure eventuality ``g`` that ``b`` implies (``F b`` does).

        Only for domination (dropping edges keeps the language); absorbing ``g`` into ``a U b`` inside a
        state would lose track of ``g``'s own eventuality, so :meth:`implies` must not know this rule.
        """
        if self.implies(f, g):
            return True
        return self.kind[f] == U and self.eventual[g] and self.implies(self.b[f], g)

    def product(self, left: list[Term], right: list[Term]) -> list[Term]:
        """Pairwise conjunction of two term lists."""
        out: list[Term] = []
        empty = self.empty
        # a conjunction of two known cubes is the cube of their literals: remembered, so that printing
        # and ordering the guards (min_letter) need not walk the BDD
        cubes = self.g.cube_memo()
        for m1, n1, p1 in left:
            c1 = cubes.get(m1)
            for m2, n2, p2 in right:
                m = m1 & m2
                if m != empty:  # an empty set adds nothing: keep the other one (and its hash, computed once)
                    out.append((m, n1 | n2 if n2 else n1, p1 | p2 if p2 else p1))
                    if c1 is not None and (c2 := cubes.get(m2)) is not None:
                        cubes[m] = (c1[0] | c2[0], c1[1] | c2[1])
        return self.reduce_terms(out)

    def reduce_terms(self, terms: list[Term]) -> list[Term]:
        """Merge terms with equal futures and drop letters of dominated terms.

        A term ``(m2, n2, p2)`` is dominated on the letters it shares with ``(m1, n1, p1)`` when
        ``n2`` implies ``n1`` (:meth:`weaker`) and ``p1 ⊆ p2``: weaker obligations and fewer postponed
        eventualities. A term whose
        guard meets none of the terms before it is kept as it is, without pairwise checks.
        """
        empty = self.empty
        merged: dict[tuple[frozenset[int], frozenset[int]], Any] = {}
        for m, n, p in terms:
            got = merged.get((n, p))
            merged[(n, p)] = m if got is None else got | m
        if len(merged) <= 1:
            return [(m, n, p) for (n, p), m in merged.items()]
        order = self._order
        for key in merged:
            if key not in order:
                n, p = key
                order[key] = (len(n), len(p), sorted(n))
        items = sorted(merged.items(), key=lambda item: order[item[0]])
        out: list[Term] = []
        seen = empty
        for (n, p), m in items:
            if (m & seen) != empty:
                for m1, n1, p1 in out:
                    if p1 <= p and (m & m1) != empty and self.weaker(n1, n):
                        m = m & ~m1
                        if m == empty:
                            break
            if m != empty:
                out.append((m, n, p))
                seen = seen | m
        return out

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


@dataclass(frozen=True, slots=True)
class Tgba:
    """A transition-based generalized Büchi automaton with BDD guards.

    ``edges[q]`` lists ``(guard, dst, postponed)`` where ``postponed`` is a bitmask over the
    ``n_sets`` eventualities; an edge belongs to acceptance set ``i`` iff bit ``i`` is clear.
    ``states[q]`` is the obligation set of state ``q`` (NNF nodes of ``pool``).
    """

    pool: Pool
    states: tuple[frozenset[int], ...]
    edges: tuple[tuple[tuple[Any, int, int], ...], ...]
    n_sets: int
    initial: int


def build_tgba(pool: Pool, root: int, *, max_states: int = DEFAULT_MAX_STATES,
               max_edges: int = DEFAULT_MAX_EDGES) -> Tgba | None:
    """Explore the states reachable from ``root``; ``None`` when ``root`` is ``false``.

    Raises
    ------
    AutomatonTooLarge
        When the exploration passes ``max_states`` states or ``max_edges`` edges.
    """
    canon_memo: dict[frozenset[int], tuple[frozenset[int] | None, bool]] = {}

    def canon(obligations: frozenset[int]) -> tuple[frozenset[int] | None, bool]:
        """The canonical form of a conjunction of obligations (None: false), and whether it differs."""
        got = canon_memo.get(obligations)
        if got is None:
            node = pool.and_(*obligations)
            res = None if node == pool.false else pool.conjuncts(node)
            got = canon_memo[obligations] = (res, res != obligations)
        return got

    start = canon(pool.conjuncts(root))[0]
    if start is None:
        return None
    prefix_memo: dict[tuple[int, ...], list[Term]] = {}
    index: dict[frozenset[int], int] = {start: 0}
    states: list[frozenset[int]] = [start]
    ev_index: dict[int, int] = {}
    bits_memo: dict[frozenset[int], int] = {}  # postponed eventualities -> their bitmask
    all_edges: list[tuple[tuple[Any, int, int], ...]] = []
    n_edges = 0
    i = 0
    while i < len(states):
        state = states[i]
        i += 1
        # the product of the expansions of the obligations, in sorted order; states share sorted prefixes
        # (all the subsets of F p1 & ... & F pn do), so partial products are remembered per prefix
        order = sorted(state)
        k = len(order)
        while k > 0 and tuple(order[:k]) not in prefix_memo:
            k -= 1
        terms = prefix_memo[tuple(order[:k])] if k else [(pool.full, frozenset(), frozenset())]
        for j in range(k, len(order)):
            terms = pool.product(terms, pool.expand(order[j]))
            if len(terms) > max_edges:
                _too_large(max_states, max_edges, len(states), n_edges + len(terms))
            if j + 1 < len(order) and len(prefix_memo) < PREFIX_MEMO_LIMIT:
                prefix_memo[tuple(order[:j + 1])] = terms
        # the products left ``terms`` reduced, and reducing is idempotent: only when canonical forms
        # change a term's obligations (or drop it) can terms merge or dominate anew
        canon_terms: list[Term] = []
        changed = False
        for m, n, p in terms:
            c, differs = canon_memo.get(n) or canon(n)
            changed = changed or differs
            if c is not None:
                canon_terms.append((m, c, p))
        if changed:
            canon_terms = pool.reduce_terms(canon_terms)
        out: list[tuple[Any, int, int]] = []
        for m, n, p in canon_terms:
            dst = index.get(n)
            if dst is None:
                dst = index[n] = len(states)
                states.append(n)
                if len(states) > max_states:
                    _too_large(max_states, max_edges, len(states), n_edges + len(out))
            bits = bits_memo.get(p)
            if bits is None:
                bits = 0
                for e in p:
                    slot = ev_index.get(e)
                    if slot is None:
                        slot = ev_index[e] = len(ev_index)
                    bits |= 1 << slot
                bits_memo[p] = bits
            out.append((m, dst, bits))
        n_edges += len(out)
        if n_edges > max_edges:
            _too_large(max_states, max_edges, len(states), n_edges)
        all_edges.append(tuple(out))
    return Tgba(pool, tuple(states), tuple(all_edges), len(ev_index), 0)


def _too_large(max_states: int, max_edges: int, states: int, edges: int) -> None:
    raise AutomatonTooLarge(
        f"the formula needs a larger automaton than the translator's limit of {max_states} states and "
        f"{max_edges} edges (the tableau had reached {states} states and {edges} edges when it stopped); "
        f"raise the limit (translate(..., max_states=N), ltlrl translate --max-states N) if it is wanted")


def _children(g: Formula, negate: bool) -> tuple[tuple[Formula, bool], ...]:
    """The (subformula, negated?) pairs whose NNF nodes :meth:`Pool._combine` needs for ``(g, negate)``."""
    if isinstance(g, Not):
        return ((g.arg, not negate),)
    if isinstance(g, Next | Finally | Globally):
        return ((g.arg, negate),)
    if isinstance(g, And | Or | Until | Release):
        return ((g.left, negate), (g.right, negate))
    if isinstance(g, Implies):
        return ((g.left, not negate), (g.right, negate))
    if isinstance(g, Equiv | Xor):
        return ((g.left, False), (g.left, True), (g.right, False), (g.right, True))
    if isinstance(g, WeakUntil | StrongRelease):
        return ((g.right, negate), (g.left, negate))
    raise TypeError(f"not an LTL formula node: {g!r}")
