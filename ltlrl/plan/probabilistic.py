"""Planning in slippery worlds: the maximal probability that the task holds and no forbidden proposition
ever does, a policy attaining it, and among those the one that reaches the accepting part soonest.

The objective ``φ ∧ G ¬p1 ∧ …`` (the task and the scenario's ``forbidden`` propositions) is translated to a
limit-deterministic Büchi automaton; the product MDP of the joint grid (primitive moves, the scenario's
slip) with it is explored from the start (:mod:`ltlrl.plan._slip_product`). Then, as in Storm and PRISM:

1. *Qualitative, by graph analysis only* (:mod:`ltlrl.plan._mdp`): the maximal end components of the
   product; those with an accepting state form the target ``T`` (inside, a policy can visit accepting
   states forever with probability 1); the states that cannot reach ``T`` have value 0.
2. *Maximal reachability of T, by policy iteration*: start from the attractor policy (towards ``T``,
   proper: it leaves every non-target end component), evaluate it exactly with a sparse LU solve, switch to
   a strictly better action where there is one, until none is. Strict improvement from a proper policy
   stays proper (a closed class of the new policy without target would need every state in it to keep
   its action), so every linear system is non-singular; and the last policy's values are a fixed point of
   the Bellman operator and the values of a policy at once, hence the least fixed point: ``Pmax``.
3. *Fewest expected steps among the optimal policies*: restricted to the actions that attain ``Pmax``, a
   stochastic shortest-path problem with cost ``v(x)`` (the success probability) per step minimises
   ``E[steps · 1{success}]``, i.e. the expected steps to the accepting part given success; again policy
   iteration, from the optimal policy of step 2.

The policy (memory = the automaton, completed with a rejecting sink) decides every state its induced chain
can reach, so ``ltlrl verify`` finds no gap. See docs/planner.md, "When robots slip".
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ltlrl.automata.buchi import BuchiAutomaton
from ltlrl.envs.grid import ACTIONS
from ltlrl.envs.scenario import Scenario
from ltlrl.envs.world import GridWorld
from ltlrl.errors import InconsistencyError, LtlrlError, ScenarioError
from ltlrl.ltl import Formula, with_invariants
from ltlrl.plan._linalg import solve
from ltlrl.plan._mdp import backward_layers, end_components, topological_blocks
from ltlrl.plan._slip_product import DEFAULT_MAX_SLIP_STATES, SlipProduct, build_slip_product, joint_outer

__all__ = [
    "DEFAULT_MAX_SLIP_STATES",
    "IMPROVE_TOL",
    "OPTIMAL_TOL",
    "SlipPlanResult",
    "check_slip",
    "objective",
    "objective_automaton",
    "optimal_probability",
    "plan_max_probability",
]

log = logging.getLogger(__name__)

#: Policy iteration switches an action only when the new one is better by more than this (relative to
#: ``max(1, |value|)``): far above the error of the evaluations (residual 1e-13 times the expected steps),
#: so that no rounding error can make it switch, and far below any difference that matters.
IMPROVE_TOL = 1e-10

#: Actions within this of the optimum count as optimal when the expected steps are minimised.
OPTIMAL_TOL = 1e-9

#: Iteration cap of each policy iteration (never reached in practice: a bug guard).
MAX_ITERATIONS = 10_000

#: How the values are computed (the ``solver.method`` of the JSON output).
METHOD = ("policy iteration; evaluation by sparse linear solves (Jacobi-preconditioned BiCGSTAB, sparse LU "
          "for small or stubborn systems)")

#: Nodes per numpy batch when every joint action is evaluated.
_BATCH = 1 << 15


# ---------------------------------------------------------------------------------------------------------
# objective and automaton


def objective(scenario: Scenario) -> Formula:
    """The planner's objective: the task and ``G !p`` for each forbidden ``p`` not already a conjunct.

    Examples
    --------
    >>> from ltlrl.envs import parse_scenario
    >>> from ltlrl.ltl import to_string
    >>> sc = parse_scenario('task = "F g & G !obs"\\nmap = ["1oG"]\\n[[agents]]\\nname = "r"\\n'
    ...                     '[propositions]\\ng = { region = "G" }\\n')
    >>> sc.forbidden, to_string(objective(sc))
    (('collision', 'obs'), 'F g & G !obs & G !collision')
    """
    return with_invariants(scenario.formula, scenario.forbidden)


def objective_automaton(scenario: Scenario, *, backend: str = "auto") -> BuchiAutomaton:
    """A limit-deterministic Büchi automaton, good for MDPs, of :func:`objective`.

    A deterministic translation is used as it is; otherwise the limit-deterministic construction of
    :func:`ltlrl.automata.to_semi_deterministic`, whose nondeterminism (the jumps into the deterministic
    part) becomes a choice of the policy (its ``memory`` entries).

    Raises
    ------
    AutomatonTooLarge
        When the limit-deterministic construction grows over its cap.

    Examples
    --------
    >>> from ltlrl.envs import parse_scenario
    >>> sc = parse_scenario('task = "F G g"\\nforbidden = []\\nmap = ["1G"]\\n[[agents]]\\nname = "r"\\n'
    ...                     '[propositions]\\ng = { region = "G" }\\n')
    >>> aut = objective_automaton(sc)
    >>> aut.is_deterministic(), aut.n_states
    (False, 3)
    """
    from ltlrl.automata import to_semi_deterministic, translate

    return to_semi_deterministic(translate(objective(scenario), backend=backend))


def check_slip(scenario: Scenario) -> None:
    """Refuse a slip the planner cannot use (outside [0, 1)); the message points at the scenario line.

    Raises
    ------
    ScenarioError
    """
    slip = scenario.slip
    if 0.0 <= slip < 1.0:
        return
    from ltlrl.envs.scenario import _Locator

    source = str(scenario.path) if scenario.path else scenario.name
    where = _Locator(scenario.text, source).value(None, "slip")
    raise ScenarioError(
        f"slip = {slip}: the planner needs a slip probability in [0, 1) (with slip 1 every move is "
        f"random and no policy has any influence)", source=source,
        line=where[0] if where else None, column=where[1] if where else None)


# ---------------------------------------------------------------------------------------------------------
# the solver


@dataclass(frozen=True, eq=False)
class _Solution:
    """Everything the solver knows, per node (see :mod:`ltlrl.plan._slip_product` for the numbering)."""

    prod: SlipProduct
    value: np.ndarray          # float64 [nodes]: max probability of the objective
    steps: np.ndarray          # float64 [nodes]: E[steps to T, 1{success}] under the policy (0 on T and Z)
    move: np.ndarray           # int64 [N]: joint action per product node
    pick: np.ndarray           # int64 [R]: chosen candidate (column of arrival_cand) per arrival node
    target: np.ndarray         # bool [nodes]: in an accepting end component
    zero: np.ndarray           # bool [nodes]: the target is unreachable (value 0)
    n_components: int
    n_accepting_components: int
    iterations: tuple[int, int]
    residual: float
    error_bound: float

    def successor(self, node: int) -> int:
        """The product node an arrival node resolves to (the node itself for product nodes)."""
        n = self.prod.n_product
        if n <= node < self.prod.fail:
            return int(self.prod.arrival_cand[node - n, self.pick[node - n]])
        return node


def _default_move(prod: SlipProduct) -> int:
    acts = prod.actions.tolist()
    stay = acts.index(ACTIONS.index("stay")) if ACTIONS.index("stay") in acts else 0
    return sum(stay * len(acts) ** i for i in range(prod.world.n_agents))


def _argmax(q: np.ndarray, stays: np.ndarray, *, maximize: bool = True) -> np.ndarray:
    """Row-wise argmax (argmin), ties going to the joint action in which most agents ``stay``
    (``stays[a]`` of them: robots that have nothing to gain wait rather than wander), then to the first."""
    best = np.argmax(q, axis=1) if maximize else np.argmin(q, axis=1)
    top = q[np.arange(q.shape[0]), best]
    slack = IMPROVE_TOL * np.maximum(1.0, np.abs(np.where(np.isfinite(top), top, 0.0)))
    near = q >= (top - slack)[:, None] if maximize else q <= (top + slack)[:, None]
    return np.argmax(np.where(near, stays[None, :], -1), axis=1)


def _stays(prod: SlipProduct) -> np.ndarray:
    """``int64[A**n]``: how many agents ``stay`` in each joint action."""
    acts = prod.actions.tolist()
    stay = acts.index(ACTIONS.index("stay")) if ACTIONS.index("stay") in acts else -1
    a_count, n = len(acts), prod.world.n_agents
    moves = np.arange(a_count ** n)
    counts = np.zeros(moves.shape, dtype=np.int64)
    for i in range(n):
        counts += (moves // a_count ** i) % a_count == stay
    return counts


def _batches(nodes: np.ndarray) -> list[np.ndarray]:
    return [nodes[lo:lo + _BATCH] for lo in range(0, nodes.shape[0], _BATCH)] or [nodes]


def _chain(prod: SlipProduct, sol_move: np.ndarray, sol_pick: np.ndarray, rows: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(row_node, col_node, p)``: the transitions of the Markov chain of a policy from ``rows``."""
    n_prod = prod.n_product
    prows = rows[rows < n_prod]
    arows = rows[(rows >= n_prod) & (rows < prod.fail)]
    src_l: list[np.ndarray] = []
    dst_l: list[np.ndarray] = []
    p_l: list[np.ndarray] = []
    for b in _batches(prows):
        probs = prod.joint_probs(b, sol_move[b])
        keep = probs > 0.0
        src_l.append(np.repeat(b, keep.sum(axis=1)))
        dst_l.append(prod.dst[b][keep].astype(np.int64))
        p_l.append(probs[keep])
    if arows.shape[0]:
        src_l.append(arows)
        dst_l.append(prod.arrival_cand[arows - n_prod, sol_pick[arows - n_prod]].astype(np.int64))
        p_l.append(np.ones(arows.shape[0]))
    return np.concatenate(src_l), np.concatenate(dst_l), np.concatenate(p_l)


def _evaluate(prod: SlipProduct, move: np.ndarray, pick: np.ndarray, block: np.ndarray,
              values: np.ndarray, cost: np.ndarray | None = None, steps: np.ndarray | None = None) -> float:
    """Solve ``x = P x + c`` for a policy on the nodes of ``block`` (in place in ``values``, whose entries
    on the block are the starting guess), every other node's value being fixed; with ``steps``, also the
    expected steps to leave the whole undecided set (``steps`` holds them outside the block). Returns the
    residual.

    The block's matrix ``I - P_block`` is non-singular because the policy leaves the block with
    probability 1 (it is proper); :func:`ltlrl.plan._linalg.solve` solves it.
    """
    from scipy.sparse import coo_matrix, identity

    m = block.shape[0]
    if not m:
        return 0.0
    pos = np.full(prod.n_nodes, -1, dtype=np.int64)
    pos[block] = np.arange(m)
    src, dst, p = _chain(prod, move, pick, block)
    inside = pos[dst] >= 0
    a = identity(m, format="csr") - coo_matrix((p[inside], (pos[src[inside]], pos[dst[inside]])),
                                               shape=(m, m)).tocsr()
    out = ~inside
    b = np.bincount(pos[src[out]], weights=p[out] * values[dst[out]], minlength=m)
    if cost is not None:
        b = b + cost[block]
    rhs: list[np.ndarray] = [b]
    guess: list[np.ndarray] = [values[block]]
    if steps is not None:
        real = (block < prod.n_product).astype(np.float64)  # arrival nodes take no time
        rhs.append(real + np.bincount(pos[src[out]], weights=p[out] * steps[dst[out]], minlength=m))
        guess.append(steps[block])
    xs, residual = solve(a, rhs, guess)
    values[block] = xs[0]
    if steps is not None:
        steps[block] = xs[1]
    return residual


def _residual(prod: SlipProduct, move: np.ndarray, pick: np.ndarray, rows: np.ndarray,
              values: np.ndarray) -> float:
    """``max |x - P x|`` of a policy's values over ``rows`` (the equations the solver solved)."""
    if not rows.shape[0]:
        return 0.0
    src, dst, p = _chain(prod, move, pick, rows)
    pos = np.full(prod.n_nodes, -1, dtype=np.int64)
    pos[rows] = np.arange(rows.shape[0])
    px = np.bincount(pos[src], weights=p * values[dst], minlength=rows.shape[0])
    return float(np.max(np.abs(values[rows] - px)))


def _q_values(prod: SlipProduct, nodes: np.ndarray, node_values: np.ndarray) -> np.ndarray:
    """``float64[B, A**n]``: the expected node value after each joint action at ``nodes``."""
    if not nodes.shape[0]:
        return np.zeros((0, prod.n_moves))
    return np.concatenate([prod.expect(b, node_values[prod.dst[b]]) for b in _batches(nodes)])


def _arrival_values(prod: SlipProduct, rows: np.ndarray, node_values: np.ndarray) -> np.ndarray:
    cand = prod.arrival_cand[rows]
    return np.where(cand >= 0, node_values[np.maximum(cand, 0)], -np.inf)


def _solve(prod: SlipProduct) -> _Solution:
    n_prod, fail, n_nodes = prod.n_product, prod.fail, prod.n_nodes
    mdp = prod.support()
    choice_of, arrival_choice = mdp.choice_of, mdp.arrival_choice
    alive = np.ones(n_nodes, dtype=bool)
    alive[fail] = False
    comp, internal = end_components(mdp, nodes=alive)
    acc = np.zeros(n_nodes, dtype=bool)
    acc[:n_prod] = prod.accepting
    good_comps = np.unique(comp[acc & (comp >= 0)])
    target = (comp >= 0) & np.isin(comp, good_comps)
    layer = backward_layers(mdp, target)
    zero = layer < 0
    maybe = ~target & ~zero
    n_components = int(np.unique(comp[comp >= 0]).shape[0])

    stays = _stays(prod)
    move = np.full(n_prod, _default_move(prod), dtype=np.int64)
    pick = np.zeros(prod.n_arrival, dtype=np.int64)

    # inside the target: stay in the end component, towards its accepting states
    t_nodes = np.flatnonzero(target[:n_prod])
    if t_nodes.shape[0] or target[n_prod:fail].any():
        inner = backward_layers(mdp, target & acc, choices=internal, within=target)
        for b in _batches(t_nodes):
            ok_move = internal[choice_of[b[:, None], mdp.move_classes(b)]]
            lb = inner[b][:, None]
            ld = inner[prod.dst[b]]
            closer = (ld >= 0) & np.where(lb > 0, ld < lb, ld == 0)
            q = prod.expect(b, closer.astype(np.float64))
            move[b] = _argmax(np.where(ok_move, q, -1.0), stays)
        rows = np.flatnonzero(target[n_prod:fail])
        if rows.shape[0]:
            ok = (arrival_choice[rows] >= 0) & internal[np.maximum(arrival_choice[rows], 0)]
            lay = inner[np.maximum(prod.arrival_cand[rows], 0)]
            pick[rows] = np.argmin(np.where(ok, lay, np.iinfo(np.int64).max), axis=1)

    # the attractor: a proper first policy on the undecided nodes
    m_nodes = np.flatnonzero(maybe[:n_prod])
    for b in _batches(m_nodes):
        ld = layer[prod.dst[b]]
        closer = (ld >= 0) & (ld < layer[b][:, None])
        move[b] = _argmax(prod.expect(b, closer.astype(np.float64)), stays)
    m_arr = np.flatnonzero(maybe[n_prod:fail])
    if m_arr.shape[0]:
        lay = layer[np.maximum(prod.arrival_cand[m_arr], 0)]
        bad = (prod.arrival_cand[m_arr] < 0) | (lay < 0)
        pick[m_arr] = np.argmin(np.where(bad, np.iinfo(np.int64).max, lay), axis=1)

    # policy iteration for the maximal probability of reaching the target, block after block (sinks of
    # the condensation first: a block's values depend only on blocks solved before it)
    value = target.astype(np.float64)
    it1 = 0
    for block in topological_blocks(mdp, maybe):
        it1 += _policy_iteration(prod, block, move, pick, value, maximize=True)

    # among the optimal actions: fewest expected steps to an accepting state of the target, weighted by
    # success (cost v(x) per step: E[steps · 1{success}]); the accepting states keep their inner move
    goal = target & acc
    todo = (maybe | target) & ~goal
    cost = np.zeros(n_nodes)
    cost[:n_prod] = value[:n_prod]
    steps = np.zeros(n_nodes)
    it2 = 0
    blocks = topological_blocks(mdp, todo)
    for block in blocks:
        it2 += _policy_iteration(prod, block, move, pick, steps, maximize=False, cost=cost, optimum=value)

    # the final policy's own probability of reaching the accepting states (which it then revisits
    # forever: its moves from value 1 keep value 1), with the error bound; it must be the optimum
    final = goal.astype(np.float64)
    horizon = np.zeros(n_nodes)
    for block in blocks:
        _evaluate(prod, move, pick, block, final, steps=horizon)
    rows = np.flatnonzero(todo)
    residual = _residual(prod, move, pick, rows, final)
    bound = residual * float(horizon.max())
    gap = float(np.max(np.abs(final - value))) if n_nodes else 0.0
    if gap > 1e-7:  # pragma: no cover - a bug guard
        raise InconsistencyError(f"the fewest-steps policy loses probability {gap:.3g} against Pmax")
    value = final
    return _Solution(prod=prod, value=value, steps=steps, move=move, pick=pick, target=target, zero=zero,
                     n_components=n_components, n_accepting_components=int(good_comps.shape[0]),
                     iterations=(it1, it2), residual=residual, error_bound=bound)


def _policy_iteration(prod: SlipProduct, block: np.ndarray, move: np.ndarray, pick: np.ndarray,
                      values: np.ndarray, *, maximize: bool, cost: np.ndarray | None = None,
                      optimum: np.ndarray | None = None) -> int:
    """Policy iteration on the nodes of ``block`` (``move``, ``pick`` and ``values`` updated in place);
    returns the number of rounds.

    ``maximize``: the probability of reaching the nodes valued 1 in ``values``. Else the expected total
    ``cost``, restricted to the actions whose expected ``optimum`` is within :data:`OPTIMAL_TOL` of the
    node's ``optimum``. Starting from a proper policy, each round evaluates the policy exactly and switches
    every node whose best action is better by more than :data:`IMPROVE_TOL`.
    """
    n_prod, fail = prod.n_product, prod.fail
    nodes = block[block < n_prod]
    arrivals = block[(block >= n_prod) & (block < fail)] - n_prod
    allowed = allowed_arr = None
    if optimum is not None:
        allowed = _q_values(prod, nodes, optimum) >= optimum[nodes][:, None] - OPTIMAL_TOL
        allowed_arr = (_arrival_values(prod, arrivals, optimum)
                       >= optimum[n_prod + arrivals][:, None] - OPTIMAL_TOL)
    rounds = 0
    while True:
        rounds += 1
        _evaluate(prod, move, pick, block, values, cost=cost)
        if not _improve(prod, values, move, pick, nodes, arrivals, maximize=maximize, allowed=allowed,
                        allowed_arr=allowed_arr, cost=cost):
            return rounds
        if rounds >= MAX_ITERATIONS:  # pragma: no cover - a bug guard
            raise InconsistencyError(f"policy iteration did not converge in {MAX_ITERATIONS} rounds")


def _improve(prod: SlipProduct, node_values: np.ndarray, move: np.ndarray, pick: np.ndarray,
             m_nodes: np.ndarray, m_arr: np.ndarray, *, maximize: bool,
             allowed: np.ndarray | None, allowed_arr: np.ndarray | None,
             cost: np.ndarray | None = None) -> bool:
    """One improvement step (in place); True when some choice changed."""
    changed = False
    worst = -np.inf if maximize else np.inf
    if m_nodes.shape[0]:
        q = _q_values(prod, m_nodes, node_values)
        if cost is not None:
            q = q + cost[m_nodes][:, None]
        if allowed is not None:
            q = np.where(allowed, q, worst)
        changed |= _switch(q, move, m_nodes, _argmax(q, _stays(prod), maximize=maximize), maximize=maximize)
    if m_arr.shape[0]:
        v = _arrival_values(prod, m_arr, node_values)
        if allowed_arr is not None:
            v = np.where(allowed_arr, v, worst)
        if not maximize:
            v = np.where(np.isfinite(v), v, np.inf)
        best = np.argmax(v, axis=1) if maximize else np.argmin(v, axis=1)
        changed |= _switch(v, pick, m_arr, best, maximize=maximize)
    return changed


def _switch(q: np.ndarray, choice: np.ndarray, rows: np.ndarray, best: np.ndarray, *, maximize: bool) -> bool:
    """Set ``choice[rows]`` to ``best`` where that is better than the current choice by more than
    :data:`IMPROVE_TOL` (relative); True when something changed."""
    k = np.arange(rows.shape[0])
    cur = q[k, choice[rows]]
    val = q[k, best]
    tol = IMPROVE_TOL * np.maximum(1.0, np.abs(np.where(np.isfinite(cur), cur, 0.0)))
    better = val > cur + tol if maximize else val < cur - tol
    choice[rows[better]] = best[better]
    return bool(better.any())


# ---------------------------------------------------------------------------------------------------------
# the result


@dataclass(frozen=True)
class SlipPlanResult:
    """The outcome of :func:`plan_max_probability` (``ltlrl plan`` on a scenario with ``slip > 0``).

    Attributes
    ----------
    feasible : bool
        ``probability > 0`` (and at least ``min_probability`` when one was asked).
    reason : str
        Why not, when infeasible ("" otherwise).
    probability : float
        ``Pmax``: the maximal probability, over all policies, that the task holds and no forbidden
        proposition ever holds.
    expected_steps : float or None
        Under the planned policy, the expected number of steps until the run enters an accepting end
        component, given that it succeeds (None when ``probability == 0``); minimal among the policies
        attaining ``Pmax``.
    min_probability : float or None
        The threshold asked for.
    prefix_steps, cycle_steps : tuple of dict
        The most likely run of the policy (every agent moves as intended: no slip) as STEP dicts
        (docs/architecture.md, "Steps in JSON"), a lasso; ``cycle_steps`` is empty when that run fails.
    likely_probability : float
        The probability that a run follows ``prefix_steps`` exactly.
    risk : tuple of dict
        For each step of the most likely run from which a slip can make success impossible:
        ``{"t", "p_fail", "agents", "cells"}`` — the probability of such a slip in this step, the agents
        whose slip can do it and their cells ``[row, col]``.
    product_states, product_size : int
        Reachable product states, and all of them (joint states x automaton states).
    end_components, accepting_end_components : int
        Maximal end components of the product, and those with an accepting state.
    target_states : int
        Product states in accepting end components.
    iterations : tuple of (int, int)
        Policy-iteration rounds: maximal probability, then fewest steps.
    residual, error_bound : float
        ``max |A x - b|`` of the last linear solve, and ``residual · ||A^-1||`` (a bound on the error of
        the values of the planned policy).
    seconds : float
        Wall time (translation and exploration included).
    """

    feasible: bool
    reason: str
    probability: float
    expected_steps: float | None
    min_probability: float | None
    prefix_steps: tuple[dict[str, Any], ...]
    cycle_steps: tuple[dict[str, Any], ...]
    likely_probability: float
    risk: tuple[dict[str, Any], ...]
    product_states: int
    product_size: int
    end_components: int
    accepting_end_components: int
    target_states: int
    iterations: tuple[int, int]
    residual: float
    error_bound: float
    seconds: float
    scenario: Scenario = field(repr=False, compare=False)
    automaton: BuchiAutomaton = field(repr=False, compare=False)
    _solution: _Solution | None = field(default=None, repr=False, compare=False)

    #: Always None: a slippery plan has no single lasso cost (the attribute mirrors :class:`PlanResult`).
    cost: None = None
    #: Always False: the policy uses primitive actions only.
    use_options: bool = False
    #: Always False: the slip is planned for.
    slip_ignored: bool = False

    @property
    def total(self) -> None:
        """None (no lasso cost; mirrors :attr:`PlanResult.total`)."""
        return None

    @property
    def risky_cells(self) -> tuple[tuple[int, tuple[int, int]], ...]:
        """``(agent index, (row, col))`` of every agent cell on the most likely run where a slip of that
        agent can make success impossible (sorted, no repeats) — what ``plan.png`` marks."""
        names = list(self.scenario.agent_names)
        out = {(names.index(a), (int(c[0]), int(c[1]))) for r in self.risk
               for a, c in zip(r["agents"], r["cells"], strict=True)}
        return tuple(sorted(out))

    def probability_at(self, positions: Sequence[Sequence[int]], automaton_state: int) -> float:
        """``Pmax`` from the product state ``(positions, automaton_state)`` (0 when not reachable)."""
        sol = self._solution
        if sol is None:
            return 0.0
        w = sol.prod.world
        code = w.encode(w.cells_of(positions)) * sol.prod.n_q + int(automaton_state)
        node = sol.prod.node_of(code)
        return 0.0 if node < 0 else float(sol.value[node])

    def to_json(self) -> dict[str, Any]:
        """The ``ltlrl plan --json`` object of a slippery plan (see docs/planner.md)."""
        return {
            "feasible": self.feasible,
            "reason": self.reason,
            "objective": "maximal probability",
            "probability": self.probability,
            "min_probability": self.min_probability,
            "expected_steps": None if self.expected_steps is None else round(self.expected_steps, 9),
            "cost": None,
            "prefix": [dict(s) for s in self.prefix_steps],
            "cycle": [dict(s) for s in self.cycle_steps],
            "likely_probability": self.likely_probability,
            "risk": [dict(r) for r in self.risk],
            "slip": self.scenario.slip,
            "product_states": self.product_states,
            "product_size": self.product_size,
            "automaton_states": self.automaton.n_states,
            "end_components": self.end_components,
            "accepting_end_components": self.accepting_end_components,
            "target_states": self.target_states,
            "solver": {"method": METHOD, "iterations": list(self.iterations),
                       "residual": self.residual, "error_bound": self.error_bound,
                       "improvement_tolerance": IMPROVE_TOL},
            "seconds": round(self.seconds, 6),
            "options": False,
        }

    def policy(self) -> Any:
        """The planned policy as a :class:`ltlrl.policy.Policy`: primitive actions, memory = the automaton
        (completed with a rejecting sink), a decision for every state the policy's chain can reach.

        Raises
        ------
        LtlrlError
            When the plan is infeasible.
        """
        if not self.feasible or self._solution is None:
            raise LtlrlError(f"no policy: the task is infeasible ({self.reason})")
        return _make_policy(self, self._solution)

    def _repr_svg_(self) -> str | None:
        """SVG for Jupyter (the most likely run on the grid); None without matplotlib."""
        from ltlrl.render.notebook import svg_of

        return svg_of(self)


def _reason_zero(sol: _Solution) -> str:
    prod = sol.prod
    if prod.initial == prod.fail:
        return ("the start already violates the task or a forbidden proposition (the first letter "
                "L0 is rejected)")
    if sol.n_components == 0:
        return ("every policy fails with probability 1: from every state some sequence of slips leads to "
                "a step the task or a forbidden proposition rejects, and an infinite run meets such a "
                "sequence almost surely (an agent may slip even when it stays; 'G !p' and the forbidden "
                "propositions must hold forever)")
    # every product state is reachable from the start, so an accepting end component would give P > 0
    return ("no end component of the product is accepting: the runs that stay safe forever cannot "
            "satisfy the task (probability 0 for every policy)")


def plan_max_probability(scenario: Scenario, *, backend: str = "auto", min_probability: float | None = None,
                         max_product_states: int | None = None) -> SlipPlanResult:
    """The maximal probability that the task holds and no forbidden proposition ever holds, and a
    policy attaining it that reaches the accepting part in the fewest expected steps.

    Parameters
    ----------
    scenario : Scenario
        A scenario with ``0 <= slip < 1`` (0 is allowed: the values are then 0 or 1).
    backend : str
        The LTL-to-Büchi translation backend.
    min_probability : float or None
        A threshold in [0, 1]: the result is infeasible when ``Pmax`` is below it.
    max_product_states : int or None
        Refuse (:class:`~ltlrl.errors.PlanTooLarge`) larger products (joint states x automaton states);
        by default :data:`DEFAULT_MAX_SLIP_STATES`, fewer when a state has many joint outcomes (about
        ``13 * K**n`` bytes per reachable state while the product is built, ``K**n`` joint outcomes: 25
        for two agents, 125 for three).

    Raises
    ------
    ScenarioError
        For ``slip >= 1``.
    LtlrlError
        For a threshold outside [0, 1].
    PlanTooLarge
        When the product is over ``max_product_states``.

    References
    ----------
    C. Courcoubetis, M. Yannakakis. The complexity of probabilistic verification. J. ACM 42(4), 1995.
    L. de Alfaro. Formal verification of probabilistic systems. PhD thesis, Stanford, 1997.
    S. Sickert, J. Esparza, S. Jaax, J. Křetínský. Limit-deterministic Büchi automata for linear temporal
    logic. CAV 2016. C. Baier, J.-P. Katoen. Principles of Model Checking, MIT Press 2008, ch. 10.6.
    D. P. Bertsekas, J. N. Tsitsiklis. An analysis of stochastic shortest path problems. Math. Oper.
    Res. 16(3), 1991.

    Examples
    --------
    >>> from ltlrl.envs import parse_scenario
    >>> sc = parse_scenario('''
    ... task = "!hole U goal"
    ... slip = 0.2
    ... forbidden = []
    ... map = ["1.G", "HHH"]
    ... [[agents]]
    ... name = "r1"
    ... [propositions]
    ... goal = { region = "G" }
    ... hole = { region = "H" }
    ... ''')
    >>> r = plan_max_probability(sc)
    >>> round(r.probability, 6), round(r.expected_steps, 3), [s["options"] for s in r.prefix_steps]
    (0.889231, 2.277, [['right'], ['right']])
    """
    t0 = time.perf_counter()
    check_slip(scenario)
    if min_probability is not None and not 0.0 <= min_probability <= 1.0:
        raise LtlrlError(f"the minimal probability must be in [0, 1], got {min_probability}")
    world = GridWorld.from_scenario(scenario, use_options=False)
    aut = objective_automaton(scenario, backend=backend)
    prod = build_slip_product(world, aut, max_states=max_product_states)
    sol = _solve(prod)
    init = sol.successor(prod.initial)
    p = float(sol.value[init]) if init != prod.fail else 0.0
    p = min(1.0, max(0.0, p))
    expected = float(sol.steps[init]) / p if p > 0.0 else None
    reason = ""
    if p <= 0.0:
        reason = _reason_zero(sol)
    elif min_probability is not None and p < min_probability - OPTIMAL_TOL:
        reason = (f"the maximal probability is {p:.6g}, below the required minimum {min_probability:g}: no "
                  f"policy reaches it")
    prefix, cycle, likely, risk = _likely_run(sol) if p > 0.0 else ((), (), 0.0, ())
    log.debug("slip plan %s: Pmax=%.6g in %.3f s", scenario.name, p, time.perf_counter() - t0)
    return SlipPlanResult(
        feasible=not reason, reason=reason, probability=p, expected_steps=expected,
        min_probability=min_probability, prefix_steps=prefix, cycle_steps=cycle, likely_probability=likely,
        risk=risk, product_states=prod.n_product, product_size=world.n_joint * aut.n_states,
        end_components=sol.n_components, accepting_end_components=sol.n_accepting_components,
        target_states=int(sol.target[:prod.n_product].sum()), iterations=sol.iterations,
        residual=sol.residual, error_bound=sol.error_bound, seconds=time.perf_counter() - t0,
        scenario=scenario, automaton=aut, _solution=sol)


def optimal_probability(scenario: Scenario, *, budget_states: int | None = None,
                        backend: str = "auto") -> float | None:
    """``Pmax`` of the scenario (task and forbidden propositions), or None when the product is over
    ``budget_states`` (None: the default limit) — the cheap form for recording the optimum next to a
    learned policy.

    Examples
    --------
    >>> from ltlrl.envs import parse_scenario
    >>> sc = parse_scenario('task = "!hole U goal"\\nslip = 0.2\\nforbidden = []\\nmap = ["1.G", "HHH"]\\n'
    ...                     '[[agents]]\\nname = "r1"\\n[propositions]\\ngoal = { region = "G" }\\n'
    ...                     'hole = { region = "H" }\\n')
    >>> round(optimal_probability(sc), 9), optimal_probability(sc, budget_states=2)
    (0.889230769, None)
    """
    from ltlrl.errors import PlanTooLarge

    try:
        return plan_max_probability(scenario, backend=backend, max_product_states=budget_states).probability
    except PlanTooLarge:
        return None


# ---------------------------------------------------------------------------------------------------------
# the most likely run and where slips hurt


def _likely_run(sol: _Solution) -> tuple[tuple[dict[str, Any], ...], tuple[dict[str, Any], ...], float,
                                        tuple[dict[str, Any], ...]]:
    prod = sol.prod
    w = prod.world
    n = w.n_agents
    k = prod.slot_cell.shape[1]
    dead = sol.zero
    node = sol.successor(prod.initial)
    seen: dict[int, int] = {}
    steps: list[dict[str, Any]] = []
    risk: list[dict[str, Any]] = []
    prev: tuple[int, ...] | None = None
    step_p: list[float] = []
    loop_at: int | None = None
    while node < prod.n_product:
        if node in seen:
            loop_at = seen[node]
            break
        t = len(steps)
        seen[node] = t
        cells = tuple(int(c) for c in prod.cells(np.array([node]))[0])
        move = int(sol.move[node])
        probs = prod.joint_probs(np.array([node]), np.array([move]))[0]
        best = int(np.argmax(probs))
        bits = w.label(prev if prev is not None else cells, cells)
        steps.append({"t": t, "positions": [list(w.cells[c]) for c in cells],
                      "options": list(prod.move_names(move)), "label": sorted(w.label_set(bits)),
                      "automaton": int(prod.q_of(np.array([node]))[0])})
        bad = (probs > 0.0) & dead[prod.dst[node]]
        if bad.any():
            # the agents of the minimal sets of slipping agents that make success impossible
            sets = {frozenset(i for i in range(n) if (int(j) // k ** i) % k != (best // k ** i) % k)
                    for j in np.flatnonzero(bad)}
            who = sorted({i for d in sets if not any(e < d for e in sets) for i in d})
            risk.append({"t": t, "p_fail": float(probs[bad].sum()),
                         "agents": [w.agent_names[i] for i in who],
                         "cells": [list(w.cells[cells[i]]) for i in who]})
        prev = cells
        step_p.append(float(probs[best]))
        node = sol.successor(int(prod.dst[node, best]))
    if loop_at is None:  # the most likely outcome fails
        return tuple(steps), (), float(np.prod(step_p)), tuple(risk)
    return tuple(steps[:loop_at]), tuple(steps[loop_at:]), float(np.prod(step_p[:loop_at])), tuple(risk)


# ---------------------------------------------------------------------------------------------------------
# the policy


def _slot_codes(prod: SlipProduct, cells: np.ndarray, slots: np.ndarray) -> np.ndarray:
    """Joint-state codes after joint outcome ``slots[b]`` from the agents' ``cells[b]``."""
    w = prod.world
    k = prod.slot_cell.shape[1]
    out = np.zeros(slots.shape[0], dtype=np.int64)
    for i in range(w.n_agents):
        out += prod.slot_cell[cells[:, i], (slots // k ** i) % k] * int(w.radix[i])
    return out


def _stay_closure(prod: SlipProduct, seeds: np.ndarray, move: int) -> np.ndarray:
    """The joint states reachable from ``seeds`` when every robot keeps playing joint action ``move``."""
    w = prod.world
    n = w.n_agents
    a_count = len(prod.actions)
    seen = np.zeros(w.n_joint, dtype=bool)
    frontier = np.unique(seeds)
    seen[frontier] = True
    while frontier.shape[0]:
        cells = w.decode_batch(frontier)
        ok = joint_outer([prod.slot_prob[cells[:, i], (move // a_count ** i) % a_count] > 0.0
                          for i in range(n)])
        rows, slots = np.nonzero(ok)
        nxt = np.unique(_slot_codes(prod, cells[rows], slots))
        frontier = nxt[~seen[nxt]]
        seen[frontier] = True
    return np.flatnonzero(seen)


def _make_policy(result: SlipPlanResult, sol: _Solution) -> Any:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order

    from ltlrl.policy import Policy

    prod = sol.prod
    w = prod.world
    n = w.n_agents
    n_prod, fail = prod.n_product, prod.fail
    memory_aut, sink = prod.automaton.with_rejecting_sink()
    idle: tuple[None, ...] = (None,) * n
    names = tuple(w.option_names(i) for i in range(n))

    def pos(cells: Sequence[int]) -> tuple[tuple[int, int], ...]:
        return tuple(w.cells[int(c)] for c in cells)

    decisions: dict[Any, tuple[str, ...]] = {}
    memory: dict[Any, int] = {}
    sink_seeds: list[int] = []  # joint states the memory's sink is entered in
    n_letters = prod.automaton.n_letters

    def remember(r: int) -> None:
        key = int(prod.arrival_keys[r])
        code, letter = divmod(key, n_letters)
        s, q = divmod(code, prod.n_q)
        nxt = int(prod.arrival_cand[r, sol.pick[r]])
        memory[(pos(w.decode(s)), idle, int(q), prod.automaton.letter_set(letter))] = int(
            prod.codes[nxt] % prod.n_q)

    start = prod.initial
    if start == fail:
        sink_seeds.append(w.encode(w.start))
        reached = np.zeros(0, dtype=np.int64)
    else:
        src, dst, _p = _chain(prod, sol.move, sol.pick, np.arange(fail))
        graph = coo_matrix((np.ones(src.shape[0], dtype=bool), (src, dst)),
                           shape=(prod.n_nodes, prod.n_nodes)).tocsr()
        reached = np.asarray(breadth_first_order(graph, start, directed=True, return_predecessors=False))
        reached = reached[reached != fail]
    for node in reached[reached >= n_prod].tolist():
        remember(node - n_prod)
    pnodes = reached[reached < n_prod]
    moves = sol.move[pnodes]
    move_names = {int(m): prod.move_names(int(m)) for m in np.unique(moves)}
    for cells, q, m in zip(prod.cells(pnodes).tolist(), prod.q_of(pnodes).tolist(), moves.tolist(),
                           strict=True):
        decisions[(pos(cells), int(q), idle)] = move_names[int(m)]
    # the steps the automaton rejects lead into the sink of the memory; there every robot stays
    seeds = [np.array(sink_seeds, dtype=np.int64)]
    for b in _batches(pnodes):
        probs = prod.joint_probs(b, sol.move[b])
        rows, slots = np.nonzero((probs > 0.0) & (prod.dst[b] == fail))
        seeds.append(_slot_codes(prod, prod.cells(b[rows]), slots))
    if sum(x.shape[0] for x in seeds):
        assert sink is not None, "a rejected step needs the sink of the memory automaton"
        stay = _default_move(prod)
        stay_names = prod.move_names(stay)
        for s in _stay_closure(prod, np.unique(np.concatenate(seeds)), stay).tolist():
            decisions[(pos(w.decode(s)), sink, idle)] = stay_names
    sol_meta = {
        "source": "ltlrl plan",
        "objective": "maximal probability",
        "probability": result.probability,
        "expected_steps": result.expected_steps,
        "slip": result.scenario.slip,
        "optimal": True,
        "nominal_model": False,
        "cost": None,
    }
    return Policy(result.scenario.sha256, result.scenario.task, w.agent_names, names, memory_aut, decisions,
                  memory, sol_meta)
