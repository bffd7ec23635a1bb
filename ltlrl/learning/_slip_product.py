"""The learner's own product of a slippery joint grid with a limit-deterministic automaton, and its exact
check: the probability that a policy's Markov chain satisfies the objective (no ``ltlrl.plan`` inside).

Nodes ``0 .. N-1`` are the product states ``(s, q)`` reachable from the start when every agent may move
in any of the five *displacements* (``up, down, left, right, stay`` — the cell ``world.move[c, d]``, a
wall keeping the cell): the union of what any action can lead to under the slip model of
:mod:`ltlrl.envs`. A joint displacement is ``j = sum_i d_i 5**i`` (agent 0 least significant). ``cand[x, j]``
lists the product nodes the step may lead to (the automaton's successors on the step's letter, ``-1``
padded; none when the automaton rejects the letter or a forbidden proposition holds): where there are
several, the policy's *memory* picks one, as a ``memory`` entry of a policy file does.

Probabilities enter only through ``theta[a, d]``: the probability that primitive action ``a`` results in
displacement ``d``, the same for every agent and cell (the grid is homogeneous; walls are in
``world.move``). The true model has ``theta[a, d] = (1 - slip) [d = a] + slip / 4 [d < 4]``
(:func:`true_theta`); the learner's estimate comes from its own samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ltlrl.automata.buchi import BuchiAutomaton
from ltlrl.envs.world import GridWorld
from ltlrl.errors import LtlrlError

__all__ = ["ChainValue", "D", "SlipTables", "build_tables", "chain_probability", "chosen_nodes",
           "joint_probs", "solve_sparse", "true_theta"]

#: Displacements per agent (the five primitive actions' cells).
D = 5

#: A state's value is trusted to this residual of its linear system.
RESIDUAL_TOL = 1e-11

#: Systems this small are factorised directly.
DIRECT_BELOW = 3000


def true_theta(slip: float) -> np.ndarray:
    """``float64[5, 5]``: the environment's displacement distribution of each primitive action.

    Examples
    --------
    >>> true_theta(0.2)[3].round(2).tolist()  # "right"
    [0.05, 0.05, 0.05, 0.85, 0.0]
    """
    theta = np.zeros((D, D))
    theta[np.arange(D), np.arange(D)] = 1.0 - slip
    theta[:, :4] += slip / 4.0
    return theta


@dataclass(frozen=True, eq=False)
class SlipTables:
    """The product's integer tables (module docstring)."""

    world: GridWorld
    automaton: BuchiAutomaton
    codes: np.ndarray        # int64 [N]: s * n_q + q
    cells: np.ndarray        # int64 [N, n]
    cand: np.ndarray         # int32 [N, 5**n, k]: candidate nodes per joint displacement (-1 padded)
    init_cand: np.ndarray    # int64 [k0]: candidate nodes of the start (empty: the start is rejected)
    accepting: np.ndarray    # bool [N]

    @property
    def n(self) -> int:
        """Product nodes."""
        return int(self.codes.shape[0])

    @property
    def n_q(self) -> int:
        """Automaton states."""
        return self.automaton.n_states

    @property
    def n_agents(self) -> int:
        """Agents."""
        return self.world.n_agents

    @property
    def n_moves(self) -> int:
        """Joint primitive actions ``5**n``."""
        return int(D ** self.n_agents)


def chosen_nodes(tab: SlipTables, pick: np.ndarray) -> np.ndarray:
    """``int64[N, K]``: the candidate ``pick`` chooses per joint outcome (-1 where the step is rejected)."""
    if tab.cand.shape[2] == 1:
        return tab.cand[:, :, 0].astype(np.int64)
    return np.take_along_axis(tab.cand, pick[:, :, None].astype(np.int64), axis=2)[:, :, 0].astype(np.int64)


def joint_probs(theta: np.ndarray, moves: np.ndarray, n_agents: int) -> np.ndarray:
    """``float64[B, 5**n]``: joint displacement probabilities of joint actions ``moves``.

    Examples
    --------
    >>> joint_probs(true_theta(0.0), np.array([3 + 5 * 4]), 2)[0].nonzero()[0].tolist()  # right, stay
    [23]
    """
    moves = np.asarray(moves, dtype=np.int64)
    out = np.ones((moves.shape[0], 1))
    for i in range(n_agents):
        p = theta[(moves // D ** i) % D]  # [B, 5]
        out = (p[:, :, None] * out[:, None, :]).reshape(moves.shape[0], -1)
    return out


def _objective_successors(aut: BuchiAutomaton, world: GridWorld, forbidden_bits: int
                          ) -> tuple[dict[int, int], Any]:
    idx = {p: j for j, p in enumerate(world.aps)}
    proj = [(idx[p], k) for k, p in enumerate(aut.aps) if p in idx]
    cache: dict[int, int] = {}

    def letter(bits: int) -> int:
        out = cache.get(bits)
        if out is None:
            out = 0
            for j, k in proj:
                if (bits >> j) & 1:
                    out |= 1 << k
            cache[bits] = out
        return out

    rows = aut.successor_rows()

    def succ(q: int, bits: int) -> tuple[int, ...]:
        if bits & forbidden_bits:
            return ()
        return tuple(rows[q][letter(bits)])

    return cache, succ


def build_tables(world: GridWorld, aut: BuchiAutomaton, *, forbidden: tuple[str, ...],
                 max_states: int) -> SlipTables:
    """Explore the product from the start, breadth first over every joint displacement.

    Raises
    ------
    LtlrlError
        When more than ``max_states`` product states (times joint displacements) would be needed.
    """
    n = world.n_agents
    n_q = aut.n_states
    k_out = D ** n
    idx = {p: j for j, p in enumerate(world.aps)}
    fbits = 0
    for p in forbidden:
        if p in idx:
            fbits |= 1 << idx[p]
    _cache, succ = _objective_successors(aut, world, fbits)
    move = np.asarray(world.move, dtype=np.int64)
    branch = max(1, aut.max_branching())
    start = np.array(world.start, dtype=np.int64)
    s0 = world.encode(world.start)
    b0 = world.label(world.start, world.start)
    node_of: dict[int, int] = {}
    codes: list[int] = []
    for q in succ(aut.initial, b0):
        node_of[s0 * n_q + q] = len(codes)
        codes.append(s0 * n_q + q)
    init_cand = np.array(list(range(len(codes))), dtype=np.int64)
    # every joint displacement, as per-agent digits
    digits = np.array([[(j // D ** i) % D for i in range(n)] for j in range(k_out)], dtype=np.int64)
    cand_rows: list[np.ndarray] = []
    radix = np.asarray(world.radix, dtype=np.int64)
    done = 0
    while done < len(codes):
        batch = np.array(codes[done:], dtype=np.int64)
        lo = done
        done = len(codes)
        if len(codes) * k_out > max_states:
            raise LtlrlError(f"the learner's product would need more than {max_states:,} (state, outcome) "
                             f"pairs ({world.n_joint:,} joint states x {n_q} automaton states x {k_out} "
                             f"joint outcomes); the probability objective handles fewer agents or smaller "
                             f"grids (see docs/learning.md, 'Learning under slip')")
        s_b = batch // n_q
        q_b = batch % n_q
        cells_b = world.decode_batch(s_b)  # [B, n]
        nxt = move[cells_b[:, None, :], digits[None, :, :]]  # [B, K, n]
        prev = np.repeat(cells_b, k_out, axis=0)
        cur = nxt.reshape(-1, n)
        bits = world.labels(prev, cur).reshape(batch.shape[0], k_out)
        s2 = (nxt * radix[None, None, :]).sum(axis=2)
        rows = np.full((batch.shape[0], k_out, branch), -1, dtype=np.int32)
        for b in range(batch.shape[0]):
            qb = int(q_b[b])
            memo: dict[int, tuple[int, ...]] = {}
            for j in range(k_out):
                bj = int(bits[b, j])
                sq = memo.get(bj)
                if sq is None:
                    sq = memo[bj] = succ(qb, bj)
                if not sq:
                    continue
                base = int(s2[b, j]) * n_q
                for t, q2 in enumerate(sq):
                    code = base + q2
                    node = node_of.get(code)
                    if node is None:
                        node = node_of[code] = len(codes)
                        codes.append(code)
                    rows[b, j, t] = node
        cand_rows.append(rows)
        del lo
    codes_a = np.array(codes, dtype=np.int64)
    cand = np.concatenate(cand_rows) if cand_rows else np.zeros((0, k_out, branch), dtype=np.int32)
    acc = np.zeros(n_q, dtype=bool)
    acc[list(aut.accepting)] = True
    cells_all = world.decode_batch(codes_a // n_q) if codes_a.shape[0] else np.zeros((0, n), dtype=np.int64)
    del start
    return SlipTables(world=world, automaton=aut, codes=codes_a, cells=np.asarray(cells_all, dtype=np.int64),
                      cand=cand, init_cand=init_cand, accepting=acc[codes_a % n_q])


@dataclass(frozen=True)
class ChainValue:
    """The exact probability of a policy's Markov chain (:func:`chain_probability`)."""

    probability: float
    reached: np.ndarray      # int64: the product nodes the chain reaches from the start
    residual: float
    accepting_bsccs: int
    start: int               # the start node chosen (-1: the start is rejected)
    values: np.ndarray       # float64 [N]: each node's probability under the policy (0 off the chain)
    exact: bool = True       # decided by graph analysis alone (0, or 1); else by the linear solve


def _bicgstab(a: Any, b: np.ndarray, x: np.ndarray, *, budget: int = 3000) -> np.ndarray:
    """Jacobi-preconditioned BiCGSTAB (van der Vorst 1992), restarted when it stalls; inner products as
    plain numpy sums (BLAS threads contend badly on a busy machine). Returns the best iterate."""
    inv = 1.0 / a.diagonal()
    for _restart in range(8):
        r = b - a @ x
        if np.max(np.abs(r)) <= RESIDUAL_TOL or budget <= 0:
            return x
        r_hat = r.copy()
        rho = alpha = omega = 1.0
        v = np.zeros_like(b)
        p = np.zeros_like(b)
        while budget > 0:
            budget -= 1
            rho_new = float(np.sum(r_hat * r))
            if rho_new == 0.0 or omega == 0.0:
                break
            p = r + (rho_new / rho) * (alpha / omega) * (p - omega * v)
            ph = inv * p
            v = a @ ph
            denom = float(np.sum(r_hat * v))
            if denom == 0.0:
                break
            alpha = rho_new / denom
            s = r - alpha * v
            if np.max(np.abs(s)) <= RESIDUAL_TOL:
                x = x + alpha * ph
                break
            sh = inv * s
            t = a @ sh
            tt = float(np.sum(t * t))
            if tt == 0.0:
                break
            omega = float(np.sum(t * s)) / tt
            x = x + alpha * ph + omega * sh
            r = s - omega * t
            rho = rho_new
            if np.max(np.abs(r)) <= RESIDUAL_TOL:
                break
        if not np.all(np.isfinite(x)):
            return np.zeros_like(b)
    return x


def solve_sparse(a: Any, b: np.ndarray, x0: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Solve ``a x = b`` (sparse, a non-singular M-matrix ``I - P``); returns ``x`` and ``max |a x - b|``.

    Small systems by sparse LU; large ones (a factorisation of a two-robot lattice fills in badly) by
    BiCGSTAB from ``x0`` (sparse LU only when it does not reach :data:`RESIDUAL_TOL`).
    """
    from scipy.sparse.linalg import splu

    a = a.tocsr()
    m = a.shape[0]
    if m == 0:
        return np.zeros(0), 0.0
    x: np.ndarray | None = None
    if m > DIRECT_BELOW:
        x = _bicgstab(a, b, np.zeros(m) if x0 is None else x0.astype(np.float64, copy=True))
    if x is None or float(np.max(np.abs(a @ x - b))) > RESIDUAL_TOL:
        x = splu(a.tocsc()).solve(b)
    return x, float(np.max(np.abs(a @ x - b)))


def chain_probability(tab: SlipTables, theta: np.ndarray, move: np.ndarray, pick: np.ndarray,
                      start: int) -> ChainValue:
    """The probability that the Markov chain of a policy satisfies the objective, exactly.

    ``move[x]`` is the joint action at node ``x``, ``pick[x, j]`` the candidate (column of ``cand``) the
    memory chooses after joint displacement ``j``, ``start`` the start node. Qualitative part by graph
    analysis: the bottom strongly connected components of the chain reached from the start; those with an
    accepting node are won (probability 1: a finite chain visits every state of its bottom component
    infinitely often), the rejected steps and the other bottom components are lost. Then the probability
    of reaching a won component, by one sparse linear solve over the nodes that can reach one.
    """
    from scipy.sparse import coo_matrix, identity
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    n_nodes = tab.n
    if start < 0:
        return ChainValue(0.0, np.zeros(0, dtype=np.int64), 0.0, 0, -1, np.zeros(n_nodes))
    fail = n_nodes
    probs = joint_probs(theta, move, tab.n_agents)  # [N, K]
    k_out = probs.shape[1]
    chosen = chosen_nodes(tab, pick)
    dst = np.where(chosen >= 0, chosen, fail)
    keep = probs > 0.0
    src = np.repeat(np.arange(n_nodes), k_out).reshape(n_nodes, k_out)[keep]
    dd = dst[keep]
    pp = probs[keep]
    g = coo_matrix((np.ones(src.shape[0], dtype=bool), (src, dd)), shape=(n_nodes + 1, n_nodes + 1)).tocsr()
    reached = np.asarray(breadth_first_order(g, start, directed=True, return_predecessors=False))
    on = np.zeros(n_nodes + 1, dtype=bool)
    on[reached] = True
    sub = on[src]
    src, dd, pp = src[sub], dd[sub], pp[sub]
    g = coo_matrix((np.ones(src.shape[0], dtype=bool), (src, dd)), shape=(n_nodes + 1, n_nodes + 1)).tocsr()
    _, scc = connected_components(g, directed=True, connection="strong")
    scc = np.where(on, scc, -1)
    leaves = np.zeros(scc.max() + 1, dtype=bool)
    cross = scc[src] != scc[dd]
    leaves[scc[src[cross]]] = True
    acc = np.zeros(n_nodes + 1, dtype=bool)
    acc[:n_nodes] = tab.accepting
    bottom = on & ~leaves[np.maximum(scc, 0)]
    won_ids = np.unique(scc[bottom & acc])
    won = on & np.isin(scc, won_ids)
    won[fail] = False
    reached_nodes = reached[reached < n_nodes].astype(np.int64)
    if not won.any():
        return ChainValue(0.0, reached_nodes, 0.0, 0, start, np.zeros(n_nodes))
    # the nodes that can reach a won component (backwards over the chain's edges)
    can = won.copy()
    frontier = won.copy()
    while frontier.any():
        nxt = (g @ frontier.astype(np.int32)) > 0  # a successor can
        frontier = nxt & ~can & on
        can |= frontier
    maybe = can & ~won
    maybe[fail] = False
    value = np.where(won, 1.0, 0.0)
    residual = 0.0
    if maybe.any():
        pos = np.full(n_nodes + 1, -1, dtype=np.int64)
        ids = np.flatnonzero(maybe)
        pos[ids] = np.arange(ids.shape[0])
        rows = maybe[src]
        s2, d2, p2 = src[rows], dd[rows], pp[rows]
        inside = maybe[d2]
        m = ids.shape[0]
        a = identity(m, format="csr") - coo_matrix((p2[inside], (pos[s2[inside]], pos[d2[inside]])),
                                                   shape=(m, m)).tocsr()
        rhs = np.bincount(pos[s2[~inside]], weights=p2[~inside] * value[d2[~inside]], minlength=m)
        x, residual = solve_sparse(a, rhs)
        value[ids] = np.clip(x, 0.0, 1.0)
    return ChainValue(float(value[start]), reached_nodes, residual, int(won_ids.shape[0]), start,
                      value[:n_nodes], exact=not bool(maybe[start]))
