"""The induced system explored a BFS level at a time with numpy (same system, same numbering as the loop).

:func:`build_induced_arrays` is a second implementation of :func:`ltlrl.verify.induced.build_reference`:
nodes ``(cells, active, m)`` are encoded as one int64 key, the policy's decisions become a sorted key
table looked up with ``searchsorted``, each agent's slip outcomes a ``C x A x 5`` table built with the
same floating-point operations as :meth:`GridWorld.agent_outcomes`, and the nodes a level discovers are
numbered in the order the loop would have met them (first occurrence in (source, outcome) order), so the
result is the same :class:`InducedSystem` field for field. Returns None where it does not apply (keys that
do not fit in 62 bits); the caller then runs the loop.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ltlrl.envs.world import GridWorld
from ltlrl.errors import LtlrlError
from ltlrl.policy import Policy

__all__ = ["build_induced_arrays"]

_K = 5  # at most 5 distinct outcomes per agent: the intended cell and the four moves


def _agent_tables(world: GridWorld) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per (cell, action): the outcome cells, probabilities and validity, sorted by cell, exactly as
    :meth:`GridWorld.agent_outcomes` computes them (same sums in the same order)."""
    move = np.asarray(world.move, dtype=np.int64)
    c, a = move.shape
    slip = world.slip
    dest = np.empty((c, a, _K), dtype=np.int64)
    dest[:, :, 0] = move
    prob = np.zeros((c, a, _K), dtype=np.float64)
    prob[:, :, 0] = 1.0 - slip
    used = np.zeros((c, a, _K), dtype=bool)
    used[:, :, 0] = True
    if slip > 0.0:
        s4 = slip / 4.0
        for k in range(4):
            d = move[:, k][:, None]  # the same for every intended action
            dest[:, :, k + 1] = d
            # the first earlier slot with the same cell takes the mass (slot 0 is the intended cell)
            slot = np.full((c, a), k + 1, dtype=np.int64)
            for j in range(k, -1, -1):
                slot = np.where(used[:, :, j] & (dest[:, :, j] == d), j, slot)
            ii, jj = np.indices((c, a))
            new = slot == k + 1
            prob[ii, jj, slot] = np.where(new, s4, prob[ii, jj, slot] + s4)
            used[:, :, k + 1] = new
    valid = used & (prob > 0.0)
    key = np.where(valid, dest, np.iinfo(np.int64).max)
    order = np.argsort(key, axis=2, kind="stable")
    return (
        np.take_along_axis(dest, order, 2),
        np.take_along_axis(prob, order, 2),
        np.take_along_axis(valid, order, 2),
    )


class _Index:
    """Key -> node id for all nodes found so far: sorted runs of geometrically growing sizes."""

    def __init__(self) -> None:
        self.runs: list[tuple[np.ndarray, np.ndarray]] = []

    def find(self, q: np.ndarray) -> np.ndarray:
        out = np.full(len(q), -1, dtype=np.int64)
        for keys, ids in self.runs:
            pos = np.searchsorted(keys, q)
            np.minimum(pos, len(keys) - 1, out=pos)
            hit = keys[pos] == q
            out[hit] = ids[pos[hit]]
        return out

    def add(self, keys: np.ndarray, ids: np.ndarray) -> None:
        if not len(keys):
            return
        o = np.argsort(keys)
        self.runs.append((keys[o], ids[o]))
        while len(self.runs) >= 2 and len(self.runs[-2][0]) <= 2 * len(self.runs[-1][0]):
            (k1, i1), (k2, i2) = self.runs.pop(), self.runs.pop()
            k, i = np.concatenate([k2, k1]), np.concatenate([i2, i1])
            o = np.argsort(k)
            self.runs.append((k[o], i[o]))


def build_induced_arrays(world: GridWorld, policy: Policy, *, max_states: int) -> dict[str, Any] | None:
    """The induced system as arrays (see the module docstring), or None when the keys do not fit.

    Returns a dict: ``cells`` (N x n), ``active`` (N x n), ``memory``, ``parent``, ``chosen`` (N x n) with
    ``has_chosen``, the edges ``ptr``/``dst``/``bits``/``prob`` (CSR in node order), ``init_label`` and
    the defects as ``(kind, node, agents, cells_next, label, successors, memory_before)`` tuples in order.
    """
    n = world.n_agents
    nc_ = world.n_cells
    aut = policy.automaton
    nq = aut.n_states
    n_opts = [len(world.options[i]) for i in range(n)]
    span = nc_**n
    for o in n_opts:
        span *= o + 1
    span *= nq + 1
    if span >= 1 << 62:
        return None
    cell_rad = np.array([nc_**i for i in range(n)], dtype=np.int64)
    act_rad = np.ones(n, dtype=np.int64)
    for i in range(1, n):
        act_rad[i] = act_rad[i - 1] * (n_opts[i - 1] + 1)
    act_span = int(act_rad[-1]) * (n_opts[-1] + 1)

    def encode(cells: np.ndarray, act: np.ndarray, m: np.ndarray) -> np.ndarray:
        return (cells @ cell_rad) + nc_**n * ((act + 1) @ act_rad + act_span * (m + 1))

    act_tab = [np.asarray(world.option_action(i), dtype=np.int64) for i in range(n)]
    init_tab = [world.option_initiation(i) for i in range(n)]
    term_tab = [world.option_terminates(i) for i in range(n)]
    oc, op, ov = _agent_tables(world)

    # the decision table
    opt_index = [{name: k for k, name in enumerate(world.option_names(i))} for i in range(n)]
    index = world.cell_index
    dk_c: list[list[int]] = []
    dk_a: list[list[int]] = []
    dk_m: list[int] = []
    dv: list[list[int]] = []
    for (at, m_key, act_names), choose in policy.decisions.items():
        if not 0 <= m_key < nq:
            continue  # never asked: no node has that memory
        dk_c.append([index[rc] for rc in at])
        dk_a.append([-1 if a is None else opt_index[i][a] for i, a in enumerate(act_names)])
        dk_m.append(m_key)
        dv.append([opt_index[i][o] for i, o in enumerate(choose)])
    if dv:
        dkeys = encode(
            np.array(dk_c, dtype=np.int64), np.array(dk_a, dtype=np.int64), np.array(dk_m, dtype=np.int64)
        )
        srt = np.argsort(dkeys)
        dkeys, dvals = dkeys[srt], np.array(dv, dtype=np.int64)[srt]
    else:
        dkeys, dvals = np.zeros(0, dtype=np.int64), np.zeros((0, n), dtype=np.int64)

    # the memory's successors per (m, label bits), computed once per pair met
    succ_table = aut.successor_rows()
    letter_cache: dict[int, int] = {}
    pair_cache: dict[int, tuple[int, ...]] = {}
    n_bits = 1 << len(world.aps)

    def mem_succ(m: int, bits: int) -> tuple[int, ...]:
        key = m * n_bits + bits
        s = pair_cache.get(key)
        if s is None:
            code = letter_cache.get(bits)
            if code is None:
                code = letter_cache[bits] = aut.letter_index(world.label_set(bits))
            s = pair_cache[key] = tuple(succ_table[m][code])
        return s

    names = [world.option_names(i) for i in range(n)]
    resolve_cache: dict[tuple[Any, ...], int | None] = {}

    def resolve(cells: tuple[int, ...], act: tuple[int, ...], m: int, bits: int) -> int | None:
        key = (cells, act, m, bits)
        if key not in resolve_cache:
            resolve_cache[key] = policy.memory_next(
                world.positions(cells),
                [None if a < 0 else names[i][a] for i, a in enumerate(act)],
                m,
                world.label_set(bits),
            )
        return resolve_cache[key]

    def too_many() -> LtlrlError:
        return LtlrlError(
            f"the policy induces more than {max_states} reachable states; the verifier "
            f"explores at most that many (a smaller scenario, or slip = 0, helps)"
        )

    start = np.array([world.start], dtype=np.int64)
    l0 = int(world.labels(start, start.copy())[0])
    defects: list[tuple[Any, ...]] = []
    s0 = mem_succ(aut.initial, l0)
    m0: int | None = s0[0] if len(s0) == 1 else None
    if len(s0) > 1:
        m0 = resolve(tuple(world.start), (-1,) * n, aut.initial, l0)
    if m0 is None:
        defects.append(("ambiguous" if s0 else "stuck", 0, (), tuple(world.start), l0, s0, aut.initial))
        m0 = -1

    cells_c = [start]
    act_c = [np.full((1, n), -1, dtype=np.int64)]
    mem_c = [np.array([m0], dtype=np.int64)]
    par_c = [np.array([-1], dtype=np.int64)]
    cho_c: list[np.ndarray] = []
    has_c: list[np.ndarray] = []
    deg_c: list[np.ndarray] = []
    dst_c: list[np.ndarray] = []
    bits_c: list[np.ndarray] = []
    prob_c: list[np.ndarray] = []
    idx = _Index()
    idx.add(encode(start, act_c[0], mem_c[0]), np.array([0], dtype=np.int64))
    total = 1
    if total > max_states:
        raise too_many()
    lo = 0
    fr_cells, fr_act, fr_mem = cells_c[0], act_c[0], mem_c[0]
    while len(fr_mem):
        nf = len(fr_mem)
        ids = np.arange(lo, lo + nf, dtype=np.int64)
        live = fr_mem >= 0
        idle = fr_act < 0
        need = live & idle.any(axis=1)
        joint = fr_act.copy()
        has = live.copy()
        level_defects: list[tuple[int, int, tuple[Any, ...]]] = []
        if need.any():
            rows = np.flatnonzero(need)
            q = encode(fr_cells[rows], fr_act[rows], fr_mem[rows])
            pos = np.minimum(np.searchsorted(dkeys, q), max(len(dkeys) - 1, 0))
            found = (dkeys[pos] == q) if len(dkeys) else np.zeros(len(q), dtype=bool)
            for r in rows[~found].tolist():
                level_defects.append(
                    (r, -1, ("incomplete", lo + r, tuple(np.flatnonzero(idle[r]).tolist()), None, 0, (), -1))
                )
            has[rows[~found]] = False
            rf = rows[found]
            joint[rf] = dvals[pos[found]]
            bad = np.zeros((len(rf), n), dtype=bool)
            for i in range(n):
                bad[:, i] = idle[rf, i] & ~init_tab[i][fr_cells[rf, i], joint[rf, i]]
            for k in np.flatnonzero(bad.any(axis=1)).tolist():
                r = int(rf[k])
                level_defects.append(
                    (
                        r,
                        -1,
                        ("not_initiable", lo + r, tuple(np.flatnonzero(bad[k]).tolist()), None, 0, (), -1),
                    )
                )
            expand = has.copy()
            expand[rf[bad.any(axis=1)]] = False
        else:
            expand = has.copy()
        cho_c.append(np.where(has[:, None], joint, -1))
        has_c.append(has)
        er = np.flatnonzero(expand)
        deg = np.zeros(nf, dtype=np.int64)
        if len(er):
            ec, ej = fr_cells[er], joint[er]
            acts = np.stack([act_tab[i][ec[:, i], ej[:, i]] for i in range(n)], axis=1)
            shape = (len(er),) + (_K,) * n
            valid = np.ones(shape, dtype=bool)
            prob = np.ones((len(er),) + (1,) * n, dtype=np.float64)
            ncs = []
            for i in range(n):
                view = (slice(None), *(slice(None) if j == i else None for j in range(n)))
                cc = oc[ec[:, i], acts[:, i]]  # E x K
                valid = valid & ov[ec[:, i], acts[:, i]][view]
                pi = op[ec[:, i], acts[:, i]][view]
                prob = pi if i == 0 else prob * pi
                ncs.append(np.broadcast_to(cc[view], shape))
            prob = np.broadcast_to(prob, shape)
            flat_valid = valid.reshape(len(er), -1)
            deg[er] = flat_valid.sum(axis=1)
            src = np.broadcast_to(np.arange(len(er))[:, None], flat_valid.shape)[flat_valid]
            tp = prob.reshape(len(er), -1)[flat_valid]
            tc = np.stack([x.reshape(len(er), -1)[flat_valid] for x in ncs], axis=1)
            prev = ec[src]
            tbits = world.labels(prev, tc)
            tj = ej[src]
            tact = np.stack(
                [np.where(term_tab[i][tc[:, i], tj[:, i]], -1, tj[:, i]) for i in range(n)], axis=1
            )
            tm_before = fr_mem[er][src]
            pair = tm_before * n_bits + tbits
            upair, inv = np.unique(pair, return_inverse=True)
            pm = np.empty(len(upair), dtype=np.int64)
            multi: list[int] = []
            for u, pk in enumerate(upair.tolist()):
                s = mem_succ(pk // n_bits, pk % n_bits)
                pm[u] = s[0] if len(s) == 1 else (-2 if s else -1)
                if len(s) > 1:
                    multi.append(u)
            tm = pm[inv]
            if multi:
                for t in np.flatnonzero(np.isin(inv, multi)).tolist():
                    r = resolve(
                        tuple(tc[t].tolist()), tuple(tact[t].tolist()), int(tm_before[t]), int(tbits[t])
                    )
                    tm[t] = -2 if r is None else r
            failed = tm < 0
            tm_node = np.where(failed, -1, tm)
            tkeys = encode(tc, tact, tm_node)
            tid = idx.find(tkeys)
            fresh = np.flatnonzero(tid < 0)
            new_cells = np.zeros((0, n), dtype=np.int64)
            new_act = np.zeros((0, n), dtype=np.int64)
            new_mem = np.zeros(0, dtype=np.int64)
            new_par = np.zeros(0, dtype=np.int64)
            if len(fresh):
                uk, first, uinv = np.unique(tkeys[fresh], return_index=True, return_inverse=True)
                order = np.argsort(first, kind="stable")
                rank = np.empty(len(uk), dtype=np.int64)
                rank[order] = np.arange(len(uk))
                base = total
                tid[fresh] = base + rank[uinv.ravel()]
                firsts = fresh[first[order]]  # the transition that creates each new node, in id order
                total += len(uk)
                if total > max_states:
                    raise too_many()
                new_cells, new_act, new_mem = tc[firsts], tact[firsts], tm_node[firsts]
                new_par = ids[er][src[firsts]]
                idx.add(uk[order], base + np.arange(len(uk), dtype=np.int64))
                for t in firsts[failed[firsts]].tolist():
                    s = mem_succ(int(tm_before[t]), int(tbits[t]))
                    row = int(er[src[t]])
                    level_defects.append(
                        (
                            row,
                            t,
                            (
                                "ambiguous" if s else "stuck",
                                int(tid[t]),
                                (),
                                tuple(tc[t].tolist()),
                                int(tbits[t]),
                                s,
                                int(tm_before[t]),
                            ),
                        )
                    )
            dst_c.append(tid)
            bits_c.append(tbits)
            prob_c.append(tp)
            cells_c.append(new_cells)
            act_c.append(new_act)
            mem_c.append(new_mem)
            par_c.append(new_par)
            fr_cells, fr_act, fr_mem = new_cells, new_act, new_mem
        else:
            fr_cells, fr_act, fr_mem = (
                np.zeros((0, n), dtype=np.int64),
                np.zeros((0, n), dtype=np.int64),
                np.zeros(0, dtype=np.int64),
            )
        deg_c.append(deg)
        level_defects.sort(key=lambda d: (d[0], d[1]))
        defects.extend(d[2] for d in level_defects)
        lo += nf
    deg_all = np.concatenate(deg_c)
    ptr = np.zeros(len(deg_all) + 1, dtype=np.int64)
    np.cumsum(deg_all, out=ptr[1:])

    def cat(chunks: list[np.ndarray], dtype: type) -> np.ndarray:
        return np.concatenate(chunks) if chunks else np.zeros(0, dtype=dtype)

    return {
        "cells": np.concatenate(cells_c),
        "active": np.concatenate(act_c),
        "memory": np.concatenate(mem_c),
        "parent": np.concatenate(par_c),
        "chosen": np.concatenate(cho_c),
        "has_chosen": np.concatenate(has_c),
        "ptr": ptr,
        "dst": cat(dst_c, np.int64),
        "bits": cat(bits_c, np.int64),
        "prob": cat(prob_c, np.float64),
        "init_label": l0,
        "defects": defects,
    }
