"""Language-preserving reductions of state-based Büchi automata over letter masks (trim, simulation)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ltlrl._graphs import scc_ids

__all__ = ["Ba", "letter_classes", "reduce_ba", "sccs", "trim"]


@dataclass(frozen=True, slots=True)
class Ba:
    """A state-based Büchi automaton: ``succ[q]`` maps a destination to the mask of letters leading there."""

    n: int
    initial: int
    acc: tuple[bool, ...]
    succ: tuple[dict[int, int], ...]


def sccs(n: int, adj: Sequence[Sequence[int]]) -> list[int]:
    """Strongly connected component id of every state (Tarjan, iterative)."""
    assert len(adj) == n
    return scc_ids(adj)


def _renumber(ba: Ba, keep: Sequence[int]) -> Ba:
    """Restrict to the states ``keep`` (initial first), numbered in breadth-first order."""
    allowed = set(keep)
    order = [ba.initial]
    pos = {ba.initial: 0}
    i = 0
    while i < len(order):
        q = order[i]
        i += 1
        for dst in sorted(ba.succ[q], key=lambda d: ((ba.succ[q][d] & -ba.succ[q][d]).bit_length(), d)):
            if dst in allowed and dst not in pos and ba.succ[q][dst]:
                pos[dst] = len(order)
                order.append(dst)
    succ = tuple({pos[d]: m for d, m in sorted(ba.succ[q].items()) if d in pos and m} for q in order)
    return Ba(len(order), 0, tuple(ba.acc[q] for q in order), succ)


def trim(ba: Ba) -> Ba:
    """Keep the states reachable from the initial state that can reach an accepting cycle.

    When the language is empty the result is the initial state alone, non-accepting, without edges.
    """
    adj = [[d for d, m in ba.succ[q].items() if m] for q in range(ba.n)]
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
    return _renumber(ba, [q for q in range(ba.n) if useful[q]])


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
    adj = [[d for d, m in ba.succ[q].items() if m] for q in range(ba.n)]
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


def letter_classes(ba: Ba, full: int) -> list[int]:
    """The coarsest partition of the alphabet (as masks) that every edge mask is a union of."""
    classes = [full]
    for m in {m for out in ba.succ for m in out.values()}:
        nxt = []
        for c in classes:
            a, b = c & m, c & ~m
            if a:
                nxt.append(a)
            if b:
                nxt.append(b)
        classes = nxt
    return classes


def _bits(x: int) -> list[int]:
    out = []
    while x:
        low = x & -x
        out.append(low.bit_length() - 1)
        x ^= low
    return out


def direct_simulation(ba: Ba, full: int) -> tuple[list[int], list[int], list[list[int]]]:
    """The largest direct simulation: ``sim[q]`` is the bitmask of states that simulate ``q``.

    States on no cycle count as non-accepting (their flag never matters), which keeps the relation a
    preorder.
    Also returns the letter classes and the successor bitmask of every (state, class).
    """
    classes = letter_classes(ba, full)
    succ = [[0] * len(classes) for _ in range(ba.n)]
    for q in range(ba.n):
        for d, m in ba.succ[q].items():
            for ci, c in enumerate(classes):
                if m & c:
                    succ[q][ci] |= 1 << d
    comp = sccs(ba.n, [[d for d, m in ba.succ[q].items() if m] for q in range(ba.n)])
    cyclic = _cyclic(ba, comp)
    everyone = (1 << ba.n) - 1
    acc_mask = sum(1 << q for q in range(ba.n) if ba.acc[q] and cyclic[q])
    n_classes = len(classes)
    # pred[ci][t]: the states with an edge to t on class ci
    pred = [[0] * ba.n for _ in range(n_classes)]
    enabled = [0] * n_classes  # states with some successor on class ci
    succ_bits = [[_bits(succ[q][ci]) for ci in range(n_classes)] for q in range(ba.n)]
    for q in range(ba.n):
        for ci in range(n_classes):
            if succ[q][ci]:
                enabled[ci] |= 1 << q
            for t in succ_bits[q][ci]:
                pred[ci][t] |= 1 << q
    sim = []
    for q in range(ba.n):
        s = acc_mask if ba.acc[q] and cyclic[q] else everyone
        for ci in range(n_classes):
            if succ[q][ci]:
                s &= enabled[ci]
        sim.append(s | 1 << q)
    changed = True
    while changed:
        changed = False
        pre: dict[tuple[int, int], int] = {}
        for q in range(ba.n):
            s = sim[q]
            for ci in range(n_classes):
                pc = pred[ci]
                for t in succ_bits[q][ci]:
                    key = (ci, t)
                    got = pre.get(key)
                    if got is None:
                        got = 0
                        x = sim[t]
                        while x:
                            low = x & -x
                            got |= pc[low.bit_length() - 1]
                            x ^= low
                        pre[key] = got
                    s &= got
            s |= 1 << q
            if s != sim[q]:
                sim[q] = s
                changed = True
    return sim, classes, succ


def _quotient(ba: Ba, sim: Sequence[int]) -> Ba | None:
    """Merge states that simulate each other; ``None`` when no two states do."""
    rep = list(range(ba.n))
    merged = False
    for q in range(ba.n):
        for q2 in range(q):
            if rep[q2] == q2 and sim[q] >> q2 & 1 and sim[q2] >> q & 1:
                rep[q] = q2
                merged = True
                break
    if not merged:
        return None
    comp = sccs(ba.n, [[d for d, m in ba.succ[q].items() if m] for q in range(ba.n)])
    cyclic = _cyclic(ba, comp)
    succ: list[dict[int, int]] = [{} for _ in range(ba.n)]
    for q in range(ba.n):
        out = succ[rep[q]]
        for d, m in ba.succ[q].items():
            out[rep[d]] = out.get(rep[d], 0) | m
    acc = [False] * ba.n
    for q in range(ba.n):
        acc[rep[q]] = acc[rep[q]] or (ba.acc[q] and cyclic[q])
    keep = sorted(set(rep))
    return _renumber(Ba(ba.n, rep[ba.initial], tuple(acc), tuple(succ)), keep)


def _little_brothers(
    ba: Ba, sim: Sequence[int], classes: Sequence[int], succ: Sequence[Sequence[int]]
) -> Ba | None:
    """Drop edges to a successor that another successor on the same letters strictly simulates."""
    new_succ = [dict(out) for out in ba.succ]
    changed = False
    for q in range(ba.n):
        for ci, c in enumerate(classes):
            targets = succ[q][ci]
            if targets & (targets - 1) == 0:
                continue
            for d in _bits(targets):
                better = sim[d] & targets & ~(1 << d)
                if any(not sim[d2] >> d & 1 for d2 in _bits(better)):
                    new_succ[q][d] &= ~c
                    changed = True
    if not changed:
        return None
    return Ba(ba.n, ba.initial, ba.acc, tuple({d: m for d, m in out.items() if m} for out in new_succ))


def reduce_ba(ba: Ba, full: int) -> Ba:
    """Trim, normalize SCC acceptance, then merge simulation-equivalent states and drop little brothers."""
    ba = normalize_acceptance(trim(ba))
    for _ in range(4 * ba.n + 4):
        sim, classes, succ = direct_simulation(ba, full)
        smaller = _quotient(ba, sim)
        if smaller is None:
            smaller = _little_brothers(ba, sim, classes, succ)
            if smaller is None:
                break
        ba = normalize_acceptance(trim(smaller))
    return ba

