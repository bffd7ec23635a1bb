"""The immutable, self-validating state-based Büchi automaton and its graph algorithms (acceptance, trim)."""

from __future__ import annotations

import contextvars
import itertools
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

from ltlrl._graphs import scc_ids as _scc_ids
from ltlrl.automata._bdd import GuardAlgebra, algebra, bdd_work, check_guard
from ltlrl.errors import AutomatonTooLarge, InvalidAutomatonError
from ltlrl.ltl.formula import Formula

__all__ = ["MAX_APS", "MAX_STATES", "MAX_TABLE_ENTRIES", "BuchiAutomaton", "Edge", "Label", "SuccessorRows",
           "reachable_states"]

#: The most atomic propositions an automaton may have (a letter's code must fit a signed 64-bit integer).
MAX_APS = 63
#: The most states an automaton may have (files claiming more are refused before anything is built).
MAX_STATES = 1_000_000
#: :attr:`BuchiAutomaton.succ_table` (every state × every one of the ``2**len(aps)`` letters) is refused
#: above this many entries; :meth:`BuchiAutomaton.successor_table` for the letters that occur has no limit.
MAX_TABLE_ENTRIES = 1 << 22

# Set while an automaton is built from guards that are known to be valid (see ``from_guard_bdds``).
_TRUSTED: contextvars.ContextVar[bool] = contextvars.ContextVar("ltlrl_trusted_guards", default=False)

#: A letter: the set of atomic propositions true at a step.
Label = frozenset[str]
#: An edge ``(src, guard, dst)`` with a propositional guard.
Edge = tuple[int, Formula, int]


def _is_int(x: object) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _show_edge(e: Any) -> str:
    """An edge for messages, with the guard in LTL syntax (never a Formula repr)."""
    if isinstance(e, tuple | list) and len(e) == 3 and isinstance(e[1], Formula):
        from ltlrl.ltl.printer import to_string

        return f"({e[0]!r}, {to_string(e[1])!r}, {e[2]!r})"
    text = repr(e)
    return text if len(text) <= 120 else text[:117] + "..."


@dataclass(frozen=True)
class BuchiAutomaton:
    """A state-based Büchi automaton over letters ``frozenset[str]`` of atomic propositions.

    States are ``0 .. n_states - 1``; a run reads one letter per step and is accepting when it visits
    ``accepting`` infinitely often. Letters are also encoded as integers: bit ``j`` set ⇔ ``aps[j]`` true.

    Guards are kept as BDDs internally (built on first use), so nothing here enumerates the
    ``2**len(aps)`` letters: :meth:`successors` evaluates the guards of one state on one letter (and
    remembers the answer), and :meth:`successor_table` gives the successors for just the letters a caller
    can produce. The full table :attr:`succ_table` is built only on demand, for small alphabets.

    Parameters
    ----------
    aps : tuple of str
        The atomic propositions, sorted and distinct (at most :data:`MAX_APS`).
    n_states : int
        Number of states (at least 1).
    initial : int
        The initial state.
    accepting : frozenset of int
        The accepting states.
    edges : tuple of (src, guard, dst)
        Guarded edges; a guard is a propositional Formula over ``aps``.
    name : str
        Free text (e.g. the formula the automaton was built from).

    Raises
    ------
    InvalidAutomatonError
        Naming the offending state, proposition or edge.

    Examples
    --------
    >>> from ltlrl.ltl.formula import Atom, TRUE
    >>> a = Atom("a")
    >>> gfa = BuchiAutomaton(("a",), 2, 0, frozenset({1}), ((0, ~a, 0), (0, a, 1), (1, ~a, 0), (1, a, 1)))
    >>> gfa.successors(0, {"a"}), gfa.letter_index({"a", "zzz"})
    ((1,), 1)
    >>> gfa.accepts([], [set(), {"a"}]), gfa.accepts([{"a"}], [set()])
    (True, False)
    >>> gfa.is_deterministic(), gfa.is_complete(), gfa.is_empty()
    (True, True, False)
    """

    aps: tuple[str, ...]
    n_states: int
    initial: int
    accepting: frozenset[int]
    edges: tuple[Edge, ...]
    name: str = ""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        aps = tuple(self.aps) if not isinstance(self.aps, str) else (self.aps,)
        for ap in aps:
            if not isinstance(ap, str) or not ap:
                raise InvalidAutomatonError(f"atomic propositions must be non-empty strings, got {ap!r}")
        if len(set(aps)) != len(aps):
            dup = sorted({ap for ap in aps if aps.count(ap) > 1})
            raise InvalidAutomatonError(f"atomic propositions must be distinct; repeated: {dup}")
        if list(aps) != sorted(aps):
            raise InvalidAutomatonError(f"atomic propositions must be sorted: got {list(aps)}, "
                                        f"expected {sorted(aps)}")
        if len(aps) > MAX_APS:
            raise InvalidAutomatonError(
                f"{len(aps)} atomic propositions given; at most {MAX_APS} are supported "
                f"(a letter is a {MAX_APS}-bit integer code)"
            )
        set_(self, "aps", aps)
        if not _is_int(self.n_states) or self.n_states < 1:
            raise InvalidAutomatonError(f"n_states must be an integer >= 1, got {self.n_states!r}")
        if self.n_states > MAX_STATES:
            raise InvalidAutomatonError(f"{self.n_states:,} states; at most {MAX_STATES:,} are supported")
        n = self.n_states
        if not _is_int(self.initial) or not 0 <= self.initial < n:
            raise InvalidAutomatonError(
                f"initial state {self.initial!r} is not a state (expected 0..{n - 1})")
        if isinstance(self.accepting, str | bytes) or not isinstance(self.accepting, Iterable):
            raise InvalidAutomatonError(f"accepting must be a set of states, got {self.accepting!r}")
        for q in self.accepting:
            if not _is_int(q):
                raise InvalidAutomatonError(f"accepting state {q!r} is not a state (expected an integer "
                                            f"0..{n - 1})")
        accepting = frozenset(self.accepting)
        for q in accepting:
            if not _is_int(q) or not 0 <= q < n:
                raise InvalidAutomatonError(f"accepting state {q!r} is not a state (expected 0..{n - 1})")
        set_(self, "accepting", accepting)
        edges: tuple[tuple[Any, ...], ...] = tuple(tuple(e) for e in self.edges)
        index = {ap: j for j, ap in enumerate(aps)}
        checked: set[int] = set()
        # edges built by from_guard_bdds are (int, Formula, int) triples over the states by construction
        for k, e in enumerate(() if _TRUSTED.get() else edges):
            if len(e) != 3:
                raise InvalidAutomatonError(f"edge #{k} {_show_edge(e)} is not a (src, guard, dst) triple")
            src, guard, dst = e
            for role, end in (("source", src), ("target", dst)):
                if not _is_int(end) or not 0 <= end < n:
                    raise InvalidAutomatonError(
                        f"edge #{k} {_show_edge(e)}: {role} state {end!r} is not a state (expected "
                        f"0..{n - 1})")
            if not isinstance(guard, Formula):
                raise InvalidAutomatonError(f"edge #{k} ({src} -> {dst}): guard must be a Formula, "
                                            f"got {type(guard).__name__}")
            if id(guard) in checked or _TRUSTED.get():
                continue
            try:
                check_guard(guard, index)
            except InvalidAutomatonError as exc:
                raise InvalidAutomatonError(f"edge #{k} ({src} -> {dst}): {exc}") from None
            checked.add(id(guard))
        set_(self, "edges", edges)
        if not isinstance(self.name, str):
            raise InvalidAutomatonError(f"name must be a string, got {type(self.name).__name__}")

    @classmethod
    @bdd_work
    def from_guard_bdds(cls, aps: Sequence[str], n_states: int, initial: int, accepting: Iterable[int],
                        pairs: Mapping[tuple[int, int], Any], name: str = "", *,
                        guards: GuardAlgebra | None = None) -> BuchiAutomaton:
        """Build an automaton from one BDD guard per ``(src, dst)`` pair (positional variables of ``guards``).

        Guards are printed with :meth:`GuardAlgebra.to_formula`; the BDDs are kept, so nothing is
        recompiled. Pairs with an unsatisfiable guard are left out; edges are sorted by ``(src, dst)``.
        """
        g = guards if guards is not None else algebra()
        aps = tuple(aps)
        empty = g.false
        kept = {k: u for k in sorted(pairs) if (u := pairs[k]) != empty}
        printed = g.to_formulas(kept.values(), aps)
        edges = tuple((s, f, d) for (s, d), f in zip(kept, printed, strict=True))
        token = _TRUSTED.set(True)
        try:
            aut = cls(aps, n_states, initial, frozenset(accepting), edges, name)
        finally:
            _TRUSTED.reset(token)
        aut._put("_g_cache", g)
        aut._put("_pairs_cache", kept)
        return aut

    # -- pickling: the BDD caches stay behind -------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def __setstate__(self, state: Mapping[str, Any]) -> None:
        for key, value in state.items():
            object.__setattr__(self, key, value)

    # -- compilation (lazy) ---------------------------------------------------------------------------------

    def _cache(self, key: str) -> Any:
        return self.__dict__.get(key)

    def _put(self, key: str, value: Any) -> Any:
        object.__setattr__(self, key, value)
        return value

    @property
    def _guards(self) -> GuardAlgebra:
        got = self._cache("_g_cache")
        return got if got is not None else self._put("_g_cache", algebra())

    @bdd_work
    def pair_guards(self) -> dict[tuple[int, int], Any]:
        """``{(src, dst): BDD}``: the union of the guards from ``src`` to ``dst`` (if satisfiable).

        The BDDs belong to the shared :func:`ltlrl.automata._bdd.algebra`; variable ``vj`` is ``aps[j]``.
        """
        got = self._cache("_pairs_cache")
        if got is not None:
            return got
        g = self._guards
        index = self._ap_index
        memo: dict[int, Any] = {}
        pairs: dict[tuple[int, int], Any] = {}
        keep = []
        for src, guard, dst in self.edges:
            u = memo.get(id(guard))
            if u is None:
                u = memo[id(guard)] = g.from_formula(guard, index)
                keep.append(guard)
            if u == g.false:
                continue
            old = pairs.get((src, dst))
            pairs[(src, dst)] = u if old is None else old | u
        return self._put("_pairs_cache", pairs)

    def _out(self, q: int) -> tuple[tuple[int, Any], ...]:
        """The (dst, guard) pairs of state ``q``, by destination."""
        got = self._cache("_out_cache")
        if got is None:
            per: list[list[tuple[int, Any]]] = [[] for _ in range(self.n_states)]
            for (src, dst), u in sorted(self.pair_guards().items(), key=lambda item: item[0]):
                per[src].append((dst, u))
            got = self._put("_out_cache", tuple(tuple(x) for x in per))
        return got[q]

    @property
    def succ_table(self) -> tuple[tuple[tuple[int, ...], ...], ...]:
        """Per state, per letter code (all ``2**len(aps)`` of them), the sorted successor tuple.

        Built on first use. Prefer :meth:`successor_table` for the letters a caller can actually produce.

        Raises
        ------
        AutomatonTooLarge
            When ``n_states * 2**len(aps)`` exceeds :data:`MAX_TABLE_ENTRIES`.
        """
        got = self._cache("_table_cache")
        if got is not None:
            return got
        entries = self.n_states << len(self.aps)
        if entries > MAX_TABLE_ENTRIES:
            raise AutomatonTooLarge(
                f"the full successor table of this automaton would have {self.n_states} states x "
                f"2**{len(self.aps)} letters = {entries} entries (the limit is {MAX_TABLE_ENTRIES}); "
                f"ask for the letters that occur with successor_table(letters) instead")
        table = self.successor_table(range(self.n_letters))
        return self._put("_table_cache", table)

    def successor_table(self, letters: Iterable[int | Iterable[str]]
                        ) -> tuple[tuple[tuple[int, ...], ...], ...]:
        """Per state, for each of ``letters`` in order, the sorted successor tuple.

        ``letters`` are letter codes (bit ``j`` ⇔ ``aps[j]``) or sets of propositions (others ignored): the
        letters a caller can actually produce, e.g. the labels a gridworld can emit. The cost is
        ``n_states × len(letters)`` guard evaluations, whatever ``2**len(aps)`` is.

        Examples
        --------
        >>> from ltlrl.ltl.formula import Atom, TRUE
        >>> aut = BuchiAutomaton(("a", "b"), 2, 0, {1}, [(0, TRUE, 0), (0, Atom("a"), 1), (1, TRUE, 1)])
        >>> aut.successor_table([0, {"a"}])
        (((0,), (0, 1)), ((1,), (1,)))
        """
        codes = [x if _is_int(x) else self.letter_index(x) for x in letters]  # type: ignore[arg-type]
        return tuple(tuple(self.successors(q, c) for c in codes) for q in range(self.n_states))

    def successor_rows(self) -> SuccessorRows:
        """A lazy ``rows[q][code]`` view of :attr:`succ_table` for any alphabet size (answers cached).

        Examples
        --------
        >>> from ltlrl.ltl.formula import Atom, TRUE
        >>> aut = BuchiAutomaton(("a",), 2, 0, {1}, [(0, TRUE, 0), (0, Atom("a"), 1), (1, TRUE, 1)])
        >>> rows = aut.successor_rows()
        >>> rows[0][1], len(rows), len(rows[0])
        ((0, 1), 2, 2)
        """
        return SuccessorRows(self)

    @bdd_work
    def max_branching(self) -> int:
        """The largest number of successors of any state on any one letter (0 without edges).

        Computed from the guards (the letters of a state are split only by its own guards).
        """
        got = self._cache("_branch_cache")
        if got is not None:
            return int(got)
        g = self._guards
        best = 0
        for q in range(self.n_states):
            cells: list[tuple[Any, int]] = [(g.true, 0)]
            for _d, u in self._out(q):
                split = []
                for c, k in cells:
                    inside, outside = c & u, c & ~u
                    if inside != g.false:
                        split.append((inside, k + 1))
                    if outside != g.false:
                        split.append((outside, k))
                cells = split
                if len(cells) > 4096:  # give the out-degree, an upper bound
                    cells = [(g.true, len(self._out(q)))]
                    break
            best = max(best, max(k for _c, k in cells))
        return int(self._put("_branch_cache", best))

    @property
    def n_letters(self) -> int:
        """``2 ** len(aps)``."""
        return 1 << len(self.aps)

    def pair_masks(self) -> dict[tuple[int, int], int]:
        """``{(src, dst): bitset of letter codes}`` for every pair with a satisfiable edge.

        This enumerates the ``2**len(aps)`` letters (refused like :attr:`succ_table`); prefer
        :meth:`pair_guards`.
        """
        table = self.succ_table
        out: dict[tuple[int, int], int] = {}
        for q, row in enumerate(table):
            for code, succ in enumerate(row):
                for d in succ:
                    out[(q, d)] = out.get((q, d), 0) | 1 << code
        return out

    def graph(self) -> tuple[tuple[int, ...], ...]:
        """Per state, the sorted successors over any letter (edges with unsatisfiable guards ignored)."""
        return tuple(tuple(d for d, _u in self._out(q)) for q in range(self.n_states))

    # -- letters ---------------------------------------------------------------------------------------------

    def letter_index(self, letter: Iterable[str]) -> int:
        """The integer code of ``letter`` (bit ``j`` ⇔ ``aps[j]`` in it); APs not in ``aps`` are ignored.

        Examples
        --------
        >>> BuchiAutomaton(("a", "b"), 1, 0, frozenset(), ()).letter_index({"b", "c"})
        2
        """
        if isinstance(letter, str):
            raise TypeError(f"a letter is a set of propositions, got the string {letter!r} "
                            f"(write {{{letter!r}}} for the letter where only {letter!r} holds)")
        index = self._ap_index
        code = 0
        for ap in letter:
            j = index.get(ap)
            if j is not None:
                code |= 1 << j
        return code

    @property
    def _ap_index(self) -> dict[str, int]:
        cached = self.__dict__.get("_ap_index_cache")
        if cached is None:
            cached = {ap: j for j, ap in enumerate(self.aps)}
            object.__setattr__(self, "_ap_index_cache", cached)
        return cached

    def letter_set(self, index: int) -> Label:
        """The letter (set of true APs) whose code is ``index``."""
        return frozenset(ap for j, ap in enumerate(self.aps) if index >> j & 1)

    def successors(self, q: int, letter: Iterable[str] | int) -> tuple[int, ...]:
        """The sorted successor states of ``q`` reading ``letter`` (a set of APs, or its integer code).

        Evaluates the guards of ``q`` on the letter once; the answer is remembered.
        """
        code = letter if _is_int(letter) else self.letter_index(letter)  # type: ignore[arg-type]
        cache = self._cache("_succ_cache")
        if cache is None:
            cache = self._put("_succ_cache", {})
        key = (q, code)
        got = cache.get(key)
        if got is None:
            if not 0 <= code < 1 << len(self.aps):  # type: ignore[operator]
                raise ValueError(f"letter code {code} out of range 0..{(1 << len(self.aps)) - 1} "
                                 f"for APs {list(self.aps)}")
            ev = self._guards.evaluate
            got = cache[key] = tuple(d for d, u in self._out(q) if ev(u, code))  # type: ignore[arg-type]
        return got

    # -- properties ------------------------------------------------------------------------------------------

    @bdd_work
    def is_deterministic(self) -> bool:
        """At most one successor per state and letter."""
        got = self._cache("_det_cache")
        if got is None:
            g = self._guards
            got = True
            for q in range(self.n_states):
                seen = g.false
                for _d, u in self._out(q):
                    if (seen & u) != g.false:
                        got = False
                        break
                    seen = seen | u
                if not got:
                    break
            self._put("_det_cache", got)
        return bool(got)

    @bdd_work
    def is_complete(self) -> bool:
        """At least one successor per state and letter."""
        g = self._guards
        for q in range(self.n_states):
            cover = g.false
            for _d, u in self._out(q):
                cover = cover | u
            if cover != g.true:
                return False
        return True

    def with_rejecting_sink(self) -> tuple[BuchiAutomaton, int | None]:
        """The automaton made complete by a rejecting sink for the letters without a successor, and the
        sink's index (``(self, None)`` when it is complete already). A policy's memory needs a successor
        for every letter the world can produce; the sink records "the task can no longer hold".

        >>> from ltlrl.ltl.formula import Atom
        >>> aut = BuchiAutomaton(("a",), 1, 0, {0}, [(0, Atom("a"), 0)])
        >>> full, sink = aut.with_rejecting_sink()
        >>> (full.n_states, sink, full.is_complete(), sorted(full.accepting))
        (2, 1, True, [0])
        """
        from ltlrl.ltl.formula import TRUE

        if self.is_complete():
            return self, None
        sink = self.n_states
        edges = list(self.edges)
        for q in range(self.n_states):
            if any(not s for s in self.succ_table[q]):
                edges.append((q, self.complement_guard(q), sink))
        edges.append((sink, TRUE, sink))
        name = f"{self.name} + rejecting sink" if self.name else "rejecting sink added"
        full = BuchiAutomaton(self.aps, self.n_states + 1, self.initial, self.accepting, tuple(edges), name)
        return full, sink

    def live_states(self) -> frozenset[int]:
        """States from which some accepting cycle is reachable (whether or not reachable themselves)."""
        graph = self.graph()
        comp = _scc_ids(graph)
        good = _accepting_components(graph, comp, self.accepting)
        seeds = [q for q in range(self.n_states) if comp[q] in good]
        return frozenset(_reach(_reverse(graph), seeds))

    def is_empty(self) -> bool:
        """True when no word is accepted (no accepting cycle is reachable from the initial state)."""
        graph = self.graph()
        reach = _reach(graph, [self.initial])
        sub = tuple(tuple(d for d in graph[q] if d in reach) if q in reach else ()
                    for q in range(self.n_states))
        comp = _scc_ids(sub)
        good = _accepting_components(sub, comp, self.accepting & reach)
        return not good

    # -- words -----------------------------------------------------------------------------------------------

    def accepts(self, prefix: Sequence[Iterable[str] | int], cycle: Sequence[Iterable[str] | int]) -> bool:
        """Whether the lasso word ``prefix · cycle^ω`` is accepted (exact, by a product with the lasso).

        Letters are sets of propositions or their integer codes.

        Raises
        ------
        ValueError
            When ``cycle`` is empty.
        """
        if len(cycle) == 0:
            raise ValueError("the cycle of a lasso word must be non-empty")
        word: list[int] = [x if isinstance(x, int) else self.letter_index(x) for x in [*prefix, *cycle]]
        p, total = len(prefix), len(prefix) + len(cycle)
        succ = self.successors

        def nxt(i: int) -> int:
            return i + 1 if i + 1 < total else p

        # product nodes (q, i) encoded as q * total + i: "in state q, about to read position i"
        start = self.initial * total
        seen = {start}
        order = [start]
        stack = [start]
        while stack:
            x = stack.pop()
            q, i = divmod(x, total)
            j = nxt(i)
            for d in succ(q, word[i]):
                y = d * total + j
                if y not in seen:
                    seen.add(y)
                    order.append(y)
                    stack.append(y)
        # only nodes with i >= p can be on a cycle; restrict to the reachable cycle part
        nodes = [x for x in order if x % total >= p]
        if not nodes:
            return False
        local = {x: k for k, x in enumerate(nodes)}
        adj: list[tuple[int, ...]] = []
        for x in nodes:
            q, i = divmod(x, total)
            j = nxt(i)
            adj.append(tuple(local[d * total + j] for d in succ(q, word[i])))
        comp = _scc_ids(adj)
        acc = self.accepting
        acc_nodes = [k for k, x in enumerate(nodes) if x // total in acc]
        return bool(_accepting_components(adj, comp, acc_nodes))

    def accepting_lasso(self) -> tuple[list[Label], list[Label]] | None:
        """A short accepted lasso word ``(prefix, cycle)``, or None when the language is empty.

        Breadth-first search to the nearest accepting state on a cycle, then a shortest cycle back to it;
        each letter is the satisfying assignment of the guard with fewest true APs.

        Examples
        --------
        >>> from ltlrl.ltl.formula import Atom, TRUE
        >>> a = Atom("a")
        >>> aut = BuchiAutomaton(("a",), 2, 0, {1}, [(0, TRUE, 0), (0, a, 1), (1, TRUE, 1)])
        >>> aut.accepting_lasso()
        ([frozenset({'a'})], [frozenset()])
        """
        graph = self.graph()
        dist, parent = _bfs(graph, self.initial)
        comp = _scc_ids(graph)
        good = _accepting_components(graph, comp, self.accepting)
        cands = sorted((dist[q], q) for q in self.accepting if q in dist and comp[q] in good)
        if not cands:
            return None
        pm = self.pair_guards()
        g = self._guards
        best: tuple[int, list[int], list[int]] | None = None
        for d0, q in cands[:64]:
            if best is not None and d0 >= best[0]:
                break
            path = _path(parent, q)
            loop = _shortest_cycle(graph, q, comp)
            total = len(path) + len(loop)
            if best is None or total < best[0]:
                best = (total, path, loop)
        assert best is not None
        _, path, loop = best

        def letters(states: list[int]) -> list[Label]:
            return [self.letter_set(g.min_letter(pm[(a, b)], fewest=True))
                    for a, b in itertools.pairwise(states)]

        return letters(path), letters(loop)

    # -- transformations -------------------------------------------------------------------------------------

    def trim(self) -> BuchiAutomaton:
        """Remove unreachable and dead states, renumbering the rest in BFS order from the initial state.

        An empty language gives the one-state automaton with no accepting state and no edge.
        """
        graph = self.graph()
        reach = _reach(graph, [self.initial])
        useful = self.live_states() & reach
        if self.initial not in useful:
            return BuchiAutomaton(self.aps, 1, 0, frozenset(), (), self.name)
        pm = self.pair_guards()
        g = self._guards
        order = {self.initial: 0}
        queue = deque([self.initial])
        while queue:
            q = queue.popleft()
            nbrs = sorted((d for d in graph[q] if d in useful), key=lambda d: (g.min_letter(pm[(q, d)]), d))
            for d in nbrs:
                if d not in order:
                    order[d] = len(order)
                    queue.append(d)
        edges = sorted(
            ((order[s], guard, order[d]) for s, guard, d in self.edges
             if (s, d) in pm and s in order and d in order and self._satisfiable(guard)),
            key=lambda e: (e[0], e[2]),
        )
        accepting = frozenset(order[q] for q in self.accepting if q in order)
        return BuchiAutomaton(self.aps, len(order), 0, accepting,
                              tuple(edges), self.name)

    def with_aps(self, aps: Iterable[str]) -> BuchiAutomaton:
        """The same automaton over a larger (sorted) set of propositions (guards unchanged)."""
        new = tuple(sorted(set(aps) | set(self.aps)))
        return BuchiAutomaton(new, self.n_states, self.initial, self.accepting, self.edges, self.name)

    @bdd_work
    def _satisfiable(self, guard: Formula) -> bool:
        g = self._guards
        return g.from_formula(guard, self._ap_index) != g.false

    @bdd_work
    def complement_guard(self, q: int) -> Formula:
        """The letters on which ``q`` has no successor, as a formula (``false`` when ``q`` is complete)."""
        g = self._guards
        cover = g.false
        for _d, u in self._out(q):
            cover = cover | u
        return g.to_formula(~cover, self.aps)

    # -- serialisation ---------------------------------------------------------------------------------------

    def to_json(self) -> dict[str, Any]:
        """The automaton as JSON-ready data (the documented contract schema; stable output).

        ``{"aps", "states", "initial", "accepting", "edges": [[src, guard, dst], ...], "deterministic"}``;
        guards in LTL syntax; edges sorted by source, target, guard text.
        """
        from ltlrl.ltl import to_string

        edges = sorted(([s, to_string(g), d] for s, g, d in self.edges), key=lambda e: (e[0], e[2], e[1]))
        return {
            "aps": list(self.aps),
            "states": self.n_states,
            "initial": self.initial,
            "accepting": sorted(self.accepting),
            "edges": edges,
            "deterministic": self.is_deterministic(),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any], *, name: str = "") -> BuchiAutomaton:
        """Read the :meth:`to_json` schema back (validating; extra keys ``levels``/``name`` allowed).

        Raises
        ------
        InvalidAutomatonError
            For a missing or mistyped key, a guard that does not parse, or an inconsistent automaton.

        Examples
        --------
        >>> from ltlrl.ltl.formula import Atom, TRUE
        >>> aut = BuchiAutomaton(("a",), 2, 0, {1}, [(0, TRUE, 0), (0, Atom("a"), 1), (1, TRUE, 1)])
        >>> BuchiAutomaton.from_json(aut.to_json()) == aut
        True
        """
        from ltlrl.errors import FormulaSyntaxError
        from ltlrl.ltl import parse

        if not isinstance(data, Mapping):
            raise InvalidAutomatonError(f"automaton JSON must be an object, got {type(data).__name__}")
        required = {"aps": list, "states": int, "initial": int, "accepting": list, "edges": list}
        for key, typ in required.items():
            if key not in data:
                raise InvalidAutomatonError(f"automaton JSON lacks the key {key!r} (expected keys: "
                                            f"{', '.join(required)}, and optionally 'deterministic')")
            v = data[key]
            if not isinstance(v, typ) or (typ is int and isinstance(v, bool)):
                kind = "an integer" if typ is int else "a list"
                raise InvalidAutomatonError(f"automaton JSON key {key!r} must be {kind}, got {v!r}")
        for key in ("aps", "accepting"):
            for k, v in enumerate(data[key]):
                if not isinstance(v, str if key == "aps" else int) or isinstance(v, bool):
                    kind = "a proposition name (a string)" if key == "aps" else "a state number"
                    raise InvalidAutomatonError(f"automaton JSON {key}[{k}] must be {kind}, got "
                                                f"{_show_edge(v)}")
        if data["states"] > MAX_STATES:  # before parsing thousands of guards for nothing
            raise InvalidAutomatonError(f"automaton JSON claims {data['states']:,} states; at most "
                                        f"{MAX_STATES:,} are supported")
        edges = []
        for k, e in enumerate(data["edges"]):
            if not isinstance(e, list | tuple) or len(e) != 3 or not isinstance(e[1], str):
                raise InvalidAutomatonError(f"automaton JSON edge #{k} {_show_edge(e)}: expected "
                                            f"[src, \"guard\", dst]")
            try:
                g = parse(e[1])
            except FormulaSyntaxError as exc:
                raise InvalidAutomatonError(
                    f"automaton JSON edge #{k}: guard does not parse: {exc}") from None
            edges.append((e[0], g, e[2]))
        nm = data.get("name", name)
        aut = cls(tuple(data["aps"]), data["states"], data["initial"], frozenset(data["accepting"]),
                  tuple(edges), nm if isinstance(nm, str) else name)
        det = data.get("deterministic")
        if det is not None and det != aut.is_deterministic():
            raise InvalidAutomatonError(f"automaton JSON says deterministic={det!r}, but the automaton "
                                        f"{'is' if aut.is_deterministic() else 'is not'} deterministic")
        return aut

    def to_hoa(self) -> str:
        """The automaton in the HOA v1 format (state-based Büchi)."""
        from ltlrl.automata.hoa import write_hoa

        return write_hoa(self)

    @classmethod
    def from_hoa(cls, text: str) -> BuchiAutomaton:
        """Read a HOA v1 automaton (see :func:`ltlrl.automata.hoa.read_hoa`)."""
        from ltlrl.automata.hoa import read_hoa

        return read_hoa(text)

    def to_dot(self, *, title: str | None = None, highlight_states: Iterable[int] = (),
               highlight_edges: Iterable[tuple[int, int]] = (),
               levels: Mapping[int, int | None] | None = None, id_prefix: str | None = None,
               factor: bool | None = None) -> str:
        """DOT text in Spot's visual conventions (see :func:`ltlrl.automata.dot.to_dot`)."""
        from ltlrl.automata.dot import to_dot

        return to_dot(self, title=title, highlight_states=highlight_states, highlight_edges=highlight_edges,
                      levels=levels, id_prefix=id_prefix, factor=factor)

    def _repr_svg_(self) -> str | None:
        """SVG for Jupyter; None and a warning saying what to install when Graphviz's dot is missing."""
        from ltlrl.render.notebook import svg_of

        return svg_of(self)

    def __str__(self) -> str:
        det = "deterministic" if self.is_deterministic() else "nondeterministic"
        nm = f" {self.name!r}" if self.name else ""
        s = "" if self.n_states == 1 else "s"
        return (f"BuchiAutomaton{nm}: {self.n_states} state{s}, {len(self.accepting)} accepting, "
                f"{len(self.edges)} edge{'' if len(self.edges) == 1 else 's'}, APs {list(self.aps)}, {det}")


# ---------------------------------------------------------------------------------------------------------
# graph helpers (plain ints and lists; iterative)


class SuccessorRows(Sequence[Any]):
    """``rows[q][code]``: the successors of state ``q`` on letter ``code``, evaluated on demand.

    Behaves like :attr:`BuchiAutomaton.succ_table` for lookups without building it; iterating a row
    walks all ``2**len(aps)`` letters, so consumers should only index.
    """

    def __init__(self, aut: BuchiAutomaton) -> None:
        self._aut = aut
        self._rows = [_SuccessorRow(aut, q) for q in range(aut.n_states)]

    def __len__(self) -> int:
        return self._aut.n_states

    def __getitem__(self, q: Any) -> Any:
        return self._rows[q]


class _SuccessorRow(Sequence[tuple[int, ...]]):
    def __init__(self, aut: BuchiAutomaton, q: int) -> None:
        self._aut = aut
        self._q = q

    def __len__(self) -> int:
        return self._aut.n_letters

    def __getitem__(self, code: Any) -> Any:
        if not _is_int(code):
            raise TypeError(f"a successor row is indexed by a letter code, got {code!r}")
        return self._aut.successors(self._q, code)


def reachable_states(aut: BuchiAutomaton) -> frozenset[int]:
    """The states reachable from the initial state (edges with unsatisfiable guards ignored).

    Examples
    --------
    >>> from ltlrl.ltl.formula import TRUE, FALSE
    >>> sorted(reachable_states(BuchiAutomaton((), 3, 0, set(), [(0, TRUE, 1), (1, FALSE, 2)])))
    [0, 1]
    """
    return frozenset(_reach(aut.graph(), [aut.initial]))


def _reach(graph: Sequence[Sequence[int]], seeds: Iterable[int]) -> set[int]:
    seen = set(seeds)
    stack = list(seen)
    while stack:
        q = stack.pop()
        for d in graph[q]:
            if d not in seen:
                seen.add(d)
                stack.append(d)
    return seen


def _reverse(graph: Sequence[Sequence[int]]) -> list[list[int]]:
    rev: list[list[int]] = [[] for _ in graph]
    for q, ds in enumerate(graph):
        for d in ds:
            rev[d].append(q)
    return rev


def _nontrivial(graph: Sequence[Sequence[int]], comp: Sequence[int]) -> set[int]:
    """Components containing at least one edge (size > 1, or a self-loop)."""
    out = set()
    for q, ds in enumerate(graph):
        for d in ds:
            if comp[d] == comp[q]:
                out.add(comp[q])
                break
    return out


def _accepting_components(graph: Sequence[Sequence[int]], comp: Sequence[int],
                          accepting: Iterable[int]) -> set[int]:
    nt = _nontrivial(graph, comp)
    return {comp[q] for q in accepting if comp[q] in nt}


def _bfs(graph: Sequence[Sequence[int]], start: int) -> tuple[dict[int, int], dict[int, int]]:
    dist = {start: 0}
    parent: dict[int, int] = {}
    queue = deque([start])
    while queue:
        q = queue.popleft()
        for d in graph[q]:
            if d not in dist:
                dist[d] = dist[q] + 1
                parent[d] = q
                queue.append(d)
    return dist, parent


def _path(parent: Mapping[int, int], q: int) -> list[int]:
    out = [q]
    while out[-1] in parent:
        out.append(parent[out[-1]])
    return out[::-1]


def _shortest_cycle(graph: Sequence[Sequence[int]], q: int, comp: Sequence[int]) -> list[int]:
    """States ``[q, ..., q]`` of a shortest cycle through ``q`` (q must be in a non-trivial SCC)."""
    c = comp[q]
    parent: dict[int, int] = {}
    seen = {q}
    queue = deque([q])
    while queue:
        x = queue.popleft()
        for d in graph[x]:
            if d == q:
                path = [x]
                while path[-1] != q:
                    path.append(parent[path[-1]])
                return [q, *path[::-1][1:], q]
            if d not in seen and comp[d] == c:
                seen.add(d)
                parent[d] = x
                queue.append(d)
    raise AssertionError(f"state {q} is on no cycle")  # pragma: no cover
