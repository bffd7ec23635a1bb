"""Degeneralization of a transition-based generalized Büchi automaton into a state-based Büchi automaton."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ltlrl.automata._reduce import Ba, sccs
from ltlrl.automata._translate_expand import Tgba

__all__ = ["SccAcceptance", "analyse", "degeneralize", "order_matters", "scc_acceptance"]


@dataclass(frozen=True, slots=True)
class SccAcceptance:
    """What the acceptance condition asks inside one SCC of a TGBA.

    ``accepting``: some run staying in the SCC is accepting. ``marks`` maps an internal edge
    ``(state, edge index)`` to the bitmask of the ``n_sets`` relevant acceptance sets it belongs to; sets
    carried by every internal edge, duplicates and sets implied by others have been dropped.
    """

    accepting: bool
    n_sets: int
    marks: dict[tuple[int, int], int]


def scc_acceptance(t: Tgba, comp: Sequence[int]) -> dict[int, SccAcceptance]:
    """Per SCC id, its simplified acceptance."""
    internal: dict[int, list[tuple[int, int, int]]] = {}
    for q, out in enumerate(t.edges):
        for k, (_, dst, pend) in enumerate(out):
            if comp[dst] == comp[q]:
                internal.setdefault(comp[q], []).append((q, k, pend))
    result: dict[int, SccAcceptance] = {}
    for c in set(comp):
        edges = internal.get(c, [])
        and_p = ~0
        or_p = 0
        for _, _, pend in edges:
            and_p &= pend
            or_p |= pend
        if not edges or and_p & ((1 << t.n_sets) - 1):
            result[c] = SccAcceptance(accepting=False, n_sets=0, marks={})
            continue
        # membership of each relevant set: a bitmask over the SCC's internal edges
        members: list[int] = []
        for i in range(t.n_sets):
            if not or_p >> i & 1:
                continue
            m = 0
            for e, (_, _, pend) in enumerate(edges):
                if not pend >> i & 1:
                    m |= 1 << e
            members.append(m)
        kept: list[int] = []
        for m in sorted(set(members), key=lambda x: (x.bit_count(), x)):
            if not any(k & m == k for k in kept):  # visiting a subset infinitely often suffices
                kept.append(m)
        marks: dict[tuple[int, int], int] = {}
        for e, (q, k, _) in enumerate(edges):
            bits = 0
            for j, m in enumerate(kept):
                if m >> e & 1:
                    bits |= 1 << j
            marks[(q, k)] = bits
        result[c] = SccAcceptance(accepting=True, n_sets=len(kept), marks=marks)
    return result


def analyse(t: Tgba) -> tuple[list[int], dict[int, SccAcceptance]]:
    """The SCC id of every state and each SCC's simplified acceptance (what :func:`degeneralize` needs)."""
    comp = sccs(len(t.states), [[dst for _, dst, _ in out] for out in t.edges])
    return comp, scc_acceptance(t, comp)


def order_matters(info: dict[int, SccAcceptance]) -> bool:
    """Whether some SCC has two or more relevant acceptance sets (else ``reverse`` changes nothing)."""
    return any(c.n_sets >= 2 for c in info.values())


def degeneralize(t: Tgba, *, reverse: bool = False, enter_top: bool = False,
                 analysed: tuple[list[int], dict[int, SccAcceptance]] | None = None) -> Ba:
    """Counter construction per SCC, built on the fly from the initial state.

    A state is ``(q, level)``; inside an accepting SCC with ``k`` relevant sets an edge moves the level past
    every set it carries (jumping as far as it can, ``level k`` is accepting and restarts at 0). SCCs that
    are not accepting, and accepting SCCs with no relevant set, need no counter. A state entered from another
    SCC reuses the level of the first copy of that state already built, else starts at level 0, or at the
    accepting level ``k`` with ``enter_top`` (the initial state too). ``reverse`` reverses the set order.
    """
    comp, info = analysed if analysed is not None else analyse(t)
    index: dict[tuple[int, int], int] = {}
    first_level: dict[int, int] = {}
    order: list[tuple[int, int]] = []

    def get(q: int, lvl: int) -> int:
        key = (q, lvl)
        got = index.get(key)
        if got is None:
            got = index[key] = len(order)
            order.append(key)
            first_level.setdefault(q, lvl)
        return got

    def entry(q: int) -> int:
        got = first_level.get(q)
        if got is not None:
            return got
        return info[comp[q]].n_sets if enter_top else 0

    get(t.initial, entry(t.initial))
    succ: list[dict[int, int]] = []
    acc: list[bool] = []
    i = 0
    while i < len(order):
        q, lvl = order[i]
        i += 1
        c = info[comp[q]]
        acc.append(c.accepting and (c.n_sets == 0 or lvl == c.n_sets))
        out: dict[int, int] = {}
        for k, (m, dst, _) in enumerate(t.edges[q]):
            if comp[dst] == comp[q]:
                if c.accepting and c.n_sets:
                    marks = c.marks[(q, k)]
                    nxt = 0 if lvl == c.n_sets else lvl
                    while nxt < c.n_sets and marks >> (c.n_sets - 1 - nxt if reverse else nxt) & 1:
                        nxt += 1
                    target = get(dst, nxt)
                else:
                    target = get(dst, 0)
            else:
                target = get(dst, entry(dst))
            got = out.get(target)
            out[target] = m if got is None else got | m
        succ.append(out)
    return Ba(len(order), 0, tuple(acc), tuple(succ))
