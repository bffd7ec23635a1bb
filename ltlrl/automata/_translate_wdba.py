"""Weak deterministic Büchi automata for obligation formulas: powerset construction, checked equivalence."""

from __future__ import annotations

from collections.abc import Sequence

from ltlrl.automata._reduce import Ba, letter_classes, sccs

__all__ = ["minimize_wdba", "try_wdba"]


def _powerset(
    ba: Ba, classes: Sequence[int], limit: int
) -> tuple[list[frozenset[int]], list[dict[int, int]]] | None:
    """The reachable subset automaton (per subset: successor subset index -> letter mask); None past limit."""
    start = frozenset((ba.initial,))
    index = {start: 0}
    subsets = [start]
    succ: list[dict[int, int]] = []
    i = 0
    while i < len(subsets):
        cur = subsets[i]
        i += 1
        out: dict[int, int] = {}
        for c in classes:
            nxt = frozenset(d for q in cur for d, m in ba.succ[q].items() if m & c)
            if not nxt:
                continue
            j = index.get(nxt)
            if j is None:
                if len(subsets) >= limit:
                    return None
                j = index[nxt] = len(subsets)
                subsets.append(nxt)
            out[j] = out.get(j, 0) | c
        succ.append(out)
    return subsets, succ


def _cycle_word(succ: Sequence[dict[int, int]], comp: Sequence[int], s: int) -> list[int] | None:
    """One letter (as a one-bit mask) per step along a shortest cycle from ``s`` back to ``s`` in its SCC."""
    parent: dict[int, tuple[int, int]] = {}
    frontier = [s]
    seen = {s}
    while frontier:
        nxt = []
        for q in frontier:
            for d, m in succ[q].items():
                if comp[d] != comp[s]:
                    continue
                letter = m & -m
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


def _ba_accepts_cycle_from(ba: Ba, starts: frozenset[int], cycle: Sequence[int]) -> bool:
    """Whether ``ba`` started in any of ``starts`` accepts the word ``cycle^ω`` (letters as masks)."""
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
            if m & cycle[i]:
                y = (d, (i + 1) % k)
                if y not in nodes:
                    nodes[y] = len(order)
                    order.append(y)
                    stack.append(y)
    adj = [[nodes[(d, (i + 1) % k)] for d, m in ba.succ[q].items() if m & cycle[i]] for q, i in order]
    comp = sccs(len(order), adj)
    size: dict[int, int] = {}
    for c in comp:
        size[c] = size.get(c, 0) + 1
    return any(
        ba.acc[q] and (size[comp[x]] > 1 or x in adj[x]) for x, (q, _) in enumerate(order)
    )


def _product_nonempty(a: Ba, w_succ: Sequence[dict[int, int]], w_acc: Sequence[bool], w_init: int) -> bool:
    """Whether some word is accepted by both ``a`` and the weak deterministic automaton ``w``."""
    start = (a.initial, w_init)
    nodes = {start: 0}
    order = [start]
    adj: list[list[int]] = []
    i = 0
    while i < len(order):
        q, w = order[i]
        i += 1
        out = []
        for d, m in a.succ[q].items():
            for dw, mw in w_succ[w].items():
                if m & mw:
                    y = (d, dw)
                    j = nodes.get(y)
                    if j is None:
                        j = nodes[y] = len(order)
                        order.append(y)
                    out.append(j)
        adj.append(out)
    comp = sccs(len(order), adj)
    size: dict[int, int] = {}
    for c in comp:
        size[c] = size.get(c, 0) + 1
    return any(
        a.acc[q] and w_acc[w] and (size[comp[x]] > 1 or x in adj[x]) for x, (q, w) in enumerate(order)
    )


def try_wdba(ba: Ba, neg: Ba, full: int, *, limit: int = 64) -> Ba | None:
    """A weak deterministic automaton equivalent to ``ba``, or None.

    The subset construction of ``ba`` is made weak by deciding each SCC with one of its cycles (Dax,
    Eisinger & Klaedtke 2007: exact when the language is an obligation). The result is kept only if it is
    proved equivalent: its product with ``neg`` (an automaton of the negated formula) is empty and so is
    the product of ``ba`` with its complement.
    """
    classes = letter_classes(ba, full)
    built = _powerset(ba, classes, limit)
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
        cycle = _cycle_word(succ, comp, s)
        if cycle is None:
            continue
        verdict = _ba_accepts_cycle_from(ba, subsets[s], cycle)
        for t in states:
            acc[t] = verdict
    if _product_nonempty(neg, succ, acc, 0):
        return None
    # complement: complete with a rejecting sink, flip acceptance (valid: acceptance is uniform per SCC)
    sink = n
    comp_succ = [dict(out) for out in succ] + [{sink: full}]
    for q in range(n):
        covered = 0
        for m in comp_succ[q].values():
            covered |= m
        if covered != full:
            comp_succ[q][sink] = full & ~covered
    comp_acc = [not x for x in acc] + [True]
    if _product_nonempty(ba, comp_succ, comp_acc, 0):
        return None
    return Ba(n, 0, tuple(acc), tuple(succ))


def minimize_wdba(w: Ba, full: int) -> Ba:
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
    classes = letter_classes(w, full)
    block = [int(a) for a in acc]
    while True:
        sig: dict[tuple[int, ...], int] = {}
        new_block = []
        for q in range(n):
            targets = []
            for c in classes:
                t = -1
                for d, m in w.succ[q].items():
                    if m & c:
                        t = block[d]
                        break
                targets.append(t)
            key = (block[q], *targets)
            new_block.append(sig.setdefault(key, len(sig)))
        stable = len(set(new_block)) == len(set(block))
        block = new_block  # ids 0..k-1
        if stable:
            break
    n_blocks = len(set(block))
    # renumber blocks with the initial state first
    succ: list[dict[int, int]] = [{} for _ in range(n_blocks)]
    block_acc = [False] * n_blocks
    for q in range(n):
        b = block[q]
        block_acc[b] = acc[q]
        for d, m in w.succ[q].items():
            succ[b][block[d]] = succ[b].get(block[d], 0) | m
    return Ba(n_blocks, block[w.initial], tuple(block_acc), tuple(succ))
