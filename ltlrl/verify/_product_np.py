"""The product of an induced system's CSR arrays with a Büchi automaton, a BFS level at a time with numpy.

Same nodes, same numbering and same successor order as the loop of :func:`ltlrl.verify.check.build_product`
(new nodes numbered by first occurrence in (source, edge, automaton successor) order); a test compares them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["product_arrays"]


def product_arrays(
    edges: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    initial: Sequence[int],
    n_states: int,
    nq: int,
    moves: Callable[[int, int], tuple[int, ...]],
    span: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(xs, qs, adj_ptr, adj_dst)`` of the reachable product from the nodes ``(0, q0)``, ``q0`` in
    ``initial``; ``moves(q, bits)`` gives the automaton's successors of ``q`` on label bits ``bits`` (<
    ``span``)."""
    ptr, dst, bits, _prob = edges
    ids = np.full(n_states * nq, -1, dtype=np.int64)
    q0 = np.array(list(initial), dtype=np.int64)
    ids[q0] = np.arange(len(q0))
    xs_c = [np.zeros(len(q0), dtype=np.int64)]
    qs_c = [q0]
    deg_c: list[np.ndarray] = []
    dst_c: list[np.ndarray] = []
    table: dict[int, tuple[int, ...]] = {}
    total = len(q0)
    fx, fq = xs_c[0], qs_c[0]
    while len(fx):
        lo_e, hi_e = ptr[fx], ptr[fx + 1]
        n_e = hi_e - lo_e
        src = np.repeat(np.arange(len(fx)), n_e)
        start = np.repeat(lo_e - np.concatenate([[0], np.cumsum(n_e)[:-1]]), n_e)
        e = np.arange(len(src)) + start
        x2, b2 = dst[e], bits[e]
        pair = fq[src] * span + b2
        upair, inv = np.unique(pair, return_inverse=True)
        rows = []
        for pk in upair.tolist():
            s = table.get(pk)
            if s is None:
                s = table[pk] = moves(pk // span, pk % span)
            rows.append(s)
        width = max((len(r) for r in rows), default=0)
        succ = np.full((len(rows), max(width, 1)), -1, dtype=np.int64)
        for u, r in enumerate(rows):
            succ[u, : len(r)] = r
        cand = succ[inv.ravel()]  # per edge, its automaton successors (padded with -1)
        ok = cand >= 0
        tq = cand[ok]
        tsrc = np.broadcast_to(src[:, None], cand.shape)[ok]
        tx = np.broadcast_to(x2[:, None], cand.shape)[ok]
        keys = tx * nq + tq
        tid = ids[keys]
        fresh = np.flatnonzero(tid < 0)
        if len(fresh):
            uk, first, uinv = np.unique(keys[fresh], return_index=True, return_inverse=True)
            order = np.argsort(first, kind="stable")
            rank = np.empty(len(uk), dtype=np.int64)
            rank[order] = np.arange(len(uk))
            tid[fresh] = total + rank[uinv.ravel()]
            new_keys = uk[order]
            ids[new_keys] = total + np.arange(len(uk))
            total += len(uk)
            fx, fq = new_keys // nq, new_keys % nq
        else:
            fx, fq = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        deg_c.append(np.bincount(tsrc, minlength=len(lo_e)))
        dst_c.append(tid)
        xs_c.append(fx)
        qs_c.append(fq)
    deg = np.concatenate(deg_c) if deg_c else np.zeros(0, dtype=np.int64)
    adj_ptr = np.zeros(len(deg) + 1, dtype=np.int64)
    np.cumsum(deg, out=adj_ptr[1:])
    adj_dst = np.concatenate(dst_c) if dst_c else np.zeros(0, dtype=np.int64)
    return np.concatenate(xs_c), np.concatenate(qs_c), adj_ptr, adj_dst
