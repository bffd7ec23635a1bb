"""Propositional guards as BDDs (the ``dd`` package: CUDD when its extension imports, else pure Python).

Every guard of the built-in translator and every guard of a :class:`~ltlrl.automata.BuchiAutomaton` is a
binary decision diagram over positional variables ``v0, v1, ...`` (``vj`` stands for ``aps[j]``), so the
cost of an operation depends on the guards, not on the ``2**len(aps)`` letters. One manager per backend is
made on first use and shared (BDD nodes of one manager combine; variable ``vj`` means ``aps[j]`` of
whichever automaton the node belongs to). Dynamic reordering is off, so the variable order is the index
order and every result, printed guards included, is the same on both backends.
"""

from __future__ import annotations

import functools
import gc
import importlib
import os
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, ParamSpec, TypeVar

from ltlrl.automata._guards import literal, minimal_cover, term_formula, term_key
from ltlrl.errors import DependencyNotInstalled, InvalidAutomatonError, UnknownBackendError
from ltlrl.ltl.formula import (
    FALSE,
    And,
    Atom,
    Const,
    Equiv,
    Formula,
    Implies,
    Not,
    Or,
    Xor,
)

__all__ = ["BDD_BACKENDS", "GuardAlgebra", "algebra", "available_bdd_backends", "bdd_work", "check_guard",
           "iter_nodes", "no_cycle_gc"]

#: The BDD backends, best first: ``dd.cudd`` (C) and ``dd.autoref`` (pure Python, always there).
BDD_BACKENDS = ("cudd", "autoref")

#: Guards with at most this many variables in their support are printed by exact two-level minimization
#: (Quine–McCluskey); larger ones by Minato–Morreale's irredundant sum of products.
EXACT_PRINT_SUPPORT = 8

#: Proposition variables ``v0 .. v63`` are declared when the shared manager is made (MAX_APS is 63).
N_VARS = 64

#: Printed guards and smallest letters are remembered per BDD, up to this many of each.
CACHE_LIMIT = 200_000

INSTALL_DD = "the built-in translator needs the 'dd' package: pip install dd"

_MANAGERS: dict[str, Any] = {}
_ALGEBRAS: dict[str, GuardAlgebra] = {}

_P = ParamSpec("_P")
_R = TypeVar("_R")


class _CollectorPause:
    """Process-wide bookkeeping of :func:`no_cycle_gc` (the collector is process-wide too)."""

    lock = threading.Lock()
    depth = 0
    resume = False
    mine = threading.local()  # .depth: how many sections the current thread is inside


@contextmanager
def no_cycle_gc() -> Iterator[None]:
    """Pause Python's cyclic garbage collector for the duration (re-entrant, thread-safe).

    The collector is re-enabled when the outermost section ends, and only if it was enabled when that
    section began (a caller's own ``gc.disable()`` is respected). Reference counting is unaffected, so
    memory that is not in a cycle is freed as usual.

    Examples
    --------
    >>> import gc
    >>> with no_cycle_gc():
    ...     gc.isenabled()
    False
    >>> gc.isenabled()
    True
    """
    pause = _CollectorPause
    mine = pause.mine
    with pause.lock:
        if pause.depth == 0:
            pause.resume = gc.isenabled()
            gc.disable()
        pause.depth += 1
    mine.depth = getattr(mine, "depth", 0) + 1
    try:
        yield
    finally:
        mine.depth -= 1
        with pause.lock:
            pause.depth -= 1
            if pause.depth == 0 and pause.resume:
                gc.enable()


def bdd_work(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """Decorate a function that computes new BDD nodes: it runs inside :func:`no_cycle_gc`."""

    mine = _CollectorPause.mine

    @functools.wraps(fn)
    def run(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        if getattr(mine, "depth", 0):  # this thread already holds the pause: nothing to do
            return fn(*args, **kwargs)
        with no_cycle_gc():
            return fn(*args, **kwargs)

    return run


def _import(backend: str) -> Any:
    try:
        return importlib.import_module(f"dd.{backend}")
    except ImportError:
        return None


def available_bdd_backends() -> tuple[str, ...]:
    """The BDD backends that import here (``autoref`` always does when ``dd`` is installed).

    Examples
    --------
    >>> "autoref" in available_bdd_backends()
    True
    """
    return tuple(b for b in BDD_BACKENDS if _import(b) is not None)


def _resolve(backend: str | None) -> str:
    if backend is None or backend == "auto":
        backend = os.environ.get("LTLRL_BDD", "auto") or "auto"
        if backend == "auto":
            have = available_bdd_backends()
            if not have:
                raise DependencyNotInstalled(INSTALL_DD)
            return have[0]
    if backend not in BDD_BACKENDS:
        from ltlrl.errors import did_you_mean

        raise UnknownBackendError(f"unknown BDD backend {backend!r}{did_you_mean(backend, BDD_BACKENDS)}; "
                                  f"expected one of: auto, {', '.join(BDD_BACKENDS)}")
    if _import(backend) is None:
        raise DependencyNotInstalled(f"the BDD backend dd.{backend} does not import here; "
                                     f"available: {', '.join(available_bdd_backends()) or 'none'} "
                                     f"({INSTALL_DD})")
    return backend


def algebra(backend: str | None = None) -> GuardAlgebra:
    """The shared guard algebra of ``backend`` (``None``/``"auto"``: ``$LTLRL_BDD``, else the best one).

    Examples
    --------
    >>> g = algebra("autoref")
    >>> g.is_false(g.var(0) & ~g.var(0))
    True
    """
    name = _resolve(backend)
    got = _ALGEBRAS.get(name)
    if got is None:
        got = _ALGEBRAS[name] = GuardAlgebra(name)
    return got


class GuardAlgebra:
    """Guards over positional variables ``v0, v1, ...`` in one shared ``dd`` manager.

    Operations are the BDD's own (``&``, ``|``, ``~``, ``==``); this class adds what the automata need:
    building a guard from a propositional :class:`Formula`, printing one back as a compact formula,
    evaluating it on a letter code (bit ``j`` ⇔ ``aps[j]``), and picking a letter of it.
    """

    def __init__(self, backend: str) -> None:
        self.backend = backend
        mgr = _MANAGERS.get(backend)
        if mgr is None:
            mod = _import(backend)
            mgr = mod.BDD()
            if backend == "cudd":
                mgr.configure(reordering=False)
            else:
                _quiet_shutdown(mgr)
            _MANAGERS[backend] = mgr
        self.mgr = mgr
        self.true = mgr.true
        self.false = mgr.false
        self._vars: list[Any] = []
        self._aux: dict[str, Any] = {}
        self._index: dict[str, int] = {}
        self._min_cache: dict[tuple[Any, bool], int] = {}
        # printed guards per BDD and printed cubes per (value, care), each per tuple of propositions
        self._print_cache: dict[tuple[str, ...], dict[Any, Formula]] = {}
        self._term_cache: dict[tuple[str, ...], dict[Any, Formula]] = {}
        self._cube_cache: dict[Any, tuple[int, int] | None] = {}
        self._isop_memo: dict[tuple[Any, Any], tuple[list[tuple[int, int]], Any]] = {}
        # every proposition variable first, so auxiliary (class) variables always come after all of them
        # in the order: an auxiliary variable between two propositions can blow signatures up
        self.var(N_VARS - 1)
        if self._vars[N_VARS - 1].level != N_VARS - 1:  # pragma: no cover - a manager made elsewhere
            raise RuntimeError("the shared BDD manager must declare the proposition variables first")

    def clear_caches(self) -> None:
        """Forget the remembered printed guards and smallest letters (for cold-start measurements)."""
        self._min_cache.clear()
        self._print_cache.clear()
        self._term_cache.clear()
        self._cube_cache.clear()
        self._isop_memo.clear()

    # -- variables -----------------------------------------------------------------------------------------
    def var(self, j: int) -> Any:
        """The guard "``aps[j]`` is true" (``j < N_VARS``)."""
        while len(self._vars) <= j:
            k = len(self._vars)
            name = f"v{k}"
            self.mgr.declare(name)
            self._index[name] = k
            self._vars.append(self.mgr.var(name))
        return self._vars[j]

    def aux(self, name: str) -> Any:
        """An auxiliary variable (class variables of simulations), declared on first use."""
        got = self._aux.get(name)
        if got is None:
            self.mgr.declare(name)
            got = self._aux[name] = self.mgr.var(name)
        return got

    def lit(self, j: int, positive: bool) -> Any:
        v = self.var(j)
        return v if positive else ~v

    def is_false(self, u: Any) -> bool:
        return bool(u == self.false)

    def is_true(self, u: Any) -> bool:
        return bool(u == self.true)

    @bdd_work
    def implies(self, u: Any, v: Any) -> bool:
        return bool((u & ~v) == self.false)

    @bdd_work
    def exist(self, names: Iterable[str], u: Any) -> Any:
        names = list(names)
        return self.mgr.exist(names, u) if names else u

    def support(self, u: Any) -> list[int]:
        """The AP indices the guard depends on, sorted."""
        return sorted(self._index[v] for v in self.mgr.support(u) if v in self._index)

    # -- formulas ------------------------------------------------------------------------------------------
    @bdd_work
    def from_formula(self, guard: Formula, index: dict[str, int]) -> Any:
        """The BDD of a propositional formula whose atoms are numbered by ``index`` (iterative).

        Raises
        ------
        InvalidAutomatonError
            For a temporal operator or an atom outside ``index``.
        """
        check_guard(guard, index)
        memo: dict[int, Any] = {}
        keep: list[Formula] = []
        stack: list[tuple[Formula, bool]] = [(guard, False)]
        while stack:
            f, ready = stack.pop()
            if id(f) in memo:
                continue
            if isinstance(f, Const):
                memo[id(f)] = self.true if f.value else self.false
                continue
            if isinstance(f, Atom):
                memo[id(f)] = self.var(index[f.name])
                continue
            kids: tuple[Formula, ...] = (
                (f.arg,) if isinstance(f, Not) else (f.left, f.right))  # type: ignore[attr-defined]
            if not ready:
                stack.append((f, True))
                stack.extend((k, False) for k in kids if id(k) not in memo)
                continue
            keep.append(f)
            vals = [memo[id(k)] for k in kids]
            if isinstance(f, Not):
                r = ~vals[0]
            elif isinstance(f, And):
                r = vals[0] & vals[1]
            elif isinstance(f, Or):
                r = vals[0] | vals[1]
            elif isinstance(f, Implies):
                r = ~vals[0] | vals[1]
            else:  # Equiv or Xor (check_guard rejected everything else); dd.cudd has no ``^``
                x, y = vals
                r = (x & ~y) | (~x & y)
                if isinstance(f, Equiv):
                    r = ~r
            memo[id(f)] = r
        return memo[id(guard)]

    @bdd_work
    def to_formula(self, u: Any, aps: Sequence[str]) -> Formula:
        """A compact DNF formula of the guard, literals in ``aps`` order (Spot's style of guard).

        Exact two-level minimization when the guard depends on at most :data:`EXACT_PRINT_SUPPORT`
        propositions, else Minato–Morreale's irredundant sum of products.

        Examples
        --------
        >>> g = algebra("autoref")
        >>> str(g.to_formula(g.var(0) & ~g.var(1) | g.var(2), ("a", "b", "c")))
        'a & !b | c'
        """
        return self.to_formulas((u,), aps)[0]

    @bdd_work
    def to_formulas(self, us: Iterable[Any], aps: Sequence[str]) -> list[Formula]:
        """``[to_formula(u, aps) for u in us]``, with the per-call bookkeeping done once."""
        if type(aps) is not tuple:
            aps = tuple(aps)
        printed = self._per_aps(self._print_cache, aps)
        terms = self._per_aps(self._term_cache, aps)
        cubes = self._cube_cache
        false = self.false
        out: list[Formula] = []
        for u in us:
            got = printed.get(u)
            if got is None:
                cube = cubes.get(u, 0)
                if cube == 0:
                    cube = None if u == false else self.as_cube(u)
                if cube is not None:  # ``true`` is the empty cube
                    got = terms.get(cube)
                    if got is None:
                        got = self._term(aps, cube, terms)  # type: ignore[arg-type]
                elif u == false:
                    got = FALSE
                else:
                    got = self._print(u, aps, terms)
                if len(printed) > CACHE_LIMIT:
                    printed.clear()
                printed[u] = got
            out.append(got)
        return out

    @staticmethod
    def _per_aps(caches: dict[tuple[str, ...], dict[Any, Formula]], aps: tuple[str, ...]
                 ) -> dict[Any, Formula]:
        """The cache of ``caches`` for the propositions ``aps`` (made on first use)."""
        got = caches.get(aps)
        if got is None:
            if len(caches) > 64:
                caches.clear()
            got = caches[aps] = {}
        return got

    def _print(self, u: Any, aps: tuple[str, ...], cache: dict[tuple[int, int], Formula]) -> Formula:
        """The minimized DNF of a guard that is not a cube."""
        sup = self.support(u)
        exact = len(sup) <= EXACT_PRINT_SUPPORT
        terms = minimal_cover(self.minterms(u, sup), sup) if exact else self.isop(u)
        if len(terms) > 1:
            terms = sorted(terms, key=term_key)
        out = self._term(aps, terms[0], cache)
        for t in terms[1:]:
            out = Or(out, self._term(aps, t, cache))
        return out

    def _term(self, aps: tuple[str, ...], cube: tuple[int, int], cache: dict[tuple[int, int], Formula]
              ) -> Formula:
        """``term_formula(aps, cube)``, built on the remembered formula of the cube without its last literal.

        The cube guards of one automaton share their prefixes (``p1 & !p2 & p3``, ``p1 & !p2 & !p3``, ...), so
        this makes one conjunction node per guard instead of one per literal. ``cache`` is ``aps``'s.
        """
        got = cache.get(cube)
        if got is not None:
            return got
        value, care = cube
        if care & (care - 1) == 0:  # at most one literal
            got = term_formula(aps, cube)
        else:
            j = care.bit_length() - 1
            top = 1 << j
            rest = (value & ~top, care ^ top)
            prefix = cache.get(rest)
            if prefix is None:
                prefix = self._term(aps, rest, cache)
            got = And(prefix, literal(aps[j], bool(value & top)))
        if len(cache) > CACHE_LIMIT:
            cache.clear()
        cache[cube] = got
        return got

    def cube_memo(self) -> dict[Any, tuple[int, int] | None]:
        """The memo of :meth:`as_cube` (BDD -> cube or None); a caller that conjoins two known cubes may
        record the result, ``(value1 | value2, care1 | care2)``, when it is not ``false``."""
        if len(self._cube_cache) > CACHE_LIMIT:
            self._cube_cache.clear()
        return self._cube_cache

    def as_cube(self, u: Any) -> tuple[int, int] | None:
        """``(value, care)`` when ``u`` is a conjunction of literals, else None (remembered per BDD)."""
        got = self._cube_cache.get(u, 0)
        if got != 0:
            return got  # type: ignore[return-value]
        got = self._as_cube(u)
        if len(self._cube_cache) > CACHE_LIMIT:
            self._cube_cache.clear()
        self._cube_cache[u] = got
        return got

    def _as_cube(self, u: Any) -> tuple[int, int] | None:
        """Walk down the one non-false branch of each node until a node whose answer is remembered.

        Every node passed is a subfunction of ``u`` and is remembered too: the guards of one automaton
        share their lower parts (``!p1 & p2 & !p3`` and ``p2 & !p3``, ...), so most walks stop after a step.
        """
        true, false = self.true, self.false
        memo = self._cube_cache
        path: list[tuple[Any, int, bool]] = []
        got: tuple[int, int] | None
        while True:
            if u == true:
                got = (0, 0)
                break
            if u == false:
                got = None
                break
            if path:
                got = memo.get(u, 0)  # type: ignore[arg-type]
                if got != 0:
                    break
            lo, hi = u.low, u.high
            if u.negated:
                lo, hi = ~lo, ~hi
            bit = 1 << u.level  # a proposition's level is its index
            if lo == false:
                path.append((u, bit, True))
                u = hi
            elif hi == false:
                path.append((u, bit, False))
                u = lo
            else:
                got = None
                path.append((u, 0, False))
                break
        if got is None:
            for v, _, _ in path[1:]:
                memo[v] = None
            return None
        value, care = got
        for v, bit, positive in reversed(path):
            care |= bit
            if positive:
                value |= bit
            got = (value, care)
            memo[v] = got
        return got

    def minterms(self, u: Any, sup: Sequence[int]) -> set[int]:
        """The letters of ``u`` restricted to the support ``sup`` (other bits 0)."""
        pos = {j: k for k, j in enumerate(sup)}
        out: set[int] = set()
        true, false = self.true, self.false

        def free(codes: list[int], js: Sequence[int]) -> list[int]:
            for j in js:
                codes = codes + [c | 1 << j for c in codes]
            return codes

        stack: list[tuple[Any, bool, int, int]] = [(u, False, 0, 0)]
        while stack:
            v, neg, k, code = stack.pop()
            if v in (true, false):
                if (v == true) != neg:
                    out.update(free([code], sup[k:]))
                continue
            j = self._index[v.var]
            n2 = neg ^ v.negated
            at = pos[j]
            for base in free([code], sup[k:at]):
                stack.append((v.low, n2, at + 1, base))
                stack.append((v.high, n2, at + 1, base | 1 << j))
        return out

    @bdd_work
    def isop(self, u: Any) -> list[tuple[int, int]]:
        """Minato–Morreale irredundant sum of products of ``u`` as ``(value, care)`` cubes.

        Recursion depth is bounded by the number of variables (cofactors on the top variable). The memo is
        the algebra's own dict (no self-referencing closure), so no BDD is ever held by a reference cycle.
        """
        memo = self._isop_memo  # results depend on (lo, hi) only: shared by all guards
        if len(memo) > CACHE_LIMIT:
            memo.clear()
        return list(self._isop(u, u, memo)[0])

    def _isop(self, lo: Any, hi: Any, memo: dict[tuple[Any, Any], tuple[list[tuple[int, int]], Any]]
              ) -> tuple[list[tuple[int, int]], Any]:
        false, true = self.false, self.true
        if lo == false:
            return [], false
        if hi == true:
            return [(0, 0)], true
        key = (lo, hi)
        got = memo.get(key)
        if got is not None:
            return got
        # the level of a proposition variable is its index (no reordering; they are declared first)
        jl, jh = lo.level, hi.level
        j = jl if jl < jh else jh
        if jl == j:
            lo0, lo1 = lo.low, lo.high
            if lo.negated:
                lo0, lo1 = ~lo0, ~lo1
        else:
            lo0 = lo1 = lo
        if jh == j:
            hi0, hi1 = hi.low, hi.high
            if hi.negated:
                hi0, hi1 = ~hi0, ~hi1
        else:
            hi0 = hi1 = hi
        c0, r0 = self._isop(lo0 & ~hi1, hi0, memo)
        c1, r1 = self._isop(lo1 & ~hi0, hi1, memo)
        cd, rd = self._isop((lo0 & ~r0) | (lo1 & ~r1), hi0 & hi1, memo)
        bit = 1 << j
        cubes = [(v, c | bit) for v, c in c0]
        cubes += [(v | bit, c | bit) for v, c in c1]
        cubes += cd
        x = self._vars[j]
        res = (cubes, (~x & r0) | (x & r1) | rd)
        memo[key] = res
        return res

    # -- letters -------------------------------------------------------------------------------------------
    def evaluate(self, u: Any, code: int) -> bool:
        """Whether the letter with integer code ``code`` satisfies ``u``."""
        neg = False
        true, false = self.true, self.false
        index = self._index
        while True:
            if u == true:
                return not neg
            if u == false:
                return neg
            neg ^= u.negated
            u = u.high if code >> index[u.var] & 1 else u.low

    def min_letter(self, u: Any, *, fewest: bool = False) -> int:
        """The smallest letter code satisfying ``u``, or -1 if none.

        With ``fewest``: the letter with fewest true propositions, then the smallest code.
        """
        cube = self._cube_cache.get(u, 0)
        if cube == 0:
            cube = None if u == self.false else self.as_cube(u)
        if cube is not None:  # a conjunction of literals: its positive literals, nothing else, are true
            return cube[0]  # type: ignore[index]
        cached = self._min_cache.get((u, fewest))
        if cached is not None:
            return cached
        memo: dict[tuple[Any, bool], tuple[int, int] | None] = {}
        try:
            got = self._best_letter(u, memo, neg=False, fewest=fewest)
        finally:
            memo.clear()
        res = -1 if got is None else got[1]
        if len(self._min_cache) > CACHE_LIMIT:
            self._min_cache.clear()
        self._min_cache[(u, fewest)] = res
        return res

    def _best_letter(self, v: Any, memo: dict[tuple[Any, bool], tuple[int, int] | None], *, neg: bool,
                     fewest: bool) -> tuple[int, int] | None:
        """``(true propositions, code)`` of the best letter of ``v`` (negated if ``neg``), or None."""
        true, false = self.true, self.false
        if v in (true, false):
            return (0, 0) if (v == true) != neg else None
        key = (v, neg)
        if key in memo:
            return memo[key]
        n2 = neg ^ v.negated
        bit = 1 << v.level  # a proposition's level is its index
        lo = self._best_letter(v.low, memo, neg=n2, fewest=fewest)
        hi = self._best_letter(v.high, memo, neg=n2, fewest=fewest)
        cands = []
        if lo is not None:
            cands.append(lo)
        if hi is not None:
            cands.append((hi[0] + 1, hi[1] | bit))
        r = min(cands, key=(lambda c: c) if fewest else (lambda c: (c[1], c[0]))) if cands else None
        memo[key] = r
        return r

    @bdd_work
    def minterm(self, code: int, n: int) -> Any:
        """The guard true exactly on the letter ``code`` over ``n`` propositions."""
        u = self.true
        for j in range(n):
            u &= self.lit(j, bool(code >> j & 1))
        return u


def iter_nodes(f: Formula) -> Iterable[object]:
    """Every distinct node of ``f`` (by identity), parents before children; iterative, any depth."""
    stack: list[object] = [f]
    seen: set[int] = set()
    while stack:
        g = stack.pop()
        if id(g) in seen:
            continue
        seen.add(id(g))
        yield g
        stack.extend(getattr(g, name) for name in ("arg", "left", "right") if hasattr(g, name))


def _quiet_shutdown(mgr: Any) -> None:
    """Skip dd's check, when the pure-Python manager is destroyed, that no node is referenced any more.

    The manager is shared for the life of the process; at interpreter exit, guards cached in automata may
    be finalized after it, which would make that check print an assertion error while Python shuts down.
    """
    inner = getattr(mgr, "_bdd", None)
    if inner is None:  # pragma: no cover - other dd versions
        return
    base = type(inner)
    quiet = type("SharedBDD", (base,), {"__del__": lambda self: None, "__module__": __name__})
    inner.__class__ = quiet


def check_guard(guard: Formula, index: dict[str, int] | Sequence[str]) -> None:
    """Raise :class:`InvalidAutomatonError` unless ``guard`` is propositional over ``index`` (iterative).

    Examples
    --------
    >>> check_guard(Atom("a") & ~Atom("b"), ("a", "b"))
    >>> check_guard(Atom("c"), ("a", "b"))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ltlrl.errors.InvalidAutomatonError: guard mentions proposition 'c', which is not among ... ['a', 'b']
    """
    names = index if isinstance(index, dict) else {ap: j for j, ap in enumerate(index)}
    for f in iter_nodes(guard):
        if isinstance(f, Const):
            continue
        if isinstance(f, Atom):
            if f.name not in names:
                from ltlrl.errors import did_you_mean

                raise InvalidAutomatonError(
                    f"guard mentions proposition {f.name!r}, which is not among the automaton's "
                    f"APs {list(names)}{did_you_mean(f.name, names)}")
            continue
        if isinstance(f, Not | And | Or | Implies | Equiv | Xor):
            continue
        if isinstance(f, Formula):
            raise InvalidAutomatonError(
                f"guard {_show(guard)} is not propositional: it uses the temporal operator "
                f"{getattr(f, 'symbol', type(f).__name__)!r}")
        else:
            raise InvalidAutomatonError(f"guard must be a Formula, got {type(f).__name__}: {f!r}")


def _show(f: Formula) -> str:
    try:
        return repr(str(f))
    except Exception:  # the printer may be unavailable or the formula too deep
        return repr(type(f).__name__)
