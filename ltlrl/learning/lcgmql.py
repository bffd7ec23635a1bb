"""LCgMQL: Q-learning over the on-the-fly product of a multi-agent gridworld and a Büchi automaton.

The learner's state is the product state ``x = (s, q)`` (joint cells, automaton state); its actions are
joint options; busy agents keep their running option. See docs/learning.md for every choice made where
the paper is vague (rejected transitions, nondeterministic automata, the option update, stopping).
"""

from __future__ import annotations

import itertools
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ltlrl import _interrupts
from ltlrl.config import LearnConfig
from ltlrl.errors import LtlrlError
from ltlrl.learning._anytime import Anytime, CurveLog, Improvement
from ltlrl.learning._cost import CostLearner, greedy_choices, lower_bound, run_cost
from ltlrl.learning._heuristic import relaxed_bounds
from ltlrl.learning._model import ProductModel, compile_model
from ltlrl.learning.extract import FixedChoices, PlanCheck, cover_with_options, greedy_plan
from ltlrl.learning.shaping import make_shaping
from ltlrl.policy import Policy

__all__ = ["Curve", "Improvement", "LearnProgress", "LearnResult", "LearnStats", "learn", "policy_from_check",
           "resolved_modes", "resolved_objective"]

log = logging.getLogger(__name__)

_NEG_INF = -math.inf


@dataclass(frozen=True)
class LearnStats:
    """Counters of one learning run."""

    env_steps: int
    updates: int
    episodes: int
    wall_seconds: float
    checks: int
    rejected: int
    product_states: int
    q_bytes: int
    cpu_seconds: float = 0.0

    @property
    def steps_per_second(self) -> float:
        """Environment steps per wall second."""
        return self.env_steps / self.wall_seconds if self.wall_seconds > 0 else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready counters."""
        return {"env_steps": self.env_steps, "updates": self.updates, "episodes": self.episodes,
                "wall_seconds": round(self.wall_seconds, 4), "cpu_seconds": round(self.cpu_seconds, 4),
                "steps_per_second": round(self.steps_per_second, 1),
                "checks": self.checks, "rejected_transitions": self.rejected,
                "product_states_visited": self.product_states, "q_table_bytes": self.q_bytes}


@dataclass(frozen=True)
class Curve:
    """Per-episode learning curve: undiscounted return, highest progress level, accepting visits, length."""

    episode_return: np.ndarray
    episode_progress: np.ndarray
    episode_accepting: np.ndarray
    episode_steps: np.ndarray
    episode_end: np.ndarray
    max_level: int

    def summary(self) -> dict[str, Any]:
        """A short JSON-ready summary (first/last/best values)."""
        n = int(self.episode_return.size)
        if n == 0:
            return {"episodes": 0, "max_level": self.max_level}
        tail = slice(max(0, n - 10), n)
        return {"episodes": n, "max_level": self.max_level,
                "best_progress": int(self.episode_progress.max()),
                "last10_mean_return": round(float(self.episode_return[tail].mean()), 4),
                "last10_mean_progress": round(float(self.episode_progress[tail].mean()), 4),
                "first_accepting_episode": (int(np.flatnonzero(self.episode_accepting > 0)[0])
                                            if (self.episode_accepting > 0).any() else None)}


@dataclass(frozen=True)
class LearnProgress:
    """What the ``callback`` of :func:`learn` receives, about every ``check_every`` steps.

    ``best_cost`` is the cost of the best checked plan so far, ``lower_bound`` the cost objective's learned
    lower bound on every plan's cost (None with the discounted objective).
    """

    step: int
    budget: int
    episodes: int
    best_level: int
    max_level: int
    elapsed: float
    certified: bool
    best_cost: int | None = None
    lower_bound: int | None = None


@dataclass(frozen=True)
class LearnResult:
    """The outcome of :func:`learn`.

    Attributes
    ----------
    policy : Policy
        The best plan that passed the learner's check (decisions for every reachable system state), or the
        greedy policy at the end when none did.
    certified : bool
        That policy passes the learner's cheap check (the verifier is the trusted judge).
    reason : str
        Why the cheap check fails, when it does.
    stats : LearnStats
    curve : Curve
    first_certified_step : int or None
        Environment steps when a check first held.
    first_certified_seconds : float or None
        Wall seconds (from the start of :func:`learn`, compilation included) when a check first held.
    plan_cost : tuple of int or None
        ``(prefix, cycle)`` of the returned plan (deterministic scenarios, certified plans).
    plan_steps : tuple of dict
        The returned plan as STEP dicts (for ``ltlrl.render.grid.draw_plan``).
    plan_loop_start : int or None
        Index in ``plan_steps`` where the cycle starts.
    interrupted : bool
        Stopped by Ctrl-C (KeyboardInterrupt); the policy is the greedy one at that moment.
    config : LearnConfig
    seed : int or None
    model : dict
        Sizes of the product (agents, cells, joint states, options, automaton states).
    objective : str
        ``"cost"`` or ``"discounted"`` (:func:`resolved_objective`).
    history : tuple of Improvement
        Every improvement of the best checked plan: environment step, seconds, cost (the anytime curve).
    lower_bound : int or None
        Cost objective: the learned value at the start, a lower bound on the cost of *every* plan.
    proven_optimal : bool
        The returned plan's cost equals ``lower_bound``: no plan is cheaper.
    stop_reason : str
        Why learning stopped (proven optimal, no improvement for ``patience`` steps, stable, budget, ...).
    plan_env_step : int or None
        Environment steps when the returned plan was found.
    bound_history : tuple of (int, int)
        Cost objective: ``(environment step, learned lower bound)`` whenever the bound rose.
    probability : float or None
        Probability objective: the exact probability (on the true model, by the learner's own check) that
        the returned policy satisfies the task and never a forbidden proposition.
    slip_info : dict
        Probability objective: the estimated model's probability of the policy, the threshold, the rounds,
        the estimated slip model, and the steps of the most likely run where a slip can make success
        impossible (``risk``).
    """

    policy: Policy
    certified: bool
    reason: str
    stats: LearnStats
    curve: Curve
    first_certified_step: int | None
    first_certified_seconds: float | None
    plan_cost: tuple[int, int] | None
    plan_steps: tuple[dict[str, Any], ...]
    plan_loop_start: int | None
    interrupted: bool
    config: LearnConfig
    seed: int | None
    model: dict[str, Any] = field(default_factory=dict)
    objective: str = "discounted"
    history: tuple[Improvement, ...] = ()
    lower_bound: int | None = None
    proven_optimal: bool = False
    stop_reason: str = ""
    plan_env_step: int | None = None
    bound_history: tuple[tuple[int, int], ...] = ()
    probability: float | None = None
    slip_info: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        st = self.stats
        verdict = "plan passes the check" if self.certified else f"no checked plan ({self.reason})"
        if self.probability is not None:
            verdict += f", P = {self.probability:.6g}"
        cost = f", cost {self.plan_cost[0]} + {self.plan_cost[1]}" if self.plan_cost else ""
        return (f"<LearnResult: {verdict}{cost}; {st.env_steps:,} env steps, {st.episodes} episodes, "
                f"seed {self.seed}>")

    def _repr_svg_(self) -> str | None:
        """Jupyter shows the learning curve (None and a warning without matplotlib)."""
        from ltlrl.render.notebook import svg_of

        return svg_of(self)


class _Learner:
    """The mutable state of one run: the lazily grown Q table, the replay memory, cached masks.

    Rejected joint options are stored *in* the Q table as ``-inf`` (the learned mask): no update ever
    raises them again, a greedy argmax never picks them, and a max over a row ignores them.
    """

    def __init__(self, model: ProductModel, config: LearnConfig, rng: np.random.Generator) -> None:
        self.m = model
        self.cfg = config
        self.rng = rng
        n_jo = model.n_jo
        self.n_jo = n_jo
        cap = 1024
        # Row 0 is a sentinel "no state" (all -inf): padding for automaton successors.
        self.Q = np.full((cap, n_jo), config.q_init, dtype=np.float64)
        self.Q[0] = _NEG_INF
        self.n_rows = 1
        self.rows: dict[int, int] = {}
        # Permissible masks per (s, active code) as additive rows (0 permissible, -inf not);
        # id 0 = nothing permissible (used for terminal transitions).
        self.mask_ids: dict[int, int] = {}
        self.mask_add = np.full((256, n_jo), _NEG_INF, dtype=np.float64)
        self.mask_lists: list[np.ndarray] = [np.zeros(0, dtype=np.int64)]
        # Replay memory: flat Q index of (x, jo), successor rows, mask id, reward and discount.
        N = config.replay_size
        self.D = max(1, model.aut.max_branching())
        # one int64 record per transition: [flat index of (x, jo), mask id, successor rows...]
        self.r_int = np.zeros((N, 2 + self.D), dtype=np.int64)
        self.r_rd = np.zeros((N, 2), dtype=np.float64)
        self.r_count = 0
        self.updates = 0
        self.rejected = 0
        self.dead_value = float(config.dead_penalty)
        self.alpha = effective_alpha(config, model.world.slip)
        # Without slip a stored (x, jo) has one outcome, which was not rejected: it never becomes -inf.
        self.guard = model.world.slip > 0.0
        self.block = max(65536, 64 * config.batch_size * config.update_every)
        self.u = rng.random(self.block)
        self.ui = 0

    # ---------------------------------------------------------------- tables
    def row(self, sid: int) -> int:
        r = self.rows.get(sid)
        if r is None:
            r = self.n_rows
            if r >= self.Q.shape[0]:
                Q = np.full((2 * self.Q.shape[0], self.n_jo), self.cfg.q_init, dtype=np.float64)
                Q[:r] = self.Q[:r]
                self.Q = Q
            self.rows[sid] = r
            self.n_rows = r + 1
        return r

    def mask(self, key: int, cells: list[int], active: list[int]) -> int:
        mid = self.mask_ids.get(key)
        if mid is None:
            perm = self.m.permissible(cells, active)
            mid = len(self.mask_lists)
            if mid >= self.mask_add.shape[0]:
                mr = np.full((2 * self.mask_add.shape[0], self.n_jo), _NEG_INF, dtype=np.float64)
                mr[:mid] = self.mask_add[:mid]
                self.mask_add = mr
            self.mask_add[mid, perm] = 0.0
            self.mask_lists.append(perm)
            self.mask_ids[key] = mid
        return mid

    def intra(self, row: int, jo: int, r: float, terminal: bool, nrows: tuple[int, ...], s2: int,
              cells2: list[int], cons: list[tuple[int, ...]]) -> None:
        """Intra-option learning: store the step for every other joint option consistent with it."""
        m = self.m
        gamma = self.cfg.gamma
        Q = self.Q
        for combo in itertools.product(*cons):
            jo2 = 0
            code2 = 0
            nact = []
            for i, o in enumerate(combo):
                jo2 += o * m.jo_radix[i]
                a = -1 if m.term[i][o][cells2[i]] else o
                nact.append(a)
                code2 += (a + 1) * m.act_radix[i]
            if jo2 == jo or Q[row, jo2] == _NEG_INF:
                continue
            if terminal:
                self.store(row, jo2, r, 0.0, nrows, 0)
            else:
                self.store(row, jo2, r, gamma, nrows, self.mask(s2 * m.n_act + code2, cells2, nact))

    def reject(self, row: int, jo: int) -> None:
        self.Q[row, jo] = _NEG_INF
        self.rejected += 1

    # ---------------------------------------------------------------- Greedy protocol (plan check)
    def _perm_row(self, s: int, q: int, cells: list[int], active: list[int]) -> tuple[np.ndarray, int | None]:
        key = s * self.m.n_act + self.m.act_code(active)
        perm = self.mask_lists[self.mask(key, cells, active)]
        return perm, self.rows.get(s * self.m.n_q + q)

    def greedy_option(self, s: int, q: int, cells: list[int], active: list[int]) -> int | None:
        perm, row = self._perm_row(s, q, cells, active)
        if perm.size == 0:
            return None
        if row is None:
            return int(perm[0])
        vals = self.Q[row, perm]
        k = int(np.argmax(vals))
        return None if vals[k] == _NEG_INF else int(perm[k])

    def state_value(self, s: int, q: int, cells: list[int], active: list[int]) -> float:
        perm, row = self._perm_row(s, q, cells, active)
        if perm.size == 0:
            return _NEG_INF
        if row is None:
            return float(self.cfg.q_init)
        return float(self.Q[row, perm].max())

    # ---------------------------------------------------------------- replay
    def store(self, row: int, jo: int, reward: float, disc: float, nrows: tuple[int, ...], mid: int) -> None:
        i = self.r_count % self.r_int.shape[0]
        rec = self.r_int[i]
        rec[0] = row * self.n_jo + jo
        rec[1] = mid
        if self.D == 1:
            rec[2] = nrows[0]
        else:
            rec[2:] = 0
            rec[2:2 + len(nrows)] = nrows
        rd = self.r_rd[i]
        rd[0] = reward
        rd[1] = disc
        self.r_count += 1

    def replay(self, k: int) -> None:
        """One vectorized batch of ``k`` Q-learning updates from uniformly sampled transitions."""
        size = min(self.r_count, self.r_int.shape[0])
        if size == 0:
            return
        if self.ui + k > self.block:
            self.u = self.rng.random(self.block)
            self.ui = 0
        idx = (self.u[self.ui:self.ui + k] * size).astype(np.int64)
        self.ui += k
        self._update(idx)

    def sweep(self, since: int) -> None:
        """The cascade: one backward pass over the transitions stored since count ``since``.

        Applied newest first, each update sees its successor's fresh value, so a reward propagates
        along the whole stored path in one pass (transitions already overwritten are skipped).
        """
        N = self.r_int.shape[0]
        lo = max(since, self.r_count - N)
        for c in range(self.r_count - 1, lo - 1, -1):
            self._update(np.array([c % N], dtype=np.int64))

    def _update(self, idx: np.ndarray) -> None:
        k = int(idx.size)
        Q = self.Q
        rec = self.r_int[idx]
        madd = self.mask_add[rec[:, 1]]
        if self.D == 1:
            v = (Q[rec[:, 2]] + madd).max(axis=1)
        else:
            v = (Q[rec[:, 2:]] + madd[:, None, :]).max(axis=(1, 2))
        v[v == _NEG_INF] = self.dead_value  # a dead end: every permissible joint option is rejected
        rd = self.r_rd[idx]
        target = rd[:, 0] + rd[:, 1] * v
        f = rec[:, 0]
        Qf = Q.reshape(-1)
        cur = Qf[f]
        if self.guard and (bad := cur == _NEG_INF).any():  # stored, then rejected by another outcome
            cur = np.where(bad, 0.0, cur)
            new = cur + self.alpha * (target - cur)
            new[bad] = _NEG_INF
        else:
            new = cur + self.alpha * (target - cur)
        Qf[f] = new
        self.updates += k


def effective_alpha(config: LearnConfig, slip: float) -> float:
    """``config.alpha``, or when it is None: 1.0 without slip, 0.5 with slip.

    Examples
    --------
    >>> effective_alpha(LearnConfig(), 0.0), effective_alpha(LearnConfig(), 0.1)
    (1.0, 0.5)
    """
    if config.alpha is not None:
        return float(config.alpha)
    return 1.0 if slip == 0.0 else 0.5


def resolved_modes(config: LearnConfig) -> tuple[bool, bool]:
    """``(cascade, random_ties)`` after resolving the automatic settings (on without options).

    Examples
    --------
    >>> resolved_modes(LearnConfig()), resolved_modes(LearnConfig(use_options=False))
    ((False, False), (True, True))
    >>> resolved_modes(LearnConfig(cascade=True, tie_break="random"))
    (True, True)
    """
    cascade = (not config.use_options) if config.cascade is None else config.cascade
    ties = config.tie_break == "random" or (config.tie_break == "auto" and not config.use_options)
    return cascade, ties


def _seed_value(seed: int | np.random.Generator | None) -> int | None:
    return seed if isinstance(seed, int) and not isinstance(seed, bool) else None


def policy_from_check(model: ProductModel, check: PlanCheck, *, scenario_sha256: str, formula: str,
                      meta: dict[str, Any] | None = None) -> Policy:
    """Turn the decisions of a :class:`~ltlrl.learning.extract.PlanCheck` into a :class:`Policy`."""
    w = model.world
    names = [tuple(o.name for o in w.options[i]) for i in range(model.n_agents)]

    def active_names(code: int) -> tuple[str | None, ...]:
        act = [(code // r) % (o + 1) - 1 for r, o in zip(model.act_radix, model.n_opts, strict=True)]
        return tuple(None if a < 0 else names[i][a] for i, a in enumerate(act))

    decisions = {}
    for (s, q, code), jo in check.decisions.items():
        cells = w.positions(w.decode(s))
        decisions[(cells, q, active_names(code))] = tuple(names[i][o] for i, o in
                                                         enumerate(model.jo_digits[jo]))
    memory = {}
    aps = frozenset(model.aut.aps)
    for (s2, code2, q, bits), q2 in check.memory.items():
        memory[(w.positions(w.decode(s2)), active_names(code2), q, w.label_set(bits) & aps)] = q2
    return Policy(scenario_sha256, formula, w.agent_names, tuple(names), model.aut, decisions, memory,
                  meta or {})


def _run_discounted(model: ProductModel, cfg: LearnConfig, rng: np.random.Generator, anytime: Anytime,
                    curve: CurveLog, callback: Callable[[LearnProgress], None] | None) -> _Run:
    """The learning loop of the discounted objective (the LCgMQL paper's; docs/learning.md)."""
    world, aut = model.world, model.aut
    L = _Learner(model, cfg, rng)
    levels = {q: (None if model.dead[q] else model.levels[q]) for q in range(model.n_q)}
    shaping = make_shaping(cfg.shaping, levels, gamma=cfg.gamma, scale=cfg.shaping_scale)
    nq = model.n_q
    qq = np.repeat(np.arange(nq), nq)
    qn = np.tile(np.arange(nq), nq)
    shape_tab = shaping.rewards(qq, qn, 1).reshape(nq, nq).tolist()
    shape_term = shaping.rewards(qq, qn, 1, terminal=np.ones(qq.size, bool)).reshape(nq, nq).tolist()
    max_level = max([lv for lv in model.levels if lv >= 0] or [0])

    fixed = cfg.fixed_steps
    budget = fixed if fixed is not None else cfg.max_steps
    n = model.n_agents
    gamma = cfg.gamma
    eps0 = 0.3 if cfg.epsilon is None else cfg.epsilon
    eps_min, decay = cfg.epsilon_min, cfg.epsilon_decay_steps
    ep_len = 200 if cfg.episode_length is None else cfg.episode_length
    fbits = model.forbidden_bits
    acc_r, step_cost, dead_pen, move_cost = cfg.accept_reward, cfg.step_cost, cfg.dead_penalty, cfg.move_cost
    check_every = cfg.check_every
    upd_every, batch = cfg.update_every, cfg.update_every * cfg.batch_size
    accepting, dead, lv = model.accepting, model.dead, model.levels
    succ_tab, next_cell, term, jo_digits = model.succ, model.next_cell, model.term, model.jo_digits
    jo_radix, act_radix, n_act = model.jo_radix, model.act_radix, model.n_act
    encode = world.encode
    n_cells = world.n_cells
    letter, label = model.letter, model.label
    slip = world.slip
    move = world.move.tolist()
    action_tab = model.action
    intra, consistent = cfg.intra_option, model.consistent
    cascade, rand_ties = resolved_modes(cfg)

    block = 4096
    uni = rng.random(block).tolist()
    ui = 0

    best_level = 0
    last_check: PlanCheck | None = None
    stable = 0
    last_sig: Any = None
    checks = 0
    interrupted = False
    stop = "fixed steps" if fixed is not None else "budget"
    step = 0
    need_reset = True
    cells: list[int] = []
    s = q = row = code = 0
    active: list[int] = []
    ep_t = 0
    ep_ret = 0.0
    ep_best = 0
    ep_acc = 0
    ep_mark = 0
    start_cells = list(world.start)

    def end_episode() -> None:
        nonlocal best_level
        best_level = max(best_level, ep_best)
        curve.episode(ep_ret, ep_best, ep_acc, ep_t, step)

    try:
        while step < budget:
            if need_reset:
                cells = start_cells[:]
                s = encode(cells)
                bits0 = label(s, cells, s, cells)
                succs0 = () if bits0 & fbits else succ_tab[aut.initial][letter(bits0)]
                if not succs0:
                    log.warning("the task is violated by the start state's letter; nothing to learn")
                    break
                active = [-1] * n
                code = 0
                if len(succs0) == 1:
                    q = succs0[0]
                else:
                    q = max(succs0, key=lambda q2: (L.state_value(s, q2, cells, active), -q2))
                row = L.row(s * nq + q)
                ep_t, ep_ret, ep_acc = 0, 0.0, 0
                ep_mark = L.r_count
                ep_best = max(lv[q], 0)
                need_reset = False
            # --- choose the joint option (idle agents only)
            if min(active) < 0:
                key = s * n_act + code
                mid = L.mask_ids.get(key)
                if mid is None:
                    mid = L.mask(key, cells, active)
                perm = L.mask_lists[mid]
                vals = L.Q[row, perm]
                eps = eps_min if step >= decay else eps0 + (eps_min - eps0) * step / decay
                if ui + 2 > block:
                    uni = rng.random(block).tolist()
                    ui = 0
                u = uni[ui]
                ui += 1
                chosen: int | None = None  # None: a dead end, every permissible joint option is rejected
                if u < eps:
                    j = int(uni[ui] * perm.size)
                    ui += 1
                    if vals[j] == _NEG_INF:
                        ok = perm[vals != _NEG_INF]
                        if ok.size:
                            chosen = int(ok[int(uni[ui - 1] * ok.size)])
                    else:
                        chosen = int(perm[j])
                else:
                    j = int(np.argmax(vals))
                    if rand_ties and vals[j] != _NEG_INF:
                        ties = np.flatnonzero(vals == vals[j])
                        if ties.size > 1:
                            if ui + 1 > block:
                                uni = rng.random(block).tolist()
                                ui = 0
                            j = int(ties[int(uni[ui] * ties.size)])
                            ui += 1
                    if vals[j] != _NEG_INF:
                        chosen = int(perm[j])
                if chosen is None:
                    if ep_t == 0:
                        log.warning("every joint option is rejected at the start: nothing to learn")
                        break
                    end_episode()
                    need_reset = True
                    continue
                jo = chosen
                opts = jo_digits[jo]
            else:
                opts = tuple(active)
                jo = 0
                for i in range(n):
                    jo += opts[i] * jo_radix[i]
                if L.Q[row, jo] == _NEG_INF:  # a running option leads into a violation: a dead end
                    end_episode()
                    need_reset = True
                    continue
            # --- simulate one step
            if slip == 0.0:
                cells2 = [next_cell[i][opts[i]][cells[i]] for i in range(n)]
            else:
                cells2 = []
                for i in range(n):
                    if ui + 2 > block:
                        uni = rng.random(block).tolist()
                        ui = 0
                    a = action_tab[i][opts[i]][cells[i]]
                    if uni[ui] < slip:
                        a = int(uni[ui + 1] * 4)
                    ui += 2
                    cells2.append(move[cells[i]][a])
            s2 = 0
            for i in range(n - 1, -1, -1):
                s2 = s2 * n_cells + cells2[i]
            bits = label(s, cells, s2, cells2)
            succs = () if bits & fbits else succ_tab[q][letter(bits)]
            step += 1
            if not succs:
                # Rejected: learn the mask, do not store the transition, roll the simulator back.
                L.reject(row, jo)
            else:
                nact = [-1 if term[i][opts[i]][cells2[i]] else opts[i] for i in range(n)]
                code2 = 0
                for i in range(n):
                    code2 += (nact[i] + 1) * act_radix[i]
                key2 = s2 * n_act + code2
                mid2 = L.mask_ids.get(key2)
                if mid2 is None:
                    mid2 = L.mask(key2, cells2, nact)
                base = s2 * nq
                if len(succs) == 1:
                    q2 = succs[0]
                    row2 = L.row(base + q2)
                    nrows: tuple[int, ...] = (row2,)
                else:
                    nrows = tuple(L.row(base + d) for d in succs)
                    if ui + 1 > block:
                        uni = rng.random(block).tolist()
                        ui = 0
                    eps = eps_min if step >= decay else eps0 + (eps_min - eps0) * step / decay
                    if uni[ui] < eps:
                        k = int(rng.integers(len(succs)))
                    else:
                        vals = [L.state_value(s2, d, cells2, nact) for d in succs]
                        k = int(np.argmax(vals))
                    ui += 1
                    q2, row2 = succs[k], nrows[k]
                terminal = dead[q2]
                if move_cost:
                    moved = 0
                    for i in range(n):
                        if cells2[i] != cells[i]:
                            moved += 1
                    r0 = step_cost + move_cost * moved
                else:
                    r0 = step_cost
                if terminal:
                    r = r0 + dead_pen + shape_term[q][q2]
                    L.store(row, jo, r, 0.0, nrows, 0)
                else:
                    r = r0 + shape_tab[q][q2]
                    if accepting[q2]:
                        r += acc_r
                        ep_acc += 1
                    L.store(row, jo, r, gamma, nrows, mid2)
                if intra:
                    cons = [consistent[i][cells[i]][action_tab[i][opts[i]][cells[i]]] for i in range(n)]
                    if max(len(c) for c in cons) > 1:
                        L.intra(row, jo, r, terminal, nrows, s2, cells2, cons)
                ep_ret += r
                ep_t += 1
                if cascade and not terminal and (lv[q2] > ep_best or (accepting[q2] and not accepting[q])):
                    # the cascade: the automaton progressed, propagate it back over the episode at once
                    L.sweep(ep_mark)
                if lv[q2] > ep_best:
                    ep_best = lv[q2]
                cells, s, q, row, active, code = cells2, s2, q2, row2, nact, code2
                if terminal or ep_t >= ep_len:
                    end_episode()
                    need_reset = True
            if step % upd_every == 0:
                L.replay(batch)
            if step % check_every == 0 or step == budget:
                if _interrupts.count():  # a Ctrl-C that a library swallowed still stops learning
                    raise KeyboardInterrupt
                chk = greedy_plan(model, L, max_states=cfg.check_max_states)
                checks += 1
                last_check = chk
                anytime.offer(chk, step)
                if chk.accepted:
                    # With slip, equally good decisions at the many reachable states flip with the
                    # sampling noise: there, consecutive passing checks count, identical or not.
                    sig = chk.signature if slip == 0.0 else None
                    stable = stable + 1 if (sig == last_sig and stable > 0) else 1
                    last_sig = sig
                else:
                    stable = 0
                    last_sig = None
                if callback is not None:
                    callback(LearnProgress(step, budget, len(curve.returns), max(best_level, ep_best),
                                           max_level, time.perf_counter() - anytime.t0, chk.accepted,
                                           anytime.best_cost))
                if fixed is None and chk.accepted and stable >= cfg.stable_checks:
                    stop = f"the checked plan was stable for {cfg.stable_checks} checks"
                    break
    except KeyboardInterrupt:
        interrupted = True
        stop = "interrupted"
        log.info("interrupted at step %d; extracting the current greedy policy", step)

    with _interrupts.deferred():  # a Ctrl-C now is held: the policy below is what it asks to save
        final = greedy_plan(model, L, max_states=cfg.check_max_states)
    if last_check is None or final.signature != last_check.signature:
        checks += 1
    anytime.offer(final, step)
    return _Run(steps=step, updates=L.updates, episodes=len(curve.returns), checks=checks,
                rejected=L.rejected,
                product_states=L.n_rows - 1, q_bytes=int(L.Q[:L.n_rows].nbytes), final=final,
                interrupted=interrupted, stop=stop, max_level=max_level)


@dataclass
class _Run:
    """What a learning loop hands back to :func:`learn`."""

    steps: int
    updates: int
    episodes: int
    checks: int
    rejected: int
    product_states: int
    q_bytes: int
    final: PlanCheck
    interrupted: bool
    stop: str
    max_level: int
    bound: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def resolved_objective(config: LearnConfig, slip: float) -> str:
    """``"cost"`` or ``"discounted"``: ``config.objective`` with ``"auto"`` resolved (cost when slip is 0).

    Raises
    ------
    LtlrlError
        The cost objective was asked for with ``slip > 0``, or a replay its objective does not have.

    Examples
    --------
    >>> resolved_objective(LearnConfig(), 0.0), resolved_objective(LearnConfig(), 0.1)
    ('cost', 'probability')
    """
    obj = config.objective
    if obj == "auto":
        obj = "cost" if slip == 0.0 else "probability"
    if obj == "cost" and slip > 0.0:
        raise LtlrlError(f"objective 'cost' needs a deterministic scenario (slip = 0), got slip = {slip}; "
                         f"use objective = 'discounted' (or 'auto')")
    if obj != "cost" and config.tie_break == "options":
        raise LtlrlError(f"tie_break 'options' belongs to the cost objective; the {obj} objective breaks "
                         f"ties 'first', 'random' or 'auto'")
    if obj != "cost" and config.replay == "sweep":
        raise LtlrlError(f"replay 'sweep' (prioritised sweeping) belongs to the cost objective; the "
                         f"{obj} objective replays 'uniform' (or 'none')")
    if obj != "probability" and config.min_probability is not None:
        raise LtlrlError(f"min_probability belongs to the probability objective (slip > 0 or objective = "
                         f"'probability'), not to the {obj} objective")
    if slip >= 1.0:
        raise LtlrlError(f"slip = {slip}: learning needs a slip probability in [0, 1) (with slip 1 every "
                         f"move is random and no policy has any influence)")
    return obj


def _run_cost(model: ProductModel, cfg: LearnConfig, rng: np.random.Generator, anytime: Anytime,
              curve: CurveLog, callback: Callable[[LearnProgress], None] | None) -> _Run:
    """The learning loop of the cost objective (:mod:`ltlrl.learning._cost`)."""
    bounds = relaxed_bounds(model.world, model.aut, forbidden=model.world.scenario.forbidden
                            if model.world.scenario is not None else (), kind=cfg.heuristic)
    replay = "sweep" if cfg.replay == "auto" else cfg.replay
    ties = "first" if cfg.tie_break == "auto" else cfg.tie_break
    L = CostLearner(model, bounds, sweeps=cfg.batch_size * cfg.update_every, replay=replay, rng=rng,
                    ties=ties)
    fixed = cfg.fixed_steps
    budget = fixed if fixed is not None else cfg.max_steps
    max_level = max([lv for lv in model.levels if lv >= 0] or [0])

    def check() -> PlanCheck:
        dec, mem = greedy_choices(L, max_states=cfg.check_max_states)
        return greedy_plan(model, FixedChoices(model, dec, mem), max_states=cfg.check_max_states)

    def progress(step: int, accepted: bool, best: int | None, bound: float) -> None:
        if _interrupts.count():  # a Ctrl-C that a library swallowed still stops learning
            raise KeyboardInterrupt
        if callback is not None:
            best_level = max(curve.progress) if curve.progress else 0
            callback(LearnProgress(step, budget, len(curve.returns), best_level, max_level,
                                   time.perf_counter() - anytime.t0, accepted, best,
                                   None if bound == math.inf else int(bound)))

    out = run_cost(L, budget=budget, fixed=fixed is not None, episode_length=cfg.episode_length,
                   epsilon=0.0 if cfg.epsilon is None else cfg.epsilon, check_every=cfg.check_every,
                   patience=cfg.patience, check=check, anytime=anytime, curve=curve, progress=progress)
    interrupted = out["stop"] == "interrupted"
    if interrupted:
        log.info("interrupted at step %d; keeping the best checked plan", out["steps"])
    with _interrupts.deferred():  # a Ctrl-C now is held: the policy below is what it asks to save
        final = check()
        anytime.offer(final, out["steps"])
        bound = lower_bound(L)
    anytime.bound(out["steps"], bound)
    stop = out["stop"]
    if fixed is not None and stop == "budget":
        stop = "fixed steps"
    return _Run(steps=out["steps"], updates=L.updates, episodes=len(curve.returns),
                checks=out["checks"] + 1, rejected=L.rejected, product_states=len(L.E),
                q_bytes=L.table_bytes(), final=final, interrupted=interrupted, stop=stop,
                max_level=max_level, bound=bound, extra=L.describe())


def learn(scenario: Any, *, config: LearnConfig | None = None, seed: int | np.random.Generator | None = 0,
          callback: Callable[[LearnProgress], None] | None = None) -> LearnResult:
    """Learn a policy for ``scenario``'s task with LCgMQL.

    Parameters
    ----------
    scenario : Scenario
        From :func:`ltlrl.envs.load_scenario`.
    config : LearnConfig, optional
        Defaults to ``scenario.learning`` (the scenario's ``[learning]`` table over the defaults).
    seed : int, numpy Generator or None
        The run's only source of randomness; the same int gives the same policy, byte for byte.
    callback : callable, optional
        Called with a :class:`LearnProgress` about every ``check_every`` steps (progress bars).

    Returns
    -------
    LearnResult
        The *best* plan that passed the learner's check during the run (anytime: never a worse one found
        later), or, when none did, the final greedy policy.

    Raises
    ------
    LtlrlError
        Settings that do not fit the scenario (:func:`resolved_objective`).

    Notes
    -----
    A Ctrl-C (KeyboardInterrupt) during learning stops it cleanly: the best checked plan (else the current
    greedy policy) is returned with ``interrupted=True``.

    References
    ----------
    The LCgMQL paper (logically constrained guided multi-agent Q-learning with options); M. Hasanbeig et
    al., "Logically-Constrained Reinforcement Learning" (LCRL); R. S. Sutton, D. Precup, S. Singh,
    "Between MDPs and semi-MDPs", Artificial Intelligence 112 (1999); the cost objective's references are
    in :mod:`ltlrl.learning._cost`.

    Examples
    --------
    >>> from ltlrl.envs import parse_scenario
    >>> sc = parse_scenario('task = "F g & G !obs"\\nmap = ["1..", ".o.", "..G"]\\n[[agents]]\\n'
    ...                     'name = "r"\\n[propositions]\\ng = { region = "G" }\\n')
    >>> res = learn(sc, seed=1)
    >>> res.certified, res.plan_cost, res.lower_bound, res.proven_optimal
    (True, (4, 1), 5, True)
    """
    from ltlrl.automata import translate
    from ltlrl.envs import GridWorld, make_rng

    cfg = config if config is not None else scenario.learning
    anytime = Anytime()
    rng = make_rng(seed)
    objective = resolved_objective(cfg, scenario.slip)
    if objective == "probability":
        return _learn_probability(scenario, cfg, rng, seed, anytime, callback)
    world = GridWorld.from_scenario(scenario, use_options=cfg.use_options)
    aut = translate(scenario.formula)
    model = compile_model(world, aut)
    curve_log = CurveLog()
    runner = _run_cost if objective == "cost" else _run_discounted
    run = runner(model, cfg, rng, anytime, curve_log, callback)
    chosen = anytime.best if anytime.best is not None else run.final
    if objective == "cost":  # learned with the flexible primitives; said with the options that reproduce it
        with _interrupts.deferred():
            chosen = cover_with_options(model, chosen, max_states=cfg.check_max_states)
    wall = time.perf_counter() - anytime.t0
    stats = LearnStats(env_steps=run.steps, updates=run.updates, episodes=run.episodes, wall_seconds=wall,
                       checks=run.checks, rejected=run.rejected, product_states=run.product_states,
                       q_bytes=run.q_bytes, cpu_seconds=time.process_time() - anytime.c0)
    curve = Curve(np.array(curve_log.returns, dtype=np.float64), np.array(curve_log.progress, dtype=np.int64),
                  np.array(curve_log.accepting, dtype=np.int64), np.array(curve_log.steps, dtype=np.int64),
                  np.array(curve_log.end, dtype=np.int64), run.max_level)
    seed_v = _seed_value(seed)
    with _interrupts.deferred():
        policy = policy_from_check(model, chosen, scenario_sha256=scenario.sha256, formula=scenario.task,
                                   meta={"source": "ltlrl learn", "seed": seed_v, "env_steps": run.steps,
                                         "certified_by_learner": chosen.accepted})
    bound = None if run.bound is None or run.bound == math.inf else int(run.bound)
    proven = bool(bound is not None and chosen.accepted and chosen.cost is not None
                  and sum(chosen.cost) <= bound)
    return LearnResult(policy=policy, certified=chosen.accepted, reason=chosen.reason, stats=stats,
                       curve=curve, first_certified_step=anytime.first_step,
                       first_certified_seconds=anytime.first_seconds, plan_cost=chosen.cost,
                       plan_steps=chosen.steps, plan_loop_start=chosen.loop_start,
                       interrupted=run.interrupted, config=cfg, seed=seed_v,
                       model={**model.describe(), **run.extra}, objective=objective,
                       history=tuple(anytime.history), lower_bound=bound, proven_optimal=proven,
                       stop_reason=run.stop, plan_env_step=anytime.best_step,
                       bound_history=tuple(anytime.bounds))


def _learn_probability(scenario: Any, cfg: LearnConfig, rng: np.random.Generator,
                       seed: int | np.random.Generator | None, anytime: Anytime,
                       callback: Callable[[LearnProgress], None] | None) -> LearnResult:
    """The probability objective (:mod:`ltlrl.learning._slip`)."""
    from ltlrl.envs import GridWorld
    from ltlrl.learning._slip import (
        check_passes,
        likely_run,
        make_policy,
        objective_automaton,
        run_probability,
    )

    world = GridWorld.from_scenario(scenario, use_options=False)
    forbidden = tuple(scenario.forbidden)
    aut = objective_automaton(scenario.formula, forbidden)
    fixed = cfg.fixed_steps
    budget = fixed if fixed is not None else cfg.max_steps

    def progress(step: int, total: int, p: float) -> None:
        if callback is not None:
            callback(LearnProgress(step, total, 0, 0, 0, time.perf_counter() - anytime.t0, p > 0.0))

    out = run_probability(world, aut, forbidden=forbidden, budget=budget, fixed=fixed is not None,
                          episode_length=200 if cfg.episode_length is None else cfg.episode_length,
                          epsilon=cfg.epsilon, rng=rng, progress=progress)
    threshold = cfg.min_probability
    p = out.probability
    certified = check_passes(p, exact=out.exact, threshold=threshold)
    if threshold is None:
        reason = "" if certified else "the learned policy satisfies the task with probability 0"
    else:
        reason = "" if certified else (f"the learned policy's exact probability {p:.6g} is below the "
                                       f"required minimum {threshold:g}")
    seed_v = _seed_value(seed)
    with _interrupts.deferred():
        steps, loop, risk = likely_run(out)
        policy = make_policy(out, scenario_sha256=scenario.sha256, formula=scenario.task,
                             meta={"source": "ltlrl learn", "seed": seed_v, "env_steps": out.steps,
                                   "certified_by_learner": certified, "objective": "maximal probability",
                                   "probability": p, "slip": world.slip})
    wall = time.perf_counter() - anytime.t0
    stats = LearnStats(env_steps=out.steps, updates=0, episodes=out.episodes, wall_seconds=wall,
                       checks=out.rounds, rejected=0, product_states=out.tables.n,
                       q_bytes=int(out.tables.cand.nbytes), cpu_seconds=time.process_time() - anytime.c0)
    curve = Curve(np.array(out.returns, dtype=np.float64), np.zeros(len(out.returns), dtype=np.int64),
                  np.array(out.ep_accepting, dtype=np.int64), np.array(out.ep_steps, dtype=np.int64),
                  np.array(out.ep_end, dtype=np.int64), 0)
    history = tuple(Improvement(h["env_step"], h["seconds"], h["seconds"], None, None)
                    for h in out.history[:1])
    info = {"method": "model-based: estimated slip model, policy iteration on the accepting-visit reward, "
                      "exact check on the true model",
            "probability": p, "exact": out.exact, "model_probability": out.model_probability,
            "min_probability": threshold,
            "rounds": out.history, "estimated_slip_model": out.theta.round(6).tolist(),
            "chain_states": int(out.reached.shape[0]), "residual": out.residual, "risk": risk,
            "automaton_states": aut.n_states}
    model = {"agents": world.n_agents, "cells": world.n_cells, "joint_states": world.n_joint,
             "automaton_states": aut.n_states, "product_states": out.tables.n,
             "options_per_agent": [5] * world.n_agents}
    return LearnResult(policy=policy, certified=certified, reason=reason, stats=stats, curve=curve,
                       first_certified_step=out.best_step if certified else None,
                       first_certified_seconds=None, plan_cost=None, plan_steps=steps, plan_loop_start=loop,
                       interrupted=out.interrupted, config=cfg, seed=seed_v, model=model,
                       objective="probability", history=history, stop_reason=out.stop,
                       plan_env_step=out.best_step, probability=p, slip_info=info)
