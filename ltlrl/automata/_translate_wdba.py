"""Weak deterministic Büchi automata for obligation formulas: powerset construction, checked equivalence.

Guards are BDDs; the subset construction splits the letters of a subset only by its own guards.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ltlrl.automata._bdd import GuardAlgebra
from ltlrl.automata._reduce import Ba, intersection_nonempty, sccs

#: The subset construction gives up when a subset's letters split into more cells than this.
MAX_CELLS = 4096

__all__ = ["minimize_wdba", "try_wdba", "wdba_candidate", "wdba_equivalent"]


def _powerset(
    ba: Ba, g: GuardAlgebra, limit: int
) -> tuple[list[frozenset[int]], list[dict[int, Any]]] | None:
    """The reachable subset automaton (per subset: successor subset index -> guard); None past limit."""
    start = frozenset((ba.initial,))
    index = {start: 0}
    subsets = [start]
    succ: list[dict[int, Any]] = []
    empty = g.false
    i = 0
    while i < len(subsets):
        cur = subsets[i]
        i += 1
        by_dst: dict[int, Any] = {}
        for q in sorted(cur):
            for d, m in ba.succ[q].items():
                got = by_dst.get(d)
                by_dst[d] = m if got is None else got | m
        cells: list[tuple[Any, frozenset[int]]] = [(g.true, frozenset())]
        for d in sorted(by_dst):
            m = by_dst[d]
            split = []
            for c, ds in cells:
                inside = c & m
                if inside != empty:
                    split.append((inside, ds | {d}))
                outside = c & ~m
                if outside != empty:
                    split.append((outside, ds))
            cells = split
            if len(cells) > MAX_CELLS:
                return None
        out: dict[int, Any] = {}
        for c, nxt in cells:
            if not nxt:
                continue
            j = index.get(nxt)
            if j is None:
                if len(subsets) >= limit:
                    return None
                j = index[nxt] = len(subsets)
                subsets.append(nxt)
            got = out.get(j)
            out[j] = c if got is None else got | c
        succ.append(out)
    return subsets, succ


def _cycle_word(succ: Sequence[dict[int, Any]], comp: Sequence[int], s: int, g: GuardAlgebra,
                n_aps: int) -> list[Any] | None:
    """One letter (as a minterm guard) per step along a shortest cycle from ``s`` back to ``s`` in its SCC."""
    parent: dict[int, tuple[int, Any]] = {}
    frontier = [s]
    seen = {s}
    while frontier:
        nxt = []
        for q in frontier:
            for d, m in succ[q].items():
                if comp[d] != comp[s]:
                    continue
                letter = g.minterm(g.min_letter(m), n_aps)
                if d == s:
                    path = [letter]
                    while q != s:
                        q, mm = parent[q]
                        path.append(mm)
                    return path[::-1]
                if d not in seen:
                    seen.add(d)
                    parent[d] = (q, letter)
                    nxt.append(d)
        frontier = nxt
    return None


def _ba_accepts_cycle_from(ba: Ba, starts: frozenset[int], cycle: Sequence[Any], g: GuardAlgebra) -> bool:
    """Whether ``ba`` started in any of ``starts`` accepts the word ``cycle^ω`` (letters as minterms)."""
    k = len(cycle)
    nodes: dict[tuple[int, int], int] = {}
    order: list[tuple[int, int]] = []
    stack = [(q, 0) for q in starts]
    for x in stack:
        nodes[x] = len(order)
        order.append(x)
    while stack:
        q, i = stack.pop()
        for d, m in ba.succ[q].items():
            if (m & cycle[i]) != g.false:
                y = (d, (i + 1) % k)
                if y not in nodes:
                    nodes[y] = len(order)
                    order.append(y)
                    stack.append(y)
    adj = [[nodes[(d, (i + 1) % k)] for d, m in ba.succ[q].items() if (m & cycle[i]) != g.false]
           for q, i in order]
    comp = sccs(len(order), adj)
    size: dict[int, int] = {}
    for c in comp:
        size[c] = size.get(c, 0) + 1
    return any(
        ba.acc[q] and (size[comp[x]] > 1 or x in adj[x]) for x, (q, _) in enumerate(order)
    )


def wdba_candidate(ba: Ba, g: GuardAlgebra, n_aps: int, *, limit: int = 64) -> Ba | None:
    """The subset construction of ``ba`` made weak by deciding each SCC with one of its cycles, or None.

    Dax, Eisinger & Klaedtke 2007: the result accepts exactly the language of ``ba`` when that language is
    an obligation (for example when the formula is a syntactic obligation); otherwise it must be checked
    with :func:`wdba_equivalent`. None when the subset construction passes ``limit`` states.
    """
    built = _powerset(ba, g, limit)
    if built is None:
        return None
    subsets, succ = built
    n = len(subsets)
    comp = sccs(n, [list(out) for out in succ])
    members: dict[int, list[int]] = {}
    for s, c in enumerate(comp):
        members.setdefault(c, []).append(s)
    acc = [False] * n
    for states in members.values():
        s = states[0]
        cycle = _cycle_word(succ, comp, s, g, n_aps)
        if cycle is None:
            continue
        verdict = _ba_accepts_cycle_from(ba, subsets[s], cycle, g)
        for t in states:
            acc[t] = verdict
    return Ba(n, 0, tuple(acc), tuple(succ))


def wdba_equivalent(ba: Ba, neg: Ba, w: Ba, g: GuardAlgebra) -> bool:
    """Whether the weak deterministic ``w`` accepts the language of ``ba``.

    ``neg`` is an automaton of the complement: the product of ``w`` with ``neg`` must be empty, and so must
    the product of ``ba`` with the complement of ``w``.
    """
    if intersection_nonempty(neg, w, g):
        return False
    # complement: complete with a rejecting sink, flip acceptance (valid: acceptance is uniform per SCC)
    n = w.n
    sink = n
    comp_succ = [dict(out) for out in w.succ] + [{sink: g.true}]
    for q in range(n):
        covered = g.false
        for m in comp_succ[q].values():
            covered = covered | m
        if covered != g.true:
            comp_succ[q][sink] = ~covered
    comp_acc = [not x for x in w.acc] + [True]
    return not intersection_nonempty(ba, Ba(n + 1, w.initial, tuple(comp_acc), tuple(comp_succ)), g)


def try_wdba(ba: Ba, neg: Ba, g: GuardAlgebra, n_aps: int, *, limit: int = 64) -> Ba | None:
    """A weak deterministic automaton equivalent to ``ba``, or None (:func:`wdba_candidate`, then the check
    :func:`wdba_equivalent` against ``neg``, an automaton of the negated formula)."""
    w = wdba_candidate(ba, g, n_aps, limit=limit)
    if w is None or not wdba_equivalent(ba, neg, w, g):
        return None
    return w


def minimize_wdba(w: Ba, g: GuardAlgebra) -> Ba:
    """Minimize a weak deterministic Büchi automaton (Dax, Eisinger & Klaedtke 2007).

    States on no cycle get the acceptance their successors suggest (the coloring of Dax et al.: an SCC's
    color is the least color of its successor SCCs, adjusted to the SCC's own acceptance parity), then
    states are merged by Moore partition refinement, as for a DFA.
    """
    n = w.n
    comp = sccs(n, [list(out) for out in w.succ])
    members: dict[int, list[int]] = {}
    for q, c in enumerate(comp):
        members.setdefault(c, []).append(q)
    top = 2 * n + 2
    color: dict[int, int] = {}
    acc = list(w.acc)
    for c in sorted(members):  # Tarjan numbers sink SCCs first
        states = members[c]
        succ_colors = [color[comp[d]] for q in states for d in w.succ[q] if comp[d] != c]
        m = min(succ_colors, default=top)
        cyclic = len(states) > 1 or states[0] in w.succ[states[0]]
        if not cyclic:
            color[c] = m
        elif w.acc[states[0]]:
            color[c] = m if m % 2 == 0 else m - 1
        else:
            color[c] = m if m % 2 == 1 else m - 1
        for q in states:
            acc[q] = color[c] % 2 == 0
    block = [int(a) for a in acc]
    while True:
        sig: dict[tuple[int, Any], int] = {}
        ys = [g.aux(f"y{b}") for b in range(max(block) + 1)]
        new_block = []
        for q in range(n):
            u = g.false
            for d, m in w.succ[q].items():
                u = u | (m & ys[block[d]])
            new_block.append(sig.setdefault((block[q], u), len(sig)))
        stable = len(set(new_block)) == len(set(block))
        block = new_block  # ids 0..k-1
        if stable:
            break
    n_blocks = len(set(block))
    # renumber blocks with the initial state first
    succ: list[dict[int, Any]] = [{} for _ in range(n_blocks)]
    block_acc = [False] * n_blocks
    for q in range(n):
        b = block[q]
        block_acc[b] = acc[q]
        for d, m in w.succ[q].items():
            got = succ[b].get(block[d])
            succ[b][block[d]] = m if got is None else got | m
    return Ba(n_blocks, block[w.initial], tuple(block_acc), tuple(succ))
