"""A tiny, separate policy maker for the verification suite: the shortest accepting lasso by brute-force BFS.

Not part of ltlrl. It works on joint *primitive* actions only (every agent decides every step, so nobody
is ever busy) and uses the formula's built-in automaton as the policy's memory, resolving the automaton's
nondeterminism with memory entries. Used by tests/verify (mutation tests), bench/verify_bench.py and
verify/make_cases.py. Slip must be 0.
"""

from __future__ import annotations

import itertools
from collections import deque

from ltlrl.automata import translate
from ltlrl.envs import GridWorld, Scenario
from ltlrl.policy import Policy

__all__ = ["shortest_lasso_policy"]


def shortest_lasso_policy(
    scenario: Scenario, *, max_nodes: int = 3_000_000, meta: dict | None = None
) -> tuple[Policy, int, int]:
    """A policy following a shortest accepting lasso of the joint-action product; ``(policy, prefix, cycle)``.

    Raises ValueError when no lasso exists or the lasso cannot be followed with a label-driven memory.
    """
    if scenario.slip != 0.0:
        raise ValueError("shortest_lasso_policy needs slip = 0")
    world = GridWorld.from_scenario(scenario, use_options=False)
    aut = translate(scenario.formula, backend="builtin")
    n = world.n_agents
    acts = [world.actions.index(a) if a in world.actions else None for a in world.ACTIONS]
    prim = [k for k, a in enumerate(world.ACTIONS) if a in world.actions]
    _ = acts
    move = world.move.tolist()
    table = aut.succ_table
    letter_cache: dict[int, int] = {}

    def letter(bits: int) -> int:
        if bits not in letter_cache:
            letter_cache[bits] = aut.letter_index(world.label_set(bits))
        return letter_cache[bits]

    joint_actions = list(itertools.product(prim, repeat=n))
    start = tuple(world.start)
    l0 = world.label(start, start)
    ids: dict[tuple[tuple[int, ...], int], int] = {}
    nodes: list[tuple[tuple[int, ...], int]] = []
    for q0 in table[aut.initial][letter(l0)]:
        ids[(start, q0)] = len(nodes)
        nodes.append((start, q0))
    init = list(range(len(nodes)))
    adj: list[list[tuple[int, tuple[int, ...], int]]] = []
    k = 0
    while k < len(nodes):
        cells, q = nodes[k]
        out = []
        seen_cells = set()
        for ja in joint_actions:
            nc = tuple(move[cells[i]][ja[i]] for i in range(n))
            if nc in seen_cells:
                continue
            seen_cells.add(nc)
            bits = world.label(cells, nc)
            for q2 in table[q][letter(bits)]:
                key = (nc, q2)
                v = ids.get(key)
                if v is None:
                    if len(nodes) >= max_nodes:
                        raise ValueError("product too large")
                    v = ids[key] = len(nodes)
                    nodes.append(key)
                out.append((v, ja, bits))
        adj.append(out)
        k += 1
    # BFS distances from the initial nodes
    dist = {v: 0 for v in init}
    par: dict[int, tuple[int, tuple[int, ...]]] = {}
    queue = deque(init)
    while queue:
        v = queue.popleft()
        for w, ja, _b in adj[v]:
            if w not in dist:
                dist[w] = dist[v] + 1
                par[w] = (v, ja)
                queue.append(w)
    best = None
    for a in sorted((v for v in dist if nodes[v][1] in aut.accepting), key=lambda v: dist[v]):
        if best is not None and dist[a] + 1 > best[0]:
            break
        # shortest cycle a -> a
        cpar: dict[int, tuple[int, tuple[int, ...]]] = {}
        cq = deque([a])
        cseen = {a}
        found = None
        while cq and found is None:
            x = cq.popleft()
            for w, ja, _b in adj[x]:
                if w == a:
                    found = (x, ja)
                    break
                if w not in cseen:
                    cseen.add(w)
                    cpar[w] = (x, ja)
                    cq.append(w)
        if found is None:
            continue
        cyc = [(found[0], found[1])]
        while cyc[-1][0] != a:
            x = cyc[-1][0]
            cyc.append(cpar[x])
        cyc.reverse()  # [(node, action taken there), ...] starting at a
        total = dist[a] + len(cyc)
        if best is None or (total, len(cyc)) < (best[0], best[1]):
            best = (total, len(cyc), a, cyc)
    if best is None:
        raise ValueError("no accepting lasso: the task is infeasible with primitive actions")
    _, _, a, cyc = best
    path = []
    v = a
    while v in par:
        u, ja = par[v]
        path.append((u, ja))
        v = u
    path.reverse()
    seq = path + cyc  # (node, joint action) pairs; successor of the last is a
    decisions = {}
    memory = {}
    names = world.option_names
    pos = world.positions
    idle = (None,) * n
    q_init = nodes[seq[0][0]][1]
    if len(table[aut.initial][letter(l0)]) > 1:
        memory[(pos(start), idle, aut.initial, world.label_set(l0))] = q_init
    for k, (v, ja) in enumerate(seq):
        cells, q = nodes[v]
        key = (pos(cells), q, idle)
        choose = tuple(names(i)[ja[i]] for i in range(n))
        if decisions.get(key, choose) != choose:
            raise ValueError("lasso revisits a state with another choice")
        decisions[key] = choose
        nxt = seq[k + 1][0] if k + 1 < len(seq) else a
        nc, q2 = nodes[nxt]
        bits = world.label(cells, nc)
        if len(table[q][letter(bits)]) > 1:
            mkey = (pos(nc), idle, q, world.label_set(bits) & frozenset(aut.aps))
            if memory.get(mkey, q2) != q2:
                raise ValueError("memory conflict")
            memory[mkey] = q2
    options = tuple(tuple(names(i)[k] for k in prim) for i in range(n))
    policy = Policy(
        scenario.sha256,
        scenario.task,
        tuple(world.agent_names),
        options,
        aut,
        decisions,
        memory,
        meta or {"source": "verify/bfs_policy.py"},
    )
    return policy, dist[a], len(cyc)
