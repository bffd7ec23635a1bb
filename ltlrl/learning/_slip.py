"""Learning under slip: maximise the probability that the task holds and no forbidden proposition ever
does (the *probability* objective, the default when ``slip > 0``).

Model-based reinforcement learning on the product with a limit-deterministic automaton (docs/learning.md,
"Learning under slip", says why this and not model-free Q-learning):

1. **Samples.** The robots act in the simulator (:meth:`ltlrl.envs.GridWorld.step`) from the start, in
   episodes, following the current greedy policy with ``epsilon`` random actions. From every step of an
   agent in a cell whose four neighbours are distinct cells the learner reads which displacement happened
   (up, down, left, right or none) and counts it per action: ``counts[a, d]``. It knows the map (which cell
   a displacement leads to) but not the slip: the estimate ``theta[a, d]`` is the count frequencies
   (a pseudo-count on the intended displacement before any sample).
2. **Solve the estimated model.** The objective is the accepting-visit reward of Bozkurt et al. (2020):
   reward ``1 - gamma_b`` and discount ``gamma_b`` on accepting product states, no discount elsewhere; its
   optimal policies maximise the probability of visiting accepting states infinitely often as ``gamma_b
   -> 1`` (:data:`ACCEPT_DISCOUNT` = 0.999 by default). Solved by policy iteration with exact sparse
   evaluations (states that cannot reach an accepting state under the policy are worth 0: values are the
   least fixed point, the policy's true values; no switch without a strict improvement), warm-started from
   the previous round's policy.
3. **The exact check.** The greedy policy's probability on the *true* model (the environment's known slip
   dynamics) by :func:`ltlrl.learning._slip_product.chain_probability` — graph analysis of the induced
   Markov chain, then one sparse linear solve; not sampled. Its value on the estimated model is computed
   the same way.
4. **Stop** once the estimate predicts the policy (``|P_model - P_true| <= MODEL_TOL``) and the exact
   probability did not change by more than ``STABLE_TOL`` since the previous round (rounds after ``1000,
   2000, 4000, ...`` steps; every 1000 steps on a small product, where a round costs less than a few
   hundred steps), or when the budget runs out. The best policy by exact probability is kept.

References
----------
A. K. Bozkurt, Y. Wang, M. M. Zavlanos, M. Pajic. Control synthesis from linear temporal logic
specifications using model-free reinforcement learning. ICRA 2020. E. M. Hahn, M. Perez, S. Schewe,
F. Somenzi, A. Trivedi, D. Wojtczak. Omega-regular objectives in model-free reinforcement learning. TACAS
2019. S. Sickert, J. Esparza, S. Jaax, J. Křetínský. Limit-deterministic Büchi automata for linear temporal
logic. CAV 2016. M. Kearns, S. Singh. Near-optimal reinforcement learning in polynomial time. Machine
Learning 49 (2002) (model-based learning with a known/unknown split). M. L. Puterman. Markov decision
processes, Wiley 1994, ch. 7 (positive models: the optimal value is the least fixed point).
"""

from __future__ import annotations

import functools
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ltlrl import _interrupts
from ltlrl.automata.buchi import BuchiAutomaton
from ltlrl.envs.grid import ACTIONS
from ltlrl.envs.world import GridWorld
from ltlrl.errors import LtlrlError
from ltlrl.learning._slip_product import (
    D,
    SlipTables,
    build_tables,
    chain_probability,
    chosen_nodes,
    joint_probs,
    solve_sparse,
    true_theta,
)
from ltlrl.ltl import Formula, with_invariants

__all__ = ["ACCEPT_DISCOUNT", "CHECK_MARGIN", "MODEL_TOL", "STABLE_TOL", "SlipOutcome", "check_passes",
           "estimate_theta", "likely_run", "make_policy", "objective_automaton", "objective_formula",
           "run_probability", "solve_model"]

log = logging.getLogger(__name__)

#: ``gamma_b``: the discount (and ``1 - gamma_b`` the reward) on accepting product states.
ACCEPT_DISCOUNT = 0.999

#: Stop when the estimated model's probability of the policy is within this of the exact one ...
MODEL_TOL = 0.01

#: ... and the exact probability moved less than this since the previous round.
STABLE_TOL = 1e-3

#: Environment steps before the first round; the rounds then double.
FIRST_ROUND = 1000

#: Products with at most this many (node, joint action) pairs are checked every SMALL_ROUND steps.
SMALL_PRODUCT = 20_000
SMALL_ROUND = 1000

#: Exploration rate of the behaviour policy (random primitive actions).
EPSILON = 0.2

#: Most (product state, joint outcome) pairs the learner tabulates.
MAX_PAIRS = 20_000_000

#: The check compares ``P - CHECK_MARGIN`` with the threshold when ``P`` comes from a linear solve (its
#: rounding error is far below; the verifier compares exact rationals on small chains).
CHECK_MARGIN = 1e-9

#: A switch in policy iteration needs this much improvement.
IMPROVE_TOL = 1e-12


def check_passes(probability: float, *, exact: bool, threshold: float | None) -> bool:
    """The learner's check: the exact probability is positive (no threshold) or at least ``threshold``, less
    :data:`CHECK_MARGIN` when it comes from a linear solve (``exact`` False).

    Examples
    --------
    >>> check_passes(0.9, exact=False, threshold=0.9), check_passes(1.0, exact=True, threshold=1.0)
    (False, True)
    """
    if threshold is None:
        return probability > 0.0
    return (probability if exact else probability - CHECK_MARGIN) >= threshold


def objective_formula(formula: Formula, forbidden: tuple[str, ...]) -> Formula:
    """``formula & G !p`` for every forbidden ``p`` not already a conjunct ``G !p``.

    Examples
    --------
    >>> from ltlrl.ltl import parse, to_string
    >>> to_string(objective_formula(parse("F g & G !obs"), ("collision", "obs")))
    'F g & G !obs & G !collision'
    """
    return with_invariants(formula, forbidden)


@functools.lru_cache(maxsize=32)
def objective_automaton(formula: Formula, forbidden: tuple[str, ...]) -> BuchiAutomaton:
    """The limit-deterministic automaton of :func:`objective_formula` (cached: automata are immutable and a
    benchmark or a sweep learns the same task many times)."""
    from ltlrl.automata import to_semi_deterministic, translate

    return to_semi_deterministic(translate(objective_formula(formula, forbidden)))


# ---------------------------------------------------------------------------------------------------------
# solving the estimated model: policy iteration on the accepting-visit reward


def _q_values(tab: SlipTables, theta: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``float64[N, 5**n]``: ``sum_j p(j | a) w[x, j]`` for every joint action ``a`` (one contraction per
    agent with ``theta``, the same for every node)."""
    n = tab.n_agents
    x = w.reshape((tab.n,) + (D,) * n)  # axis 1 + (n - 1 - i) is agent i
    for i in range(n):
        axis = n - i
        xi = np.moveaxis(x, axis, -1)  # [..., d]
        out = np.zeros(xi.shape)
        for d in range(D):  # elementwise, no BLAS (its threads contend on a busy machine)
            out += xi[..., d, None] * theta[:, d]
        x = np.moveaxis(out, -1, axis)
    return x.reshape(tab.n, -1)


def _outcome_values(tab: SlipTables, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(w[N, K], pick[N, K])``: the best candidate's value per joint outcome (0 when rejected)."""
    if tab.cand.shape[2] == 1:
        c = tab.cand[:, :, 0]
        return np.where(c >= 0, v[np.maximum(c, 0)], 0.0), np.zeros(c.shape, dtype=np.int64)
    vv = np.where(tab.cand >= 0, v[np.maximum(tab.cand, 0)], -1.0)
    pick = np.argmax(vv, axis=2)
    w = np.take_along_axis(vv, pick[:, :, None], axis=2)[:, :, 0]
    return np.maximum(w, 0.0), pick


def _evaluate(tab: SlipTables, theta: np.ndarray, move: np.ndarray, pick: np.ndarray,
              gamma_b: float, guess: np.ndarray | None = None) -> np.ndarray:
    """The accepting-visit value of a policy: ``v = r + Gamma P v`` on the nodes that can reach an accepting
    node under it, 0 elsewhere."""
    from scipy.sparse import coo_matrix, identity
    n_nodes = tab.n
    probs = joint_probs(theta, move, tab.n_agents)
    chosen = chosen_nodes(tab, pick)
    keep = (probs > 0.0) & (chosen >= 0)
    src = np.nonzero(keep)[0]
    dst = chosen[keep]
    p = probs[keep]
    g = coo_matrix((np.ones(src.shape[0], dtype=bool), (src, dst)), shape=(n_nodes, n_nodes)).tocsr()
    can = tab.accepting.copy()
    frontier = can.copy()
    while frontier.any():
        nxt = (g @ frontier.astype(np.int32)) > 0
        frontier = nxt & ~can
        can |= frontier
    v = np.zeros(n_nodes)
    ids = np.flatnonzero(can)
    if not ids.shape[0]:
        return v
    pos = np.full(n_nodes, -1, dtype=np.int64)
    pos[ids] = np.arange(ids.shape[0])
    gam = np.where(tab.accepting, gamma_b, 1.0)
    inside = can[src] & can[dst]
    m = ids.shape[0]
    a = identity(m, format="csr") - coo_matrix(
        (gam[src[inside]] * p[inside], (pos[src[inside]], pos[dst[inside]])), shape=(m, m)).tocsr()
    r = np.where(tab.accepting[ids], 1.0 - gamma_b, 0.0)
    v[ids], _res = solve_sparse(a, r, None if guess is None else guess[ids])
    return v


def _stays(n_agents: int) -> np.ndarray:
    stay = ACTIONS.index("stay")
    moves = np.arange(D ** n_agents)
    out = np.zeros(moves.shape[0], dtype=np.int64)
    for i in range(n_agents):
        out += ((moves // D ** i) % D == stay).astype(np.int64)
    return out


def solve_model(tab: SlipTables, theta: np.ndarray, *, gamma_b: float, move: np.ndarray | None = None,
                value: np.ndarray | None = None, max_iterations: int = 200
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Policy iteration on the accepting-visit objective of the model ``theta``.

    Returns ``(move[N], pick[N, K], value[N], iterations)``; ties go to the current action, then to the
    joint action in which most agents stay.
    """
    n_nodes = tab.n
    stays = _stays(tab.n_agents)
    gam = np.where(tab.accepting, gamma_b, 1.0)
    r = np.where(tab.accepting, 1.0 - gamma_b, 0.0)
    if move is None:
        move = np.full(n_nodes, int(np.argmax(stays)), dtype=np.int64)
    v = np.zeros(n_nodes) if value is None else value
    _, pick = _outcome_values(tab, v)
    it = 0
    for it in range(1, max_iterations + 1):  # noqa: B007 - reported
        v = _evaluate(tab, theta, move, pick, gamma_b, v)
        w, new_pick = _outcome_values(tab, v)
        q = r[:, None] + gam[:, None] * _q_values(tab, theta, w)
        cur = q[np.arange(n_nodes), move]
        best = q.max(axis=1)
        better = best > cur + IMPROVE_TOL * np.maximum(1.0, np.abs(cur))
        # the memory too: switch a pick only for a strictly better candidate
        if tab.cand.shape[2] == 1:
            pick_better = np.zeros(pick.shape, dtype=bool)
        else:
            vv = np.where(tab.cand >= 0, v[np.maximum(tab.cand, 0)], -1.0)
            old = np.take_along_axis(vv, pick[:, :, None], axis=2)[:, :, 0]
            newv = np.take_along_axis(vv, new_pick[:, :, None], axis=2)[:, :, 0]
            pick_better = newv > old + IMPROVE_TOL
        if not better.any() and not pick_better.any():
            break
        pick = np.where(pick_better, new_pick, pick)
        if better.any():
            top = q >= (best - IMPROVE_TOL * np.maximum(1.0, np.abs(best)))[:, None]
            choice = np.argmax(np.where(top, stays[None, :], -1), axis=1)
            move = np.where(better, choice, move)
    return move, pick, v, it


# ---------------------------------------------------------------------------------------------------------
# the learning loop


@dataclass
class SlipOutcome:
    """What :func:`run_probability` hands back to :func:`ltlrl.learning.learn`."""

    tables: SlipTables
    move: np.ndarray
    pick: np.ndarray
    start: int
    probability: float
    model_probability: float
    exact: bool
    reached: np.ndarray
    residual: float
    steps: int
    episodes: int
    rounds: int
    stop: str
    interrupted: bool
    theta: np.ndarray
    counts: np.ndarray
    history: list[dict[str, Any]] = field(default_factory=list)
    best_step: int = 0
    returns: list[float] = field(default_factory=list)
    ep_steps: list[int] = field(default_factory=list)
    ep_accepting: list[int] = field(default_factory=list)
    ep_end: list[int] = field(default_factory=list)
    values: np.ndarray | None = None  # the exact check's per-node probabilities of (move, pick)


def estimate_theta(seen: np.ndarray, *, iterations: int = 200, init: np.ndarray | None = None) -> np.ndarray:
    """The maximum-likelihood displacement distribution of each action from censored samples (EM).

    ``seen[a, mask]`` counts the steps of action ``a`` whose next cell is reached by exactly the
    displacements in the bit mask ``mask`` (a wall makes several displacements look alike). Before any
    sample of an action, it moves as intended (a tiny pseudo-sample). Displacements only ever seen
    together (a robot beside the same wall) share their mass: only their sum is identifiable, and only
    their sum matters for the cells the samples come from. ``init`` (the previous round's estimate) starts
    the iteration nearer the fixed point; it must be positive where the result may be.

    Examples
    --------
    >>> seen = np.zeros((5, 32))
    >>> seen[3, 1 << 3] = 85; seen[3, 1 << 0] = 5; seen[3, 1 << 1] = 5; seen[3, (1 << 2) | (1 << 4)] = 5
    >>> t = estimate_theta(seen)[3]  # "right": up, down, right seen apart; left and none look alike
    >>> t[[0, 1, 3]].round(3).tolist(), round(float(t[2] + t[4]), 3)
    ([0.05, 0.05, 0.85], 0.05)
    """
    seen = seen.copy()
    seen[np.arange(D), 1 << np.arange(D)] += 1e-9  # an unsampled action: as intended
    masks = np.flatnonzero(seen.any(axis=0))  # only the outcomes ever seen enter the likelihood
    seen = seen[:, masks]
    member = ((masks[:, None] >> np.arange(D)[None, :]) & 1).astype(np.float64)  # [M, D]
    theta = np.full((D, D), 1.0 / D) if init is None else 0.9 * init + 0.1 / D  # never a zero: EM keeps zeros
    total = seen.sum(axis=1, keepdims=True)
    for _ in range(iterations):
        z = theta @ member.T  # [A, M]: the probability of each seen outcome
        ratio = np.divide(seen, z, out=np.zeros_like(seen), where=z > 0)
        new = theta * (ratio @ member) / total  # the expected share of each displacement
        if np.max(np.abs(new - theta)) < 1e-12:
            theta = new
            break
        theta = new
    return theta


def _start_node(tab: SlipTables, v: np.ndarray) -> int:
    if not tab.init_cand.shape[0]:
        return -1
    return int(tab.init_cand[int(np.argmax(v[tab.init_cand]))])


def run_probability(world: GridWorld, aut: BuchiAutomaton, *, forbidden: tuple[str, ...], budget: int,
                    fixed: bool, episode_length: int, epsilon: float | None, rng: np.random.Generator,
                    gamma_b: float = ACCEPT_DISCOUNT,
                    progress: Callable[[int, int, float], None] | None = None) -> SlipOutcome:
    """Learn a policy maximising the probability of ``aut``'s objective (module docstring)."""
    t_build = time.perf_counter()
    tab = build_tables(world, aut, forbidden=forbidden, max_states=MAX_PAIRS)
    log.debug("slip product: %d nodes in %.2f s", tab.n, time.perf_counter() - t_build)
    n = world.n_agents
    eps = EPSILON if epsilon is None else epsilon
    truth = true_theta(world.slip)
    move_tab = np.asarray(world.move).tolist()
    # per cell, the displacements consistent with each next cell, as a bit mask over the five
    masks: list[dict[int, int]] = [{} for _ in range(world.n_cells)]
    for c in range(world.n_cells):
        for d, c2 in enumerate(move_tab[c]):
            masks[c][int(c2)] = masks[c].get(int(c2), 0) | (1 << d)
    # seen[a][mask]: samples of action a whose outcome was one of ``mask`` (a list: one step adds one)
    seen: list[list[float]] = [[0.0] * (1 << D) for _ in range(D)]

    last_theta: list[np.ndarray] = []

    def theta_hat() -> np.ndarray:
        th = estimate_theta(np.array(seen), init=last_theta[-1] if last_theta else None)
        last_theta[:] = [th]
        return th

    # before the first round the robots explore at random (nothing to be greedy on yet)
    move = np.full(tab.n, int(np.argmax(_stays(n))), dtype=np.int64)
    pick = np.zeros(tab.cand.shape[:2], dtype=np.int64)
    v = np.zeros(tab.n)
    out = SlipOutcome(tables=tab, move=move, pick=pick, start=_start_node(tab, v), probability=-1.0,
                      model_probability=0.0, exact=True, reached=np.zeros(0, dtype=np.int64), residual=0.0,
                      steps=0, episodes=0, rounds=0, stop="budget", interrupted=False, theta=theta_hat(),
                      counts=np.array(seen))
    if out.start < 0:
        chk = chain_probability(tab, truth, move, pick, -1)
        out.probability, out.stop = 0.0, "the start already violates the objective"
        out.reached = chk.reached
        return out
    move_l = move.tolist()
    step = 0
    # rounds double; on a small product (a round costs less than a few hundred steps) they come every
    # SMALL_ROUND steps: the stop rule is looked at more often, never weakened
    small = tab.n * D ** n <= SMALL_PRODUCT
    next_round = SMALL_ROUND if small else FIRST_ROUND
    round_step = SMALL_ROUND if small else budget
    eps_now = 1.0
    prev_p: float | None = None
    node = out.start
    ep_t = 0
    ep_acc = 0
    block = 8192
    uni = rng.random(block).tolist()
    ints = rng.integers(D ** n, size=block).tolist()
    ui = 0
    accepting_l = tab.accepting.tolist()
    succ: dict[int, list[int]] = {}  # node * K + j -> the candidate successors (the rows visited so far)
    n_out = tab.cand.shape[1]
    cells = list(world.start)
    try:
        while step < budget:
            if ui >= block:
                uni = rng.random(block).tolist()
                ints = rng.integers(D ** n, size=block).tolist()
                ui = 0
            a = ints[ui] if uni[ui] < eps_now else move_l[node]
            ui += 1
            acts = [(a // D ** i) % D for i in range(n)]
            cells2 = list(world.step(cells, acts, rng))
            step += 1
            for i in range(n):
                seen[acts[i]][masks[cells[i]][cells2[i]]] += 1.0
            j = 0
            for i in range(n):
                d = move_tab[cells[i]].index(cells2[i])
                j += d * D ** i
            key = node * n_out + j
            ok = succ.get(key)
            if ok is None:
                ok = succ[key] = [int(c) for c in tab.cand[node, j] if c >= 0]
            ep_t += 1
            if not ok or ep_t >= episode_length:
                out.returns.append(float(ep_acc > 0))
                out.ep_steps.append(ep_t)
                out.ep_accepting.append(ep_acc)
                out.ep_end.append(step)
                node, cells, ep_t, ep_acc = out.start, list(world.start), 0, 0
            else:
                node = ok[int(np.argmax(v[ok]))] if len(ok) > 1 else ok[0]
                cells = cells2
                if accepting_l[node]:
                    ep_acc += 1
            if step >= next_round or step == budget:
                next_round = min(2 * next_round, next_round + round_step)
                th = theta_hat()
                move, pick, v, iters = solve_model(tab, th, gamma_b=gamma_b, move=move, value=v)
                move_l = move.tolist()
                eps_now = eps
                start = _start_node(tab, v)
                exact = chain_probability(tab, truth, move, pick, start)
                model = chain_probability(tab, th, move, pick, start)
                out.rounds += 1
                out.history.append({"env_step": step, "probability": exact.probability,
                                    "model_probability": model.probability, "policy_iterations": iters,
                                    "seconds": round(time.perf_counter() - t_build, 4)})
                log.debug("round %d at %d steps: P=%.6f model %.6f", out.rounds, step, exact.probability,
                          model.probability)
                if exact.probability >= out.probability:
                    out.move, out.pick, out.start = move.copy(), pick.copy(), start
                    out.probability, out.model_probability = exact.probability, model.probability
                    out.exact = exact.exact
                    out.reached, out.residual, out.best_step = exact.reached, exact.residual, step
                    out.values = exact.values
                    out.theta = th
                if progress is not None:
                    progress(step, budget, exact.probability)
                converged = (abs(model.probability - exact.probability) <= MODEL_TOL and prev_p is not None
                             and abs(exact.probability - prev_p) <= STABLE_TOL)
                prev_p = exact.probability
                if converged and not fixed:
                    out.stop = (f"converged: the estimated model predicts the policy's exact probability "
                                f"within {MODEL_TOL:g}, unchanged within {STABLE_TOL:g} since the last round")
                    break
                node, cells, ep_t, ep_acc = out.start, list(world.start), 0, 0
        else:
            out.stop = "fixed steps" if fixed else "budget"
    except KeyboardInterrupt:
        out.interrupted = True
        out.stop = "interrupted"
    if out.probability < 0.0:  # no round yet (tiny budget or interrupted): check the current policy
        with _interrupts.deferred():
            th = theta_hat()
            move, pick, v, _ = solve_model(tab, th, gamma_b=gamma_b, move=move)
            start = _start_node(tab, v)
            exact = chain_probability(tab, truth, move, pick, start)
            out.move, out.pick, out.start, out.probability = move, pick, start, exact.probability
            out.exact = exact.exact
            out.model_probability = chain_probability(tab, th, move, pick, start).probability
            out.reached, out.residual, out.best_step, out.theta = exact.reached, exact.residual, step, th
            out.values = exact.values
            out.rounds += 1
    out.steps = step
    out.episodes = len(out.returns)
    out.counts = np.array(seen)
    return out


# ---------------------------------------------------------------------------------------------------------
# the policy file


def _stay_closure(world: GridWorld, seeds: np.ndarray) -> np.ndarray:
    """Joint states reachable from the joint states ``seeds`` when every robot stays (and may slip to any
    neighbour), breadth first in numpy."""
    n = world.n_agents
    move = np.asarray(world.move, dtype=np.int64)
    radix = np.asarray(world.radix, dtype=np.int64)
    digits = np.array([[(j // D ** i) % D for i in range(n)] for j in range(D ** n)], dtype=np.int64)
    seen = np.zeros(world.n_joint, dtype=bool)
    frontier = np.unique(seeds)
    seen[frontier] = True
    while frontier.shape[0]:
        cells = world.decode_batch(frontier)  # [B, n]
        nxt = move[cells[:, None, :], digits[None, :, :]]  # [B, K, n]
        codes = np.unique((nxt * radix).sum(axis=2))
        frontier = codes[~seen[codes]]
        seen[frontier] = True
    return np.flatnonzero(seen)


def make_policy(out: SlipOutcome, *, scenario_sha256: str, formula: str, meta: dict[str, Any]) -> Any:
    """The learned policy as a :class:`ltlrl.policy.Policy`: primitive actions, memory = the automaton
    (completed with a rejecting sink), a decision for every state its Markov chain can reach."""
    from ltlrl.policy import Policy

    tab = out.tables
    w = tab.world
    n = w.n_agents
    n_q = tab.n_q
    aut = tab.automaton
    memory_aut, sink = aut.with_rejecting_sink()
    idle: tuple[None, ...] = (None,) * n
    names = tuple(w.option_names(i) for i in range(n))
    cells_of = w.cells
    aps = frozenset(aut.aps)
    truth = true_theta(w.slip)
    move_tab = np.asarray(w.move, dtype=np.int64)
    radix = np.asarray(w.radix, dtype=np.int64)
    digits = np.array([[(j // D ** i) % D for i in range(n)] for j in range(D ** n)], dtype=np.int64)

    def pos(cells: Any) -> tuple[tuple[int, int], ...]:
        return tuple(cells_of[int(c)] for c in cells)

    decisions: dict[Any, tuple[str, ...]] = {}
    memory: dict[Any, int] = {}
    seeds: list[np.ndarray] = []
    if out.start < 0:
        seeds.append(np.array([w.encode(w.start)], dtype=np.int64))
    elif tab.init_cand.shape[0] > 1:
        b0 = w.label(w.start, w.start)
        memory[(pos(w.start), idle, aut.initial, w.label_set(b0) & aps)] = int(tab.codes[out.start] % n_q)
    reached = out.reached
    if reached.shape[0]:
        moves = out.move[reached]
        move_names = {int(m): tuple(ACTIONS[(int(m) // D ** i) % D] for i in range(n))
                      for m in np.unique(moves)}
        qs = (tab.codes[reached] % n_q).tolist()
        for cells, q, m in zip(tab.cells[reached].tolist(), qs, moves.tolist(), strict=True):
            decisions[(pos(cells), q, idle)] = move_names[m]
        probs = joint_probs(truth, moves, n)  # [B, K]
        cand = tab.cand[reached]  # [B, K, k]
        count = (cand >= 0).sum(axis=2)
        live = probs > 0.0
        rows, js = np.nonzero(live & (count == 0))
        if rows.shape[0]:  # rejected steps: the memory enters its sink in the next joint state
            nxt = move_tab[tab.cells[reached[rows]], digits[js]]
            seeds.append((nxt * radix).sum(axis=1))
        rows, js = np.nonzero(live & (count > 1))
        for r, j in zip(rows.tolist(), js.tolist(), strict=True):
            x = int(reached[r])
            cells = tuple(int(c) for c in tab.cells[x])
            nxt_t = tuple(int(move_tab[cells[i], digits[j, i]]) for i in range(n))
            bits = w.label(cells, nxt_t)
            memory[(pos(nxt_t), idle, int(tab.codes[x] % n_q), w.label_set(bits) & aps)] = int(
                tab.codes[int(tab.cand[x, j, out.pick[x, j]])] % n_q)
    if seeds and sum(a.shape[0] for a in seeds):
        if sink is None:
            raise LtlrlError("internal error: a rejected step needs the sink of the memory automaton")
        stay = ("stay",) * n
        for s in _stay_closure(w, np.concatenate(seeds)).tolist():
            decisions[(pos(w.decode(s)), sink, idle)] = stay
    return Policy(scenario_sha256, formula, w.agent_names, names, memory_aut, decisions, memory, meta)


def likely_run(out: SlipOutcome, *, max_steps: int = 10_000) -> tuple[tuple[dict[str, Any], ...], int | None,
                                                                      list[dict[str, Any]]]:
    """The policy's most likely run (no slip: the most probable outcome each step) as STEP dicts, the index
    where it loops (None when it ends in a rejected step), and the steps where a slip can make success
    impossible (``{"t", "p_fail", "cells"}``: the cells of the agents that may slip there)."""
    tab = out.tables
    w = tab.world
    n = w.n_agents
    n_q = tab.n_q
    truth = true_theta(w.slip)
    if out.start < 0:
        return (), None, []
    # which nodes of the chain can still succeed: the exact values of the policy's chain
    value = (out.values if out.values is not None
             else chain_probability(tab, truth, out.move, out.pick, out.start).values)
    node = out.start
    seen: dict[int, int] = {}
    steps: list[dict[str, Any]] = []
    risk: list[dict[str, Any]] = []
    prev: tuple[int, ...] | None = None
    move_tab = np.asarray(w.move)
    while node >= 0 and len(steps) < max_steps:
        if node in seen:
            return tuple(steps), seen[node], risk
        t = len(steps)
        seen[node] = t
        cells = tuple(int(c) for c in tab.cells[node])
        m = int(out.move[node])
        acts = [(m // D ** i) % D for i in range(n)]
        bits = w.label(prev if prev is not None else cells, cells)
        steps.append({"t": t, "positions": [list(w.cells[c]) for c in cells],
                      "options": [ACTIONS[a] for a in acts], "label": sorted(w.label_set(bits)),
                      "automaton": int(tab.codes[node] % n_q)})
        probs = joint_probs(truth, np.array([m]), n)[0]
        chosen = np.array([tab.cand[node, j, out.pick[node, j]] if tab.cand[node, j, 0] >= 0 else -1
                           for j in range(probs.shape[0])])
        dead = (probs > 0.0) & ((chosen < 0) | (value[np.maximum(chosen, 0)] <= 0.0))
        if value[node] > 0.0 and dead.any():
            # the agents of the minimal sets of slipping agents that make success impossible
            sets = set()
            for j in np.flatnonzero(dead).tolist():
                sets.add(frozenset(i for i in range(n) if move_tab[cells[i], (j // D ** i) % D]
                                   != move_tab[cells[i], acts[i]]))
            who = sorted({i for s in sets if not any(e < s for e in sets) for i in s})
            risk.append({"t": t, "p_fail": float(probs[dead].sum()),
                         "agents": [w.agent_names[i] for i in who],
                         "cells": [list(w.cells[cells[i]]) for i in who]})
        best = int(np.argmax(probs))
        prev = cells
        node = int(chosen[best])
    return tuple(steps), None, risk
