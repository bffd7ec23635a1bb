"""The exact probability that a run of a policy's induced Markov chain satisfies an LTL formula.

The chain (:class:`~ltlrl.verify.induced.InducedSystem` with slip > 0) is multiplied with a
limit-deterministic Büchi automaton of the formula (:func:`ltlrl.automata.to_semi_deterministic`), then,
as in Storm and PRISM, graph analysis decides the qualitative part and a sparse linear system the rest:

* **deterministic automaton** (the translation is deterministic, or the ``"deterministic"`` route):
  the product is a Markov chain; ``P(φ)`` is the probability of reaching a bottom strongly connected
  component (BSCC) of it that holds an accepting state (inside a BSCC every state is visited infinitely
  often with probability 1).
* **limit-deterministic automaton** (Courcoubetis–Yannakakis subset + breakpoint): the initial part is the
  subset construction (deterministic), so the chain times the initial part is again a Markov chain
  ``M × I``. A run reaches a BSCC ``B`` of ``M × I`` with probability 1; from there the formula holds with
  probability 0 or 1, the same on all of ``B`` (Lévy's 0-1 law: the probability given the present state
  is a martingale that visits every state of ``B`` again and again). It is 1 exactly when some transition
  inside ``B`` offers a jump into the deterministic part at a state from which the product ``M × D`` (a
  Markov chain too) reaches accepting BSCCs only — decided by graph analysis — because the automaton is
  good for MDPs: its best guess attains ``P(φ)``, and inside ``B`` waiting for that transition costs
  nothing. So ``P(φ)`` is again the probability of reaching the accepting BSCCs of a Markov chain.

In both cases the nodes that cannot reach an accepting BSCC have probability 0, those that cannot reach a
node of probability 0 have probability 1 (graph analysis: "almost surely" needs no arithmetic), and the
others solve ``(I - A) x = b`` (scipy's sparse LU; above :data:`LU_MAX_UNKNOWNS` unknowns BiCGSTAB with
an incomplete-LU preconditioner, the LU again if it stalls; the residual checked against
:data:`TOLERANCE`); chains
with at most :data:`EXACT_MAX_UNKNOWNS` unknowns are also solved in exact rationals (:mod:`fractions`).
A run that stops (a defect of the policy) fails. docs/verification.md has the worked example.

References
----------
C. Courcoubetis, M. Yannakakis. The complexity of probabilistic verification. J. ACM 42(4), 1995.
C. Baier, J.-P. Katoen. Principles of Model Checking, MIT Press 2008, §10.3 (BSCCs, Prob0/Prob1).
E. M. Hahn et al. Good-for-MDPs automata for probabilistic analysis and reinforcement learning. TACAS 2020.
"""

from __future__ import annotations

import math
from collections.abc import Sequence, Set
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph
from scipy.sparse.linalg import LinearOperator, bicgstab, spilu, spsolve

from ltlrl.automata import BuchiAutomaton
from ltlrl.automata.ldba import MAX_LDBA_STATES, _breakpoint_ldba, accepting_part, to_semi_deterministic
from ltlrl.errors import InconsistencyError, LtlrlError
from ltlrl.verify.induced import InducedSystem

__all__ = [
    "EXACT_MAX_UNKNOWNS",
    "LU_MAX_UNKNOWNS",
    "MAX_PRODUCT_NODES",
    "ROUTES",
    "TOLERANCE",
    "Chain",
    "Solved",
    "chain_of",
    "formula_probability",
    "most_probable_path",
]

#: Largest accepted residual ``max |(I - A) x - b|`` of the float solve (else iterative refinement, then
#: an :class:`~ltlrl.errors.InconsistencyError`).
TOLERANCE = 1e-9

#: Systems with more unknowns are solved by ILU-preconditioned BiCGSTAB first (sparse LU below).
LU_MAX_UNKNOWNS = 200_000

#: Systems with at most this many unknowns are also solved in exact rationals.
EXACT_MAX_UNKNOWNS = 150

#: Cap on the nodes of a product of the chain with an automaton (a clear error beyond it).
MAX_PRODUCT_NODES = 200_000_000

#: The automaton routes: ``auto`` (the limit-deterministic automaton, which is the translation itself
#: when that is deterministic), ``deterministic`` (needs a deterministic translation: the plain product),
#: ``breakpoint`` (the subset + breakpoint construction even for a deterministic automaton; tests).
ROUTES = ("auto", "deterministic", "breakpoint")


@dataclass(frozen=True, eq=False)
class Chain:
    """An induced Markov chain as arrays, with a virtual start node.

    Nodes ``0 .. n-1`` are the induced states; node ``n`` (``start``) is a virtual node with one edge, of
    probability 1, to node 0 carrying the initial letter ``L_0`` — so that the automaton reads ``L_0`` on
    an edge like every other letter. Edges of node ``v`` are ``ptr[v]:ptr[v+1]`` of ``dst``, ``bits``
    (label bits of the step) and ``prob``. A node without edges is a place where the policy cannot go on.
    """

    ptr: np.ndarray
    dst: np.ndarray
    bits: np.ndarray
    prob: np.ndarray
    aps: tuple[str, ...]

    @property
    def n(self) -> int:
        """Number of induced states (the virtual start not counted)."""
        return len(self.ptr) - 2

    @property
    def start(self) -> int:
        """The virtual start node."""
        return len(self.ptr) - 2

    @property
    def n_transitions(self) -> int:
        """Number of transitions between induced states."""
        return len(self.dst) - 1


def chain_of(system: InducedSystem) -> Chain:
    """The arrays of ``system`` (any system: slip 0 gives a chain of probability-1 edges)."""
    edges = getattr(system, "edges", None)
    if edges is not None:  # the explorer's own CSR arrays: the same edges in the same order
        e_ptr, e_dst, e_bits, e_prob = edges
        m = len(e_dst)
        ptr = np.append(e_ptr, m + 1).astype(np.int64)
        return Chain(
            ptr,
            np.append(e_dst, 0).astype(np.int64),
            np.append(e_bits, system.init_label).astype(np.int64),
            np.append(e_prob, 1.0).astype(np.float64),
            tuple(system.world.aps),
        )
    succ = system.succ
    deg = np.fromiter((len(s) for s in succ), dtype=np.int64, count=len(succ))
    m = int(deg.sum())
    flat = np.fromiter((v for s in succ for e in s for v in e), dtype=np.float64, count=3 * m).reshape(m, 3)
    ptr = np.zeros(len(succ) + 2, dtype=np.int64)
    np.cumsum(deg, out=ptr[1 : len(succ) + 1])
    ptr[-1] = m + 1
    dst = np.append(flat[:, 0].astype(np.int64), 0)
    bits = np.append(flat[:, 1].astype(np.int64), system.init_label)
    prob = np.append(flat[:, 2], 1.0)
    return Chain(ptr, dst, bits, prob, tuple(system.world.aps))


@dataclass(frozen=True, eq=False)
class _Product:
    """A Markov chain over product nodes ``(x, q)``; node ``dead`` (last) absorbs the runs that fail."""

    xs: np.ndarray
    qs: np.ndarray
    matrix: sp.csr_matrix  # probabilities, the dead node has a self-loop
    edge_x: np.ndarray  # per stored edge (CSR order): the chain node arrived at
    edge_k: np.ndarray  # per stored edge: the letter class read
    edge_q: np.ndarray  # per stored edge: the automaton state it leaves

    @property
    def dead(self) -> int:
        return len(self.xs)


@dataclass(frozen=True, eq=False)
class Solved:
    """The probability of one formula on one chain, with how it was obtained.

    ``value`` is P(φ) from the start; ``exact`` the same as a fraction when the rational solve ran;
    ``qualitative`` is ``"zero"``, ``"one"`` (decided by graph analysis alone) or ``"between"``.
    """

    value: float
    exact: Fraction | None
    qualitative: str
    route: str
    residual: float
    unknowns: int
    product_states: int
    product_transitions: int
    automaton_states: int
    _product: _Product | None = field(default=None, repr=False)
    _accepting_bscc: np.ndarray | None = field(default=None, repr=False)
    _zero: np.ndarray | None = field(default=None, repr=False)
    _one: np.ndarray | None = field(default=None, repr=False)

    def chain_classes(self, n: int) -> np.ndarray:
        """Per induced state (``0 .. n-1``): 1 when every product node over it has probability 1, 0 when
        every one has probability 0, -1 otherwise or when none is reachable (the picture's colours)."""
        out = np.full(n, -1, dtype=np.int64)
        prod = self._product
        if prod is None or self._zero is None or self._one is None:
            return out
        real = prod.xs < n
        xs = prod.xs[real]
        zero = self._zero[: len(prod.xs)][real]
        one = self._one[: len(prod.xs)][real]
        seen = np.zeros(n, dtype=bool)
        all_zero = np.ones(n, dtype=bool)
        all_one = np.ones(n, dtype=bool)
        seen[xs] = True
        np.logical_and.at(all_zero, xs, zero)
        np.logical_and.at(all_one, xs, one)
        out[seen & all_one] = 1
        out[seen & all_zero] = 0
        return out


def _letter_classes(chain: Chain, aut: BuchiAutomaton) -> tuple[np.ndarray, list[int]]:
    """Per edge the index of its letter among the distinct letters (as ``aut`` codes them)."""
    uniq, inverse = np.unique(chain.bits, return_inverse=True)
    codes = []
    for b in uniq.tolist():
        codes.append(aut.letter_index(frozenset(ap for j, ap in enumerate(chain.aps) if b >> j & 1)))
    return inverse.astype(np.int64), codes


def _gather(ptr: np.ndarray, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The edge indices of ``nodes`` (concatenated, in order) and each node's degree."""
    start = ptr[nodes]
    deg = ptr[nodes + 1] - start
    total = int(deg.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64), deg
    offs = np.repeat(start - np.concatenate(([0], np.cumsum(deg)[:-1])), deg)
    return offs + np.arange(total, dtype=np.int64), deg


def _explore(
    chain: Chain,
    kidx: np.ndarray,
    delta: np.ndarray,
    start_x: np.ndarray,
    start_q: np.ndarray,
    *,
    max_nodes: int,
) -> _Product:
    """The reachable product of ``chain`` with a deterministic table ``delta[q, k]`` (-1: no successor)."""
    nq = delta.shape[0]
    nx = len(chain.ptr) - 1
    if nx * nq > max_nodes:
        raise LtlrlError(
            f"the product of the induced chain ({nx - 1} states) with the automaton ({nq} "
            f"states) may have {nx * nq:,} nodes, more than the limit {max_nodes:,}"
        )
    ids = np.full(nx * nq, -1, dtype=np.int32 if nx * nq < 2**31 - 1 else np.int64)
    keys = np.unique(start_x * nq + start_q)
    ids[keys] = np.arange(len(keys))
    order = [keys]
    count = len(keys)
    frontier = keys
    while len(frontier):
        e, deg = _gather(chain.ptr, frontier // nq)
        q2 = delta[np.repeat(frontier % nq, deg), kidx[e]]
        ok = q2 >= 0
        k2 = chain.dst[e[ok]] * nq + q2[ok]
        new = np.unique(k2[ids[k2] < 0])
        ids[new] = np.arange(count, count + len(new))
        count += len(new)
        order.append(new)
        frontier = new
    allkeys = np.concatenate(order)
    n = len(allkeys)
    xs, qs = allkeys // nq, allkeys % nq
    e, deg = _gather(chain.ptr, xs)
    q_from = np.repeat(qs, deg)
    q2 = delta[q_from, kidx[e]]
    x2 = chain.dst[e]
    dst = np.where(q2 >= 0, ids[x2 * nq + np.maximum(q2, 0)], n)
    src = np.repeat(np.arange(n, dtype=np.int64), deg)
    prob = chain.prob[e]
    stops = np.flatnonzero(deg == 0)  # the policy cannot go on: the run fails
    src = np.concatenate((src, stops, [n]))
    dst = np.concatenate((dst, np.full(len(stops), n), [n]))
    prob = np.concatenate((prob, np.ones(len(stops)), [1.0]))
    edge_x = np.concatenate((x2, np.full(len(stops), -1), [-1]))
    edge_k = np.concatenate((kidx[e], np.full(len(stops), -1), [-1]))
    edge_q = np.concatenate((q_from, qs[stops], [-1]))
    order_e = np.argsort(src, kind="stable")
    matrix = sp.csr_matrix(
        (prob[order_e], dst[order_e], np.searchsorted(src[order_e], np.arange(n + 2))), shape=(n + 1, n + 1)
    )
    return _Product(xs, qs, matrix, edge_x[order_e], edge_k[order_e], edge_q[order_e])


def _bottom(matrix: sp.csr_matrix) -> tuple[np.ndarray, np.ndarray]:
    """Component id per node and, per component, whether it is bottom (no edge leaves it)."""
    canon = matrix.copy()
    canon.sum_duplicates()  # csgraph may loop forever on a row with a repeated column
    n_comp, comp = csgraph.connected_components(canon, directed=True, connection="strong")
    coo = matrix.tocoo()
    leaves = comp[coo.row] != comp[coo.col]
    bottom = np.ones(n_comp, dtype=bool)
    bottom[comp[coo.row[leaves]]] = False
    return comp, bottom


def _backward(matrix_t: sp.csr_matrix, seeds: np.ndarray) -> np.ndarray:
    """Mask of the nodes that can reach a seed (``matrix_t`` is the transposed adjacency, CSR)."""
    seen = seeds.copy()
    frontier = np.flatnonzero(seeds)
    ptr, idx = matrix_t.indptr, matrix_t.indices
    while len(frontier):
        e, _deg = _gather(ptr, frontier)
        nb = idx[e]
        nb = np.unique(nb[~seen[nb]])
        seen[nb] = True
        frontier = nb
    return seen


def _exact(matrix: sp.csr_matrix, maybe: np.ndarray, one: np.ndarray, start: int) -> Fraction | None:
    """The reachability value of ``start`` in exact rationals (None when the floats are not decimals)."""
    index = {int(v): k for k, v in enumerate(np.flatnonzero(maybe))}
    rows: list[dict[int, Fraction]] = []
    rhs: list[Fraction] = []
    for v in index:
        lo, hi = matrix.indptr[v], matrix.indptr[v + 1]
        row: dict[int, Fraction] = {index[v]: Fraction(1)}
        b = Fraction(0)
        total = Fraction(0)
        for w, p in zip(matrix.indices[lo:hi].tolist(), matrix.data[lo:hi].tolist(), strict=True):
            f = Fraction(p).limit_denominator(10**12)
            if abs(float(f) - p) > 1e-15:
                return None
            total += f
            if one[w]:
                b += f
            elif maybe[w]:
                k = index[w]
                row[k] = row.get(k, Fraction(0)) - f
        if total != 1:
            return None
        rows.append(row)
        rhs.append(b)
    n = len(rows)
    for c in range(n):  # Gauss-Jordan on sparse rows (the system is non-singular)
        piv = next(r for r in range(c, n) if rows[r].get(c, 0) != 0)
        rows[c], rows[piv] = rows[piv], rows[c]
        rhs[c], rhs[piv] = rhs[piv], rhs[c]
        inv = 1 / rows[c][c]
        rows[c] = {k: v * inv for k, v in rows[c].items()}
        rhs[c] *= inv
        for r in range(n):
            if r != c:
                factor = rows[r].get(c)
                if factor:
                    for k, val in rows[c].items():
                        nv = rows[r].get(k, Fraction(0)) - factor * val
                        if nv:
                            rows[r][k] = nv
                        else:
                            rows[r].pop(k, None)
                    rhs[r] -= factor * rhs[c]
    k0 = index.get(start)
    return rhs[k0] if k0 is not None else None


def _reach(
    prod: _Product, target: np.ndarray, start: int, *, exact_max: int
) -> tuple[float, Fraction | None, str, float, int, np.ndarray, np.ndarray]:
    """P(reach ``target``) from ``start``: Prob0/Prob1 by graph analysis, then a sparse solve."""
    mt = prod.matrix.T.tocsr()
    can = _backward(mt, target)
    zero = ~can
    one = ~_backward(mt, zero)
    if zero[start]:
        return 0.0, Fraction(0), "zero", 0.0, 0, zero, one
    if one[start]:
        return 1.0, Fraction(1), "one", 0.0, 0, zero, one
    maybe = ~(zero | one)
    idx = np.flatnonzero(maybe)
    sub = prod.matrix[idx]
    a = sub[:, idx]
    b = np.asarray(sub[:, np.flatnonzero(one)].sum(axis=1)).ravel()
    lhs = (sp.identity(len(idx), format="csc") - a).tocsc()
    x, res = _solve(lhs, b)
    if not res <= TOLERANCE:
        raise InconsistencyError(
            f"the linear system of the probability ({len(idx)} unknowns) was solved "
            f"with residual {res:.3g}, above the tolerance {TOLERANCE:g}"
        )
    k0 = int(np.searchsorted(idx, start))
    value = float(min(1.0, max(0.0, x[k0])))
    exact = None
    if len(idx) <= exact_max:
        exact = _exact(prod.matrix, maybe, one, start)
        if exact is not None and abs(float(exact) - value) > TOLERANCE:
            raise InconsistencyError(
                f"the probability solved in floats ({value!r}) and in exact rationals "
                f"({exact}) differ by more than {TOLERANCE:g}"
            )
    return value, exact, "between", res, len(idx), zero, one


def _lu(lhs: sp.csc_matrix, b: np.ndarray) -> tuple[np.ndarray, float]:
    """Sparse LU (SuperLU) with up to three steps of iterative refinement."""
    x = np.atleast_1d(spsolve(lhs, b))
    res = float(np.max(np.abs(lhs @ x - b))) if len(b) else 0.0
    for _ in range(3):
        if res <= TOLERANCE * 1e-3:
            break
        x = x + np.atleast_1d(spsolve(lhs, b - lhs @ x))
        res = float(np.max(np.abs(lhs @ x - b)))
    return x, res


def _solve(lhs: sp.csc_matrix, b: np.ndarray) -> tuple[np.ndarray, float]:
    """``x`` with ``lhs x = b`` and its residual: sparse LU up to :data:`LU_MAX_UNKNOWNS` unknowns, beyond
    (where the LU's fill-in grows faster than linear) BiCGSTAB preconditioned with an incomplete LU; the
    LU again when that does not reach the tolerance."""
    if len(b) > LU_MAX_UNKNOWNS:
        try:
            ilu = spilu(lhs, drop_tol=1e-3, fill_factor=10)
            pre = LinearOperator(lhs.shape, matvec=ilu.solve)
            x, _info = bicgstab(lhs, b, M=pre, rtol=1e-13, atol=TOLERANCE * 1e-4, maxiter=1000)
            res = float(np.max(np.abs(lhs @ x - b)))
            if res <= TOLERANCE * 1e-2:
                return x, res
        except (RuntimeError, MemoryError):  # a singular incomplete factor: the complete one below
            pass
    return _lu(lhs, b)


def _table(
    aut: BuchiAutomaton, states: Sequence[int], codes: list[int], inside: Set[int], renum: dict[int, int]
) -> tuple[np.ndarray, list[list[tuple[int, ...]]]]:
    """``delta[i, k]`` (successor inside ``inside``, renumbered; -1 none) and the others per (i, k)."""
    rows = aut.successor_rows()
    delta = np.full((len(states), len(codes)), -1, dtype=np.int64)
    other: list[list[tuple[int, ...]]] = []
    for i, q in enumerate(states):
        row = rows[q]
        o = []
        for k, c in enumerate(codes):
            succ = row[c]
            mine = [s for s in succ if s in inside]
            if len(mine) > 1:
                raise InconsistencyError(
                    f"the automaton part meant to be deterministic has several successors "
                    f"of state {q} on one letter: {mine}"
                )
            if mine:
                delta[i, k] = renum[mine[0]]
            o.append(tuple(s for s in succ if s not in inside))
        other.append(o)
    return delta, other


def formula_probability(
    chain: Chain,
    aut: BuchiAutomaton,
    *,
    route: str = "auto",
    max_automaton_states: int = MAX_LDBA_STATES,
    max_product_nodes: int = MAX_PRODUCT_NODES,
    exact_max: int = EXACT_MAX_UNKNOWNS,
) -> Solved:
    """P(a run of ``chain`` satisfies the language of ``aut``), exactly (see the module docstring).

    Parameters
    ----------
    chain : Chain
        From :func:`chain_of`.
    aut : BuchiAutomaton
        A Büchi automaton of the formula (any: it is made limit-deterministic here).
    route : {"auto", "deterministic", "breakpoint"}
        See :data:`ROUTES`.
    max_automaton_states : int
        Cap on the limit-deterministic automaton (:class:`~ltlrl.errors.AutomatonTooLarge` beyond it).
    max_product_nodes : int
        Cap on the product's node space.
    exact_max : int
        The rational solve runs when the linear system has at most this many unknowns.

    Raises
    ------
    AutomatonTooLarge, LtlrlError
        Beyond the caps (bad input: exit 2 in the CLI).
    InconsistencyError
        When the float and the rational solve disagree, or the residual is too large.
    """
    if route not in ROUTES:
        raise ValueError(f"route must be one of {ROUTES}, got {route!r}")
    if route == "deterministic":
        if not aut.is_deterministic():
            raise ValueError("route 'deterministic' needs a deterministic automaton")
        ldba = aut
    elif route == "breakpoint":
        ldba = _breakpoint_ldba(aut, max_states=max_automaton_states)
    else:
        ldba = to_semi_deterministic(aut, max_states=max_automaton_states)
    kidx, codes = _letter_classes(chain, ldba)
    start = chain.start
    if ldba.is_deterministic():
        states = list(range(ldba.n_states))
        delta, _ = _table(ldba, states, codes, set(states), {q: q for q in states})
        prod = _explore(
            chain, kidx, delta, np.array([start]), np.array([ldba.initial]), max_nodes=max_product_nodes
        )
        comp, bottom = _bottom(prod.matrix)
        acc = np.zeros(len(bottom), dtype=bool)
        acc[comp[:-1][np.isin(prod.qs, list(ldba.accepting))]] = True
        used = "deterministic product"
    else:
        det = accepting_part(ldba)
        init_states = [q for q in range(ldba.n_states) if q not in det]
        det_states = sorted(det)
        renum_i = {q: i for i, q in enumerate(init_states)}
        renum_d = {q: i for i, q in enumerate(det_states)}
        delta_i, jumps = _table(ldba, init_states, codes, set(init_states), renum_i)
        delta_d, escape = _table(ldba, det_states, codes, det, renum_d)
        if any(any(o) for o in escape):  # pragma: no cover - no edge leaves the accepting part
            raise InconsistencyError(
                "an edge leaves the deterministic part of the limit-deterministic automaton"
            )
        prod = _explore(
            chain,
            kidx,
            delta_i,
            np.array([start]),
            np.array([renum_i[ldba.initial]]),
            max_nodes=max_product_nodes,
        )
        comp, bottom = _bottom(prod.matrix)
        # candidate jumps: edges inside bottom components, into the deterministic part
        m = prod.matrix
        src = np.repeat(np.arange(m.shape[0]), np.diff(m.indptr))
        inside = (comp[src] == comp[m.indices]) & bottom[comp[src]] & (m.indices != prod.dead)
        cand_e, cand_x, cand_d = [], [], []
        for e in np.flatnonzero(inside).tolist():
            for j in jumps[int(prod.edge_q[e])][int(prod.edge_k[e])]:
                cand_e.append(e)
                cand_x.append(int(prod.edge_x[e]))
                cand_d.append(renum_d[j])
        acc = np.zeros(len(bottom), dtype=bool)
        if cand_e:
            dprod = _explore(
                chain, kidx, delta_d, np.array(cand_x), np.array(cand_d), max_nodes=max_product_nodes
            )
            dcomp, dbottom = _bottom(dprod.matrix)
            dgood = np.zeros(len(dbottom), dtype=bool)
            accepting_d = [renum_d[q] for q in ldba.accepting]
            dgood[dcomp[:-1][np.isin(dprod.qs, accepting_d)]] = True
            bad_node = dbottom[dcomp] & ~dgood[dcomp]
            sure = ~_backward(dprod.matrix.T.tocsr(), bad_node)  # reaches accepting BSCCs only
            nqd = len(det_states)
            key = dprod.xs * nqd + dprod.qs
            order = np.argsort(key)
            pos = np.searchsorted(key[order], np.array(cand_x) * nqd + np.array(cand_d))
            ok = sure[order[pos]]
            acc[comp[src[np.array(cand_e)[ok]]]] = True
        used = "limit-deterministic product (subset + breakpoint)"
        if route == "breakpoint":
            used += ", forced"
    target = acc[comp] & bottom[comp]
    target[prod.dead] = False
    value, exact, qual, res, unknowns, zero, one = _reach(prod, target, 0, exact_max=exact_max)
    return Solved(
        value=value,
        exact=exact,
        qualitative=qual,
        route=used,
        residual=res,
        unknowns=unknowns,
        product_states=len(prod.xs),
        product_transitions=int(prod.matrix.nnz) - 1,
        automaton_states=ldba.n_states,
        _product=prod,
        _accepting_bscc=target,
        _zero=zero,
        _one=one,
    )


def most_probable_path(solved: Solved) -> tuple[list[int], list[int], float, str] | None:
    """The most probable run prefix into failure: to the first step after which the run fails for sure
    (it stops, or the automaton has no successor) or into a bottom component where the formula fails with
    probability 1 — Dijkstra on ``-log p``.

    Returns ``(chain nodes, automaton states, probability, how)`` with ``how`` one of ``"dead"`` (the last
    step kills the run) and ``"bottom"`` (the last node enters a failing bottom component); None when no
    run fails. The virtual start is left out; for ``"dead"`` the last chain node is the one the failing
    step arrives at (None-free: for a policy that cannot go on, the node where it stops).
    """
    prod = solved._product
    if prod is None or solved._zero is None or solved.qualitative == "one":
        return None
    n = prod.dead
    m = prod.matrix
    src = np.repeat(np.arange(m.shape[0]), np.diff(m.indptr))
    dst = m.indices.astype(np.int64).copy()
    into_dead = np.flatnonzero((dst == n) & (src != n))
    dst[into_dead] = n + 1 + np.arange(len(into_dead))  # one ✗ node per failing step
    keep = src != n
    size = n + 1 + len(into_dead)
    g = sp.csr_matrix((m.data[keep], (src[keep], dst[keep])), shape=(size, size))  # duplicates summed
    g.data = np.maximum(-np.log(np.maximum(g.data, 1e-300)), 1e-300)  # csgraph ignores explicit zeros
    comp, bottom = _bottom(m)
    failing = np.zeros(size, dtype=bool)
    failing[:n] = (bottom[comp] & solved._zero)[:n]
    failing[n + 1 :] = True
    dist, pred = csgraph.dijkstra(g, directed=True, indices=0, return_predecessors=True)
    dist = np.where(failing, dist, np.inf)
    goal = int(np.argmin(dist))
    if not np.isfinite(dist[goal]):  # pragma: no cover - a failing bottom component is reachable
        return None
    path = [goal]
    while path[-1] != 0:
        path.append(int(pred[path[-1]]))
    path.reverse()
    prob = float(math.exp(-dist[goal])) if dist[goal] > 1e-200 else 1.0
    how = "dead" if goal > n else "bottom"
    nodes = [v for v in path[1:] if v < n]  # leave out the virtual start and the ✗ node
    xs = [int(prod.xs[v]) for v in nodes]
    qs = [int(prod.qs[v]) for v in nodes]
    if how == "dead":
        x2 = int(prod.edge_x[into_dead[goal - n - 1]])
        if x2 >= 0:  # the step exists (a letter the automaton cannot read); else the run stops at xs[-1]
            xs.append(x2)
            qs.append(-1)
    return xs, qs, prob, how
