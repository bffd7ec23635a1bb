"""Language-preserving reductions of state-based Büchi automata with BDD guards (trim, simulation, merges
checked against the complement).

Direct simulation is computed symbolically, with signatures over the guards and one class variable per
state (as Spot does), so its cost does not depend on the number of letters.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Hashable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ltlrl._graphs import scc_ids
from ltlrl.automata._bdd import GuardAlgebra

__all__ = ["Ba", "deterministic", "deterministic_choice", "included_in_deterministic",
           "intersection_nonempty", "merge_checked", "reduce_ba", "reverse_simulation", "sccs",
           "thin_acceptance", "trim"]

#: Above this many states only simulation-*equivalent* states are merged (the full preorder costs n²);
#: deterministic automata need no more than that anyway.
PREORDER_LIMIT = 256


@dataclass(frozen=True, slots=True)
class Ba:
    """A state-based Büchi automaton: ``succ[q]`` maps a destination to the guard (BDD) leading there.

    Guards are never ``false`` (constructions drop such entries).
    """

    n: int
    initial: int
    acc: tuple[bool, ...]
    succ: tuple[dict[int, Any], ...]
    #: whether the automaton is deterministic, once computed (:func:`deterministic`)
    det: bool | None = field(default=None, compare=False)


def sccs(n: int, adj: Sequence[Sequence[int]]) -> list[int]:
    """Strongly connected component id of every state (Tarjan, iterative)."""
    assert len(adj) == n
    return scc_ids(adj)


def _renumber(ba: Ba, keep: Sequence[int], g: GuardAlgebra) -> Ba:
    """Restrict to the states ``keep`` (initial first), numbered in breadth-first order.

    Successors are visited by their smallest letter code, then by number.
    """
    allowed = set(keep)
    order = [ba.initial]
    pos = {ba.initial: 0}
    empty = g.false
    i = 0
    while i < len(order):
        q = order[i]
        i += 1
        out = ba.succ[q]
        for _, dst in sorted([(g.min_letter(m), d) for d, m in out.items()]):
            if dst in allowed and dst not in pos and out[dst] != empty:
                pos[dst] = len(order)
                order.append(dst)
    succ = tuple({pos[d]: m for d in sorted(out) if d in pos and (m := out[d]) != empty}
                 for out in (ba.succ[q] for q in order))
    return Ba(len(order), 0, tuple(ba.acc[q] for q in order), succ)


def trim(ba: Ba, g: GuardAlgebra) -> Ba:
    """Keep the states reachable from the initial state that can reach an accepting cycle.

    When the language is empty the result is the initial state alone, non-accepting, without edges.
    """
    adj = [[d for d, m in ba.succ[q].items() if m != g.false] for q in range(ba.n)]
    comp = sccs(ba.n, adj)
    size: dict[int, int] = {}
    for c in comp:
        size[c] = size.get(c, 0) + 1
    good_comp = set()
    for q in range(ba.n):
        if ba.acc[q] and (size[comp[q]] > 1 or q in adj[q]):
            good_comp.add(comp[q])
    pred: list[list[int]] = [[] for _ in range(ba.n)]
    for q in range(ba.n):
        for d in adj[q]:
            pred[d].append(q)
    useful = [comp[q] in good_comp for q in range(ba.n)]
    work = [q for q in range(ba.n) if useful[q]]
    while work:
        q = work.pop()
        for p in pred[q]:
            if not useful[p]:
                useful[p] = True
                work.append(p)
    if not useful[ba.initial]:
        return Ba(1, 0, (False,), ({},))
    return _renumber(ba, [q for q in range(ba.n) if useful[q]], g)


def _cyclic(ba: Ba, comp: Sequence[int]) -> list[bool]:
    """Whether each state lies on a cycle."""
    size: dict[int, int] = {}
    for c in comp:
        size[c] = size.get(c, 0) + 1
    return [size[comp[q]] > 1 or bool(ba.succ[q].get(q)) for q in range(ba.n)]


def normalize_acceptance(ba: Ba) -> Ba:
    """Make every state of an SCC accepting when every cycle of that SCC already visits an accepting state.

    States on no cycle keep their flag (it never matters); SCCs without accepting states stay as they are.
    """
    adj = [list(ba.succ[q]) for q in range(ba.n)]
    comp = sccs(ba.n, adj)
    members: dict[int, list[int]] = {}
    for q, c in enumerate(comp):
        members.setdefault(c, []).append(q)
    acc = list(ba.acc)
    for states in members.values():
        if all(acc[q] for q in states) or not any(acc[q] for q in states):
            continue
        rest = [q for q in states if not acc[q]]
        rest_set = set(rest)
        sub = {q: [d for d in adj[q] if d in rest_set] for q in rest}
        local = {q: i for i, q in enumerate(rest)}
        sub_comp = sccs(len(rest), [[local[d] for d in sub[q]] for q in rest])
        acyclic = len(set(sub_comp)) == len(rest) and not any(q in sub[q] for q in rest)
        if acyclic:
            for q in states:
                acc[q] = True
    return Ba(ba.n, ba.initial, tuple(acc), ba.succ)


def thin_acceptance(ba: Ba) -> Ba | None:
    """``ba`` with the accepting flag dropped from every accepting state whose cycles all visit another
    accepting state (checked one state after the other, against the flags dropped so far); ``None`` when
    no flag can go.

    Language-preserving: a run that visits such a state ``q`` infinitely often but every other accepting
    state only finitely often would, from some point on, go round cycles through ``q`` that avoid the other
    accepting states, and there are none. A flag that is not needed only restricts simulation (an accepting
    state is simulated by accepting states only): in ``hkrss-30`` the state waiting for ``X !p1`` is
    accepting, but only because its single successor is; without the flag the state of the until chain,
    which also accepts ``!p1``, simulates it, and the edge to it goes as a little brother (6 states -> 5).
    """
    comp = sccs(ba.n, _graph(ba))
    acc = list(ba.acc)
    changed = False
    for q in range(ba.n - 1, -1, -1):  # the states far from the initial one first
        if not acc[q]:
            continue
        c = comp[q]
        seen = {q}
        stack = [q]
        cycle = False
        while stack and not cycle:
            x = stack.pop()
            for d in ba.succ[x]:
                if d == q:
                    cycle = True
                    break
                if comp[d] == c and not acc[d] and d not in seen:
                    seen.add(d)
                    stack.append(d)
        if not cycle:
            acc[q] = False
            changed = True
    return Ba(ba.n, ba.initial, tuple(acc), ba.succ) if changed else None


def _graph(ba: Ba) -> list[list[int]]:
    return [list(out) for out in ba.succ]


def direct_simulation(ba: Ba, g: GuardAlgebra, *, preorder: bool = True) -> list[int]:
    """The largest direct simulation: ``sim[q]`` is the bitmask of states that simulate ``q``.

    ``q'`` simulates ``q`` when ``q'`` is accepting whenever ``q`` is and every edge ``q -m-> d`` is matched,
    letter by letter, by edges ``q' -m'-> d'`` with ``d'`` simulating ``d``. States on no cycle count as
    non-accepting (their flag never matters), which keeps the relation a preorder.

    Symbolically (signatures, as in Spot): with one variable ``y_e`` per state and
    ``Y(d) = ∧ {y_e : e simulates d}``, the signature of ``q`` is ``A(q) ∧ ∨ m ∧ Y(d)`` over its edges, where
    ``A(q)`` is ``true`` for accepting and ``¬acc`` for other states; ``q'`` simulates ``q`` iff ``sig(q)``
    implies ``sig(q')``, refined until stable. With ``preorder=False`` only the equivalence classes of equal
    signatures are computed (linear in the states per round; used for large automata).
    """
    n = ba.n
    comp = sccs(n, _graph(ba))
    cyclic = _cyclic(ba, comp)
    acc_eff = [ba.acc[q] and cyclic[q] for q in range(n)]
    everyone = (1 << n) - 1
    acc_mask = sum(1 << q for q in range(n) if acc_eff[q])
    sim = [(acc_mask if acc_eff[q] else everyone) | 1 << q for q in range(n)]
    ys = [g.aux(f"y{q}") for q in range(n)]
    not_acc = ~g.aux("acc")
    if not preorder:
        return _equivalence(ba, g, acc_eff, ys, not_acc)
    return _refine(g, ba.succ, sim, ys, [g.true if acc_eff[q] else not_acc for q in range(n)])


def reverse_simulation(ba: Ba, g: GuardAlgebra) -> list[int]:
    """The largest reverse (backward) direct simulation: ``sim[q]`` is the bitmask of states that
    co-simulate ``q``.

    ``q'`` co-simulates ``q`` when ``q'`` is initial if ``q`` is, accepting if ``q`` is (states on no cycle
    count as non-accepting), and every edge ``p -m-> q`` is matched, letter by letter, by edges
    ``p' -m'-> q'`` with ``p'`` co-simulating ``p``. Merging states that co-simulate each other keeps the
    language (Somenzi & Bloem 2000); it is :func:`direct_simulation` on the reversed automaton, with the
    initial state marked.
    """
    n = ba.n
    comp = sccs(n, _graph(ba))
    cyclic = _cyclic(ba, comp)
    acc_eff = [ba.acc[q] and cyclic[q] for q in range(n)]
    pred: list[dict[int, Any]] = [{} for _ in range(n)]
    for q in range(n):
        for d, m in ba.succ[q].items():
            pred[d][q] = m
    everyone = (1 << n) - 1
    acc_mask = sum(1 << q for q in range(n) if acc_eff[q])
    init = 1 << ba.initial
    sim = [((acc_mask if acc_eff[q] else everyone) & (init if q == ba.initial else everyone)) | 1 << q
           for q in range(n)]
    ys = [g.aux(f"y{q}") for q in range(n)]
    not_acc = ~g.aux("acc")
    not_init = ~g.aux("init")
    marks = [(g.true if acc_eff[q] else not_acc) & (g.true if q == ba.initial else not_init)
             for q in range(n)]
    return _refine(g, pred, sim, ys, marks)


def _refine(g: GuardAlgebra, edges: Sequence[Mapping[int, Any]], sim: list[int], ys: Sequence[Any],
            marks: Sequence[Any]) -> list[int]:
    """Refine the candidate relation ``sim`` (bitmasks) until stable: ``q'`` stays in ``sim[q]`` while the
    signature of ``q`` implies that of ``q'``, the signature being ``marks[q] ∧ ∨ m ∧ Y(d)`` over the edges
    ``d -> m`` of ``edges[q]`` (successors for :func:`direct_simulation`, predecessors for
    :func:`reverse_simulation`) and ``Y(d)`` the conjunction of the ``ys`` of the states ``sim[d]`` holds."""
    n = len(edges)
    empty = g.false
    while True:
        cube: list[Any] = []
        for d in range(n):
            y = g.true
            x = sim[d]
            while x:
                low = x & -x
                y = y & ys[low.bit_length() - 1]
                x ^= low
            cube.append(y)
        sig = []
        for q in range(n):
            u = empty
            for d, m in edges[q].items():
                u = u | (m & cube[d])
            sig.append(u & marks[q])
        new = []
        for q in range(n):
            s = 1 << q
            x = sim[q] & ~s
            sq = sig[q]
            while x:
                low = x & -x
                x ^= low
                q2 = low.bit_length() - 1
                if (sq & ~sig[q2]) == empty:
                    s |= low
            new.append(s)
        if new == sim:
            return sim
        sim = new


def _equivalence(ba: Ba, g: GuardAlgebra, acc_eff: Sequence[bool], ys: Sequence[Any],
                 not_acc: Any) -> list[int]:
    """Simulation *equivalence* by signature refinement, as bitmasks of each state's class.

    A class is named by its lowest member's variable; a round recomputes the signatures of the states
    whose successors changed class name only, and regroups only the classes holding such states, so a long
    chain (``X X ... X a``) costs a small amount per round instead of a full pass.
    """
    n = ba.n
    empty = g.false
    rep = [0] * n
    members: dict[int, list[int]] = {}
    for flag in (True, False):
        group = [q for q in range(n) if acc_eff[q] == flag]
        if group:
            for q in group:
                rep[q] = group[0]
            members[group[0]] = group
    preds: list[set[int]] = [set() for _ in range(n)]
    for q in range(n):
        for d in ba.succ[q]:
            preds[d].add(q)
    sig: list[Any] = [empty] * n
    dirty = set(range(n))
    while dirty:
        for q in dirty:
            u = empty
            for d, m in ba.succ[q].items():
                u = u | (m & ys[rep[d]])
            sig[q] = u if acc_eff[q] else u & not_acc
        changed: list[int] = []
        for r in sorted({rep[q] for q in dirty}):
            split: dict[Any, list[int]] = {}
            for q in members[r]:
                split.setdefault(sig[q], []).append(q)
            if len(split) == 1:
                continue
            del members[r]
            for part in split.values():
                members[part[0]] = part
                for q in part:
                    if rep[q] != part[0]:
                        rep[q] = part[0]
                        changed.append(q)
        if len(members) == n:  # every class is a single state: nothing left to split
            break
        dirty = {p for q in changed for p in preds[q]}
    out = [0] * n
    for part in members.values():
        mask = sum(1 << q for q in part)
        for q in part:
            out[q] = mask
    return out


def _quotient(ba: Ba, sim: Sequence[int], g: GuardAlgebra) -> Ba | None:
    """Merge states that simulate each other; ``None`` when no two states do."""
    rep = list(range(ba.n))
    merged = False
    for q in range(ba.n):
        x = sim[q] & ((1 << q) - 1)  # the lower-numbered states simulating q, in increasing order
        while x:
            low = x & -x
            x ^= low
            q2 = low.bit_length() - 1
            if rep[q2] == q2 and sim[q2] >> q & 1:
                rep[q] = q2
                merged = True
                break
    if not merged:
        return None
    cyclic = _cyclic(ba, sccs(ba.n, _graph(ba)))
    return _collapse(ba, rep, [ba.acc[q] and cyclic[q] for q in range(ba.n)], g)


def _collapse(ba: Ba, rep: Sequence[int], acc_of: Sequence[bool], g: GuardAlgebra) -> Ba:
    """``ba`` with every state ``q`` merged into ``rep[q]`` (guards joined); a class accepts when one of its
    states has ``acc_of`` set."""
    succ: list[dict[int, Any]] = [{} for _ in range(ba.n)]
    for q in range(ba.n):
        out = succ[rep[q]]
        for d, m in ba.succ[q].items():
            got = out.get(rep[d])
            out[rep[d]] = m if got is None else got | m
    acc = [False] * ba.n
    for q in range(ba.n):
        acc[rep[q]] = acc[rep[q]] or acc_of[q]
    return _renumber(Ba(ba.n, rep[ba.initial], tuple(acc), tuple(succ)), sorted(set(rep)), g)


def _explore(start: tuple[int, int], successors: Callable[[tuple[int, int]], Iterable[tuple[int, int]]]
             ) -> tuple[list[tuple[int, int]], list[list[int]]]:
    """The pairs reachable from ``start``, numbered breadth-first, and their successor lists (by number)."""
    nodes = {start: 0}
    order = [start]
    adj: list[list[int]] = []
    i = 0
    while i < len(order):
        out = []
        for y in successors(order[i]):
            j = nodes.get(y)
            if j is None:
                j = nodes[y] = len(order)
                order.append(y)
            out.append(j)
        adj.append(out)
        i += 1
    return order, adj


def intersection_nonempty(a: Ba, b: Ba, g: GuardAlgebra) -> bool:
    """Whether some word is accepted by both ``a`` and ``b``: a reachable cycle of their product visits an
    accepting state of each (:func:`_marked_cycle`)."""
    empty = g.false

    def successors(x: tuple[int, int]) -> Iterator[tuple[int, int]]:
        for d, m in a.succ[x[0]].items():
            for dw, mw in b.succ[x[1]].items():
                if (m & mw) != empty:
                    yield d, dw

    def marks(x: tuple[int, int]) -> int:
        return (1 if a.acc[x[0]] else 0) | (2 if b.acc[x[1]] else 0)

    return _marked_cycle((a.initial, b.initial), successors, marks)


def merge_checked(ba: Ba, neg: Ba, g: GuardAlgebra) -> Ba:
    """Merge states of ``ba`` greedily wherever the merge keeps the language, checked against ``neg``, an
    automaton of the complement language.

    Merging two states (joining their edges; the class accepts when either state does) can only add
    accepting runs, so the result accepts at least ``L(ba)``; it accepts no more exactly when its product
    with ``neg`` is empty. This finds merges no simulation relation sees (states whose languages agree only
    in the context they are reached in). A pair whose merge failed is not tried again: every later quotient
    is coarser, so its language is larger still.

    The guards are intersected once: the product of a quotient with ``neg`` is the image of the product of
    ``ba`` with ``neg`` (a joined guard meets a guard of ``neg`` iff one of its parts does), so each check
    is a graph search over integer pairs without BDD work (:func:`_quotient_meets`). The caller keeps ``ba``
    and ``neg`` small (each check still visits up to ``ba.n * neg.n`` pairs).
    """
    base = _pair_graph(ba, neg, g)
    rep = list(range(ba.n))
    for p in range(ba.n):
        for q in range(p + 1, ba.n):
            rp, rq = rep[p], rep[q]
            if rp == rq:
                continue
            cand = [rp if r == rq else r for r in rep]
            if not _quotient_meets(ba, neg, base, cand):
                rep = cand
    if len(set(rep)) == ba.n:
        return ba
    return reduce_ba(_collapse(ba, rep, ba.acc, g), g)


def _pair_graph(ba: Ba, neg: Ba, g: GuardAlgebra) -> list[list[int]]:
    """``out[s * neg.n + w]``: the pairs ``d * neg.n + w'`` with edges ``s -> d`` of ``ba`` and ``w -> w'`` of
    ``neg`` on a common letter (every pair, reachable or not)."""
    empty = g.false
    m = neg.n
    return [[d * m + dw for d, gd in ba.succ[s].items() for dw, gw in neg.succ[w].items()
             if (gd & gw) != empty]
            for s in range(ba.n) for w in range(m)]


def _quotient_meets(ba: Ba, neg: Ba, base: Sequence[Sequence[int]], rep: Sequence[int]) -> bool:
    """Whether the quotient of ``ba`` by ``rep`` (a class accepts when a member does) and ``neg`` accept a
    common word, from ``base``, the pair graph of ``ba`` and ``neg`` (:func:`merge_checked`); pairs are
    the integers ``class * neg.n + state``."""
    m = neg.n
    members: dict[int, list[int]] = {}
    acc_class: set[int] = set()
    for s, r in enumerate(rep):
        members.setdefault(r, []).append(s)
        if ba.acc[s]:
            acc_class.add(r)

    def successors(x: int) -> set[int]:
        c, w = divmod(x, m)
        out: set[int] = set()
        for s in members[c]:
            for y in base[s * m + w]:
                d, dw = divmod(y, m)
                out.add(rep[d] * m + dw)
        return out

    def marks(x: int) -> int:
        c, w = divmod(x, m)
        return (1 if c in acc_class else 0) | (2 if neg.acc[w] else 0)

    return _marked_cycle(rep[ba.initial] * m + neg.initial, successors, marks)


def _marked_cycle(start: Hashable, successors: Callable[[Any], Iterable[Any]], marks: Callable[[Any], int]
                  ) -> bool:
    """Whether a cycle reachable from ``start`` visits nodes whose ``marks`` (bits 1 and 2) make 3 together.

    On the fly (Couvreur's SCC-based emptiness check, iterative): the search stops at the first such
    cycle, which is where most candidate merges of :func:`merge_checked` fail.
    """
    number = {start: 0}  # DFS number while the node's SCC is open, -1 once it is closed
    roots = [(0, marks(start))]  # (DFS number of an open SCC's root, marks seen on its cycles)
    open_nodes = [start]
    stack = [(start, iter(successors(start)))]
    while stack:
        x, todo = stack[-1]
        for y in todo:
            k = number.get(y)
            if k is None:
                number[y] = len(number)
                roots.append((number[y], marks(y)))
                open_nodes.append(y)
                stack.append((y, iter(successors(y))))
                break
            if k >= 0:  # a cycle: every open SCC above y's joins y's
                seen = 0
                while roots[-1][0] > k:
                    seen |= roots.pop()[1]
                root, got = roots.pop()
                roots.append((root, got | seen))
                if got | seen == 3:
                    return True
        else:
            stack.pop()
            if roots[-1][0] == number[x]:  # x roots a finished SCC: close it
                roots.pop()
                while True:
                    y = open_nodes.pop()
                    number[y] = -1
                    if y == x:
                        break
    return False


def included_in_deterministic(a: Ba, d: Ba, g: GuardAlgebra) -> bool:
    """Whether ``L(a) ⊆ L(d)`` for a deterministic ``d`` (not necessarily complete).

    ``d``'s complement is co-Büchi: a word is rejected exactly when ``d``'s one run leaves its edges (a
    rejecting sink then reads everything) or visits accepting states finitely often. So ``a`` accepts a
    word ``d`` rejects iff the product of ``a`` with ``d`` completed by the sink has a reachable cycle
    through an accepting state of ``a`` on which ``d`` is never accepting: a non-trivial SCC of the
    product restricted to the pairs where ``d`` is not accepting holding such a state. No complement
    automaton is built.
    """
    sink = d.n
    empty = g.false

    def successors(x: tuple[int, int]) -> Iterator[tuple[int, int]]:
        q, w = x
        for q2, m in a.succ[q].items():
            if w == sink:
                yield q2, sink
                continue
            rest = m
            for w2, mw in d.succ[w].items():
                if (m & mw) != empty:
                    yield q2, w2
                    rest = rest & ~mw
            if rest != empty:
                yield q2, sink

    order, adj = _explore((a.initial, d.initial), successors)
    keep = [w == sink or not d.acc[w] for _, w in order]
    sub = [[j for j in adj[x] if keep[j]] if keep[x] else [] for x in range(len(order))]
    comp = sccs(len(order), sub)
    size: dict[int, int] = {}
    for c in comp:
        size[c] = size.get(c, 0) + 1
    return not any(keep[x] and a.acc[q] and (size[comp[x]] > 1 or x in sub[x])
                   for x, (q, _) in enumerate(order))


def _letter_regions(out: Mapping[int, Any], g: GuardAlgebra) -> list[tuple[Any, tuple[int, ...]]]:
    """The letters of a state's edges split by which successors they lead to: ``(guard, successors)``
    pairs with disjoint non-empty guards (BDD cells, never single letters)."""
    empty = g.false
    regions: list[tuple[Any, tuple[int, ...]]] = []
    for d, m in out.items():
        split = []
        rest = m
        for r, dsts in regions:
            both = r & m
            if both != empty:
                split.append((both, (*dsts, d)))
            other = r & ~m
            if other != empty:
                split.append((other, dsts))
            rest = rest & ~r
        if rest != empty:
            split.append((rest, (d,)))
        regions = split
    return regions


def deterministic_choice(ba: Ba, g: GuardAlgebra, *, limit: int) -> Ba | None:
    """The smallest deterministic automaton with the language of ``ba`` that keeps, wherever a state has
    several successors on some letters, only one of them; None when no choice keeps the language, or when
    there are more than ``limit`` ways to choose.

    Each choice gives a sub-automaton, which accepts at most ``L(ba)``; it is kept (reduced by
    :func:`reduce_ba`) only when it accepts at least ``L(ba)`` too, decided exactly by
    :func:`included_in_deterministic`. This is how a successor whose language another successor on the
    same letters contains is dropped although no direct simulation relates them (hkrss-30: an accepting
    state that waits for one letter, ``!p1``, beside a non-accepting one that accepts that letter and
    more). Delayed simulation would relate them, but pruning edges by it is unsound in general (Clemente &
    Mayr 2013); the check makes the pruning exact.
    """
    regions = [_letter_regions(out, g) for out in ba.succ]
    where = [(q, k) for q in range(ba.n) for k, (_, dsts) in enumerate(regions[q]) if len(dsts) > 1]
    if not where:
        return None
    ways = 1
    for q, k in where:
        ways *= len(regions[q][k][1])
    if ways > limit:
        return None
    best: Ba | None = None
    for choice in itertools.product(*(regions[q][k][1] for q, k in where)):
        pick = dict(zip(where, choice, strict=True))
        succ: list[dict[int, Any]] = []
        for q in range(ba.n):
            out: dict[int, Any] = {}
            for k, (r, dsts) in enumerate(regions[q]):
                d = pick.get((q, k), dsts[0])
                got = out.get(d)
                out[d] = r if got is None else got | r
            succ.append(out)
        cand = Ba(ba.n, ba.initial, ba.acc, tuple(succ))  # deterministic by construction
        if not included_in_deterministic(ba, cand, g):  # most choices fail here, before any reduction
            continue
        small = reduce_ba(cand, g)
        if (best is None or small.n < best.n) and deterministic(small, g):
            best = small
    return best


def _little_brothers(ba: Ba, sim: Sequence[int], g: GuardAlgebra) -> Ba | None:
    """Drop the letters of an edge to a successor that another successor on them strictly simulates."""
    new_succ = []
    changed = False
    empty = g.false
    for q in range(ba.n):
        out = ba.succ[q]
        new = dict(out)
        for d, m in out.items():
            better = empty
            for d2, m2 in out.items():
                if d2 != d and sim[d] >> d2 & 1 and not sim[d2] >> d & 1:
                    better = better | m2
            if better != empty and (m & better) != empty:
                new[d] = m & ~better
                changed = True
        new_succ.append({d: m for d, m in new.items() if m != empty})
    if not changed:
        return None
    return Ba(ba.n, ba.initial, ba.acc, tuple(new_succ))


def deterministic(ba: Ba, g: GuardAlgebra) -> bool:
    """At most one successor per state and letter (remembered on ``ba``)."""
    if ba.det is not None:
        return ba.det
    got = True
    empty = g.false
    for out in ba.succ:
        seen = empty
        for m in out.values():
            if (seen & m) != empty:
                got = False
                break
            seen = seen | m
        if not got:
            break
    object.__setattr__(ba, "det", got)
    return got


def reduce_ba(ba: Ba, g: GuardAlgebra, *, backward: bool = False) -> Ba:
    """Trim, normalize SCC acceptance, then merge simulation-equivalent states and drop little brothers.

    With ``backward``, a small nondeterministic automaton is also quotiented by reverse simulation
    (:func:`reverse_simulation`) whenever direct simulation finds nothing more. When nothing else applies,
    the accepting flags a nondeterministic automaton does not need are dropped (:func:`thin_acceptance`),
    kept only when simulation then finds a merge or a little brother.
    """
    ba = normalize_acceptance(trim(ba, g))
    for _ in range(4 * ba.n + 4):
        # on a deterministic automaton mutual simulation is bisimulation and there are no little brothers
        preorder = ba.n <= PREORDER_LIMIT and not deterministic(ba, g)
        sim = direct_simulation(ba, g, preorder=preorder)
        smaller = _quotient(ba, sim, g)
        if smaller is None:
            smaller = _little_brothers(ba, sim, g) if preorder else None
        if smaller is None and preorder and backward:  # merge backward-equivalent states
            smaller = _quotient(ba, reverse_simulation(ba, g), g)
        if smaller is None and preorder:  # without the accepting flags it does not need, simulate again
            thin = thin_acceptance(ba)
            if thin is not None:
                sim = direct_simulation(thin, g)
                smaller = _quotient(thin, sim, g) or _little_brothers(thin, sim, g)
        if smaller is None:
            break
        ba = normalize_acceptance(trim(smaller, g))
    return ba
