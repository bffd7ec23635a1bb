"""The independent verifier: policy-induced system ⊗ Büchi automata of φ and ¬φ, SCC emptiness, invariants.

It rebuilds the model from the scenario, translates the formula afresh, explores the system the policy
induces (:mod:`ltlrl.verify.induced`) and decides the task two ways — an accepting cycle in the product with
the automaton of φ, and emptiness of the product with the automaton of ¬φ — plus, for a single lasso, the
automaton-free lasso semantics (:func:`ltlrl.ltl.evaluate`). Disagreement is an
:class:`~ltlrl.errors.InconsistencyError`, never a silent pick.
"""

from __future__ import annotations

import functools
import itertools
import logging
import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any, cast

import numpy as np

from ltlrl._style import letter_text
from ltlrl.automata import BuchiAutomaton, available_backends, translate
from ltlrl.automata.ldba import MAX_LDBA_STATES
from ltlrl.envs.scenario import Scenario, load_scenario
from ltlrl.envs.world import GridWorld
from ltlrl.errors import (
    AutomatonTooLarge,
    InconsistencyError,
    LtlrlError,
    PolicyError,
    RunDirError,
    UnknownPropositionError,
    did_you_mean,
)
from ltlrl.ltl import (
    TRUE,
    And,
    Atom,
    Finally,
    Formula,
    Globally,
    Not,
    conjuncts,
    evaluate,
    parse,
    to_string,
    with_invariants,
)
from ltlrl.policy import Policy, policy_sha256, read_policy
from ltlrl.verify._graph import best_lasso
from ltlrl.verify.certificate import NOTIONS, Certificate, Counterexample, Lasso, Step
from ltlrl.verify.induced import MAX_INDUCED_STATES, Defect, InducedSystem, build_induced, check_policy_fits
from ltlrl.verify.probability import (
    LU_MAX_UNKNOWNS,
    TOLERANCE,
    Solved,
    chain_of,
    formula_probability,
    most_probable_path,
)

__all__ = ["SECOND_OPINION_MAX", "Product", "build_product", "clear_translation_cache", "safety_formula",
           "verify_policy", "verify_run"]

#: Products up to this many states get a second in-house opinion on P(task and safe): the subset +
#: breakpoint route when the first one was the plain deterministic product (disagreement: exit 3).
SECOND_OPINION_MAX = 20_000

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class Product:
    """The explicit product of an induced system with a Büchi automaton (reachable part).

    Node ``k`` is the pair ``(xs[k], qs[k])``: induced state and automaton state after reading the letter
    of arriving there (the product convention). ``adj[k]`` lists successor nodes; ``initial`` the nodes
    ``(0, q0)`` with ``q0`` a successor of the initial state on ``L_0``.
    """

    xs: tuple[int, ...]
    qs: tuple[int, ...]
    adj: tuple[tuple[int, ...], ...]
    initial: tuple[int, ...]
    accepting: tuple[bool, ...]

    @property
    def n_states(self) -> int:
        """Number of reachable product states."""
        return len(self.xs)

    @property
    def n_edges(self) -> int:
        """Number of product edges."""
        return sum(len(a) for a in self.adj)


def build_product(system: InducedSystem, aut: BuchiAutomaton, *, method: str = "auto") -> Product:
    """The reachable product of ``system`` and ``aut`` (integer encodings; one successor lookup per edge).

    ``method="auto"`` builds it a BFS level at a time with numpy when the system carries its CSR arrays
    (``ltlrl.verify._product_np``), else (and with ``"loop"``) by the reference loop; same nodes, same
    numbering, same successor order (a test compares them).
    """
    world = system.world
    pos = [world.aps.index(ap) if ap in world.aps else -1 for ap in aut.aps]
    cache: dict[int, int] = {}

    def letter(bits: int) -> int:
        code = cache.get(bits)
        if code is None:
            code = 0
            for j, b in enumerate(pos):
                if b >= 0 and bits >> b & 1:
                    code |= 1 << j
            cache[bits] = code
        return code

    table = aut.successor_rows()  # lazy: only the letters the system produces are evaluated
    nq = aut.n_states
    ids: dict[int, int] = {}
    xs: list[int] = []
    qs: list[int] = []
    adj: list[tuple[int, ...]] = []
    init = []
    for q0 in table[aut.initial][letter(system.init_label)]:
        ids[q0] = len(xs)
        xs.append(0)
        qs.append(q0)
        init.append(ids[q0])
    edges = getattr(system, "edges", None)
    span = 1 << len(world.aps)
    if edges is not None and method != "loop":
        from ltlrl.verify._product_np import product_arrays

        def moves_of(q: int, bits: int) -> tuple[int, ...]:
            return tuple(table[q][letter(bits)])

        xs_a, qs_a, adj_ptr, adj_dst = product_arrays(edges, qs, system.n_states, nq, moves_of, span)
        adj_l, bounds = adj_dst.tolist(), adj_ptr.tolist()
        qs_l = qs_a.tolist()
        acc = aut.accepting
        return Product(
            xs=tuple(xs_a.tolist()),
            qs=tuple(qs_l),
            adj=tuple(tuple(adj_l[a:b]) for a, b in itertools.pairwise(bounds)),
            initial=tuple(init),
            accepting=tuple(q in acc for q in qs_l),
        )
    if edges is not None:  # the explorer's CSR arrays, as plain lists: no edge tuples needed
        ptr_l, dst_l, bits_l = edges[0].tolist(), edges[1].tolist(), edges[2].tolist()

        def row_of(x: int) -> Iterable[tuple[int, int]]:
            a, b = ptr_l[x], ptr_l[x + 1]
            return zip(dst_l[a:b], bits_l[a:b], strict=True)
    else:
        succ = system.succ

        def row_of(x: int) -> Iterable[tuple[int, int]]:
            return ((x2, bits) for x2, bits, _p in succ[x])

    moves: dict[int, tuple[int, ...]] = {}  # (q, label bits) -> successors: one lookup per pair, not per edge
    k = 0
    while k < len(xs):
        x, q = xs[k], qs[k]
        qbase = q * span
        out = []
        for x2, bits in row_of(x):
            base = x2 * nq
            q2s = moves.get(qbase + bits)
            if q2s is None:
                q2s = moves[qbase + bits] = tuple(table[q][letter(bits)])
            for q2 in q2s:
                key = base + q2
                v = ids.get(key)
                if v is None:
                    v = ids[key] = len(xs)
                    xs.append(x2)
                    qs.append(q2)
                out.append(v)
        adj.append(tuple(out))
        k += 1
    acc = aut.accepting
    return Product(
        xs=tuple(xs), qs=tuple(qs), adj=tuple(adj), initial=tuple(init), accepting=tuple(q in acc for q in qs)
    )


# ---------------------------------------------------------------------------------------------------------
# steps


class _NominalRun:
    """The slip-free run of an induced Markov chain, as a system with one edge per node on it."""

    def __init__(self, system: InducedSystem) -> None:
        world = system.world
        n = world.n_agents
        act = [world.option_action(i) for i in range(n)]
        self.world, self.init_label = world, system.init_label
        self.succ: dict[int, tuple[tuple[int, int, float], ...]] = {}
        x = 0
        while x not in self.succ:
            joint, cells = system.chosen[x], system.cells[x]
            self.succ[x] = ()
            if joint is None or not system.succ[x]:
                break
            want = tuple(int(world.move[cells[i], act[i][cells[i], joint[i]]]) for i in range(n))
            edge = next((e for e in system.succ[x] if system.cells[e[0]] == want), None)
            if edge is None:  # slip = 1: the intended move itself may have probability 0
                break
            self.succ[x] = (edge,)
            x = edge[0]


def _nominal_cost(system: InducedSystem, aut: BuchiAutomaton) -> tuple[int, int] | None:
    """``(prefix, cycle)`` of the slip-free run (every robot's intended move), per "Plan cost of a lasso";
    None when that run does not satisfy the task (or the policy cannot go on along it)."""
    prod = build_product(cast(InducedSystem, _NominalRun(system)), aut)
    lasso = best_lasso(prod.adj, prod.initial, prod.accepting)
    return None if lasso is None else (len(lasso[0]) - 1, len(lasso[1]))


class _Runs:
    """Turns node sequences of the induced system (or of a product) into STEP lists."""

    def __init__(self, system: InducedSystem) -> None:
        self.s = system
        self.w = system.world

    def edge_label(self, x: int, x2: int) -> int:
        for w, bits, _p in self.s.succ[x]:
            if w == x2:
                return bits
        raise AssertionError(f"no edge {x} -> {x2}")  # pragma: no cover

    def options(self, x: int) -> tuple[str | None, ...]:
        src = self.s.chosen[x] if self.s.chosen[x] is not None else self.s.active[x]
        assert src is not None
        return tuple(None if o < 0 else self.w.option_names(i)[o] for i, o in enumerate(src))

    def steps(
        self, xs: Sequence[int], autos: Sequence[int], loop_at: int | None, first_label: int | None = None
    ) -> tuple[list[Step], list[Step]]:
        """Steps of the node sequence ``xs`` (automaton values ``autos``); the last node's successor is
        ``xs[loop_at]`` (None: the run stops). The loop is rotated by one when its re-entry letter differs
        from the first arrival's, so that ``prefix · cycle^ω`` is exactly the run's word."""
        xs, autos = list(xs), list(autos)
        labels = [self.s.init_label if first_label is None else first_label]
        labels += [self.edge_label(xs[k - 1], xs[k]) for k in range(1, len(xs))]
        if loop_at is not None:
            back = self.edge_label(xs[-1], xs[loop_at])
            if back != labels[loop_at]:
                xs.append(xs[loop_at])
                autos.append(autos[loop_at])
                labels.append(back)
                loop_at += 1
        out = [
            Step(t, self.w.positions(self.s.cells[x]), self.options(x), tuple(sorted(self.w.label_set(b))), a)
            for t, (x, a, b) in enumerate(zip(xs, autos, labels, strict=True))
        ]
        if loop_at is None:
            return out, []
        return out[:loop_at], out[loop_at:]

    def walk_on(self, seq: list[int]) -> tuple[list[int], int | None]:
        """Extend a path by always taking the first successor, until a node repeats or the run stops."""
        where: dict[int, int] = {}
        for k, x in enumerate(seq):
            where.setdefault(x, k)  # the first visit: a path may close its loop on its last node
        if len(where) != len(seq):  # the path itself closes a loop (last node seen before)
            return seq[:-1], where[seq[-1]]
        cur = seq[-1]
        while True:
            succ = self.s.succ[cur]
            if not succ:
                return seq, None
            nxt = succ[0][0]
            if nxt in where:
                return seq, where[nxt]
            where[nxt] = len(seq)
            seq.append(nxt)
            cur = nxt

    def tree_path(self, x: int) -> list[int]:
        out = [x]
        while self.s.parent[out[-1]] != -1:
            out.append(self.s.parent[out[-1]])
        return out[::-1]


# ---------------------------------------------------------------------------------------------------------
# words


def _fmt_cell(c: tuple[int, int]) -> str:
    return f"({c[0]}, {c[1]})"


def _fmt_label(bits: int, world: GridWorld) -> str:
    return letter_text(world.label_set(bits))


def _explain_props(
    scenario: Scenario, world: GridWorld, props: Iterable[str], prev: Sequence[int], cur: Sequence[int]
) -> list[str]:
    """Why each of ``props`` holds on the step ``prev -> cur``, in words."""
    specs = {p.name: p for p in scenario.propositions}
    names = world.agent_names
    out = []
    for p in props:
        spec = specs.get(p)
        kind = spec.kind if spec is not None else ""
        if kind == "obstacle":
            for i, c in enumerate(cur):
                if world.obstacle[c]:
                    out.append(f"agent {names[i]} enters obstacle at {_fmt_cell(world.cells[c])}")
        elif kind == "collision":
            n = len(cur)
            for i in range(n):
                for j in range(i + 1, n):
                    if cur[i] == cur[j]:
                        out.append(
                            f"agents {names[i]} and {names[j]} collide at {_fmt_cell(world.cells[cur[i]])}"
                        )
                    elif cur[i] == prev[j] and cur[j] == prev[i]:
                        out.append(
                            f"agents {names[i]} and {names[j]} swap cells {_fmt_cell(world.cells[prev[i]])}"
                            f" and {_fmt_cell(world.cells[prev[j]])}"
                        )
        else:
            where = f"region {spec.region}" if spec is not None and spec.region else p
            who = [i for i in range(len(cur)) if world.cell_bits[i, cur[i]] >> world.aps.index(p) & 1]
            for i in who:
                out.append(
                    f"agent {names[i]} enters {where} at {_fmt_cell(world.cells[cur[i]])} (forbidden: {p})"
                )
            if not who:
                out.append(f"{p} holds")
    return out


def _reach_phrase(scenario: Scenario, p: str) -> str:
    spec = next((s for s in scenario.propositions if s.name == p), None)
    if spec is not None and spec.kind == "region":
        if spec.agent is not None:
            return f"agent {spec.agent} never reaches {p} (region {spec.region})"
        return f"no agent ever reaches {p} (region {spec.region})"
    return f"{p} never holds"


def _task_hints(
    scenario: Scenario, prefix: list[frozenset[str]], cycle: list[frozenset[str]], loop_t: int
) -> list[str]:
    """Which top-level conjuncts of the task fail on the lasso word, in words where the shape is known."""
    hints = []
    ever = set().union(*prefix, *cycle)
    looped = set().union(*cycle)
    for c in conjuncts(scenario.formula):
        if evaluate(c, prefix, cycle):
            continue
        if isinstance(c, Finally) and isinstance(c.arg, Atom) and c.arg.name not in ever:
            hints.append(_reach_phrase(scenario, c.arg.name))
        elif (
            isinstance(c, Globally)
            and isinstance(c.arg, Finally)
            and isinstance(c.arg.arg, Atom)
            and c.arg.arg.name not in looped
        ):
            p = c.arg.arg.name
            hints.append(f"{p} does not hold again and again (it never holds on the loop from t={loop_t})")
        else:
            hints.append(f"{to_string(c)} does not hold on this run")
    return hints


# ---------------------------------------------------------------------------------------------------------
# the verifier


@functools.lru_cache(maxsize=64)
def _translate(formula: Formula, backend: str) -> BuchiAutomaton:
    """The verifier's own translation, once per formula and backend per process (automata are immutable)."""
    return translate(formula, backend=backend)


def clear_translation_cache() -> None:
    """Forget the verifier's translations (benchmarks use it to time cold checks)."""
    _translate.cache_clear()


@functools.lru_cache(maxsize=8)
def _resolve_backend(backend: str) -> str:
    if backend == "auto":
        return "spot" if "spot" in available_backends() else "builtin"
    return backend


def _invariant_props(scenario: Scenario, extra: Iterable[str]) -> tuple[str, ...]:
    out: list[str] = []
    for p in (*scenario.forbidden, *extra):
        if p not in scenario.aps:
            raise UnknownPropositionError(
                f"invariant proposition {p!r} is not defined by scenario "
                f"{scenario.name}{did_you_mean(p, scenario.aps)} (defined: "
                f"{', '.join(scenario.aps)})"
            )
        if p not in out:
            out.append(p)
    return tuple(out)


def _check_matches(scenario: Scenario, policy: Policy, source: str) -> None:
    if policy.scenario_sha256 != scenario.sha256:
        raise PolicyError(
            f"{source}: scenario_sha256: the policy was made for another scenario file (sha256 "
            f"{policy.scenario_sha256[:12]}…, but {scenario.path or scenario.name} has "
            f"{scenario.sha256[:12]}…); "
            f"verify it against the scenario it was made for (or re-check its decisions on the changed "
            f"scenario: ltlrl verify RUN_DIR --scenario EDITED.toml --recheck)"
        )
    try:
        pf = parse(policy.formula)
    except Exception as exc:  # validated by read_policy; a hand-built Policy may still be odd
        raise PolicyError(f"{source}: formula: {exc}") from None
    if pf != scenario.formula:
        raise PolicyError(
            f"{source}: formula: the policy was made for {policy.formula!r}, but the "
            f"scenario's task is {scenario.task!r}"
        )


def verify_policy(
    scenario: Scenario,
    policy: Policy,
    *,
    backend: str = "auto",
    invariants: Iterable[str] = (),
    max_states: int = MAX_INDUCED_STATES,
    source: str = "policy.json",
    min_probability: float | None = None,
    notion: str | None = None,
    max_automaton_states: int = MAX_LDBA_STATES,
) -> Certificate:
    """Model-check ``policy`` on ``scenario``: the task and the invariants, on every reachable state,
    and the exact probabilities P(task), P(safe) and P(task and safe) of its induced Markov chain.

    Parameters
    ----------
    scenario : Scenario
        The scenario (its sha256 must equal the policy's ``scenario_sha256``).
    policy : Policy
        The policy to check.
    backend : {"auto", "builtin", "spot"}
        The LTL-to-Büchi translation used for φ and ¬φ.
    invariants : iterable of str
        Propositions forbidden everywhere, besides ``scenario.forbidden``.
    max_states : int
        Cap on the explored induced states.
    source : str
        Name of the policy in error messages.
    min_probability : float in [0, 1], optional
        Certify when P(task and safe) is at least this (the ``probability`` notion; 1.0 is
        ``almost-surely``).
    notion : {"surely", "almost-surely", "probability"}, optional
        What "certified" means. Default: ``surely`` for slip 0 (every path; the probabilities are 0 or 1
        and agree with it), ``almost-surely`` for slip > 0, ``probability`` when ``min_probability < 1``.
    max_automaton_states : int
        Cap on the limit-deterministic automata behind the probabilities.

    Returns
    -------
    Certificate
        ``surely``: ``verdict`` ``"certified"`` when the policy can always go on, every run satisfies φ (the
        product with the automaton of ¬φ is empty) and no reachable step makes a forbidden proposition true.
        ``almost-surely``: when P(task and safe) = 1, decided by graph analysis alone. ``probability``:
        when P(task and safe) ≥ ``min_probability``. ``probability`` holds the three numbers.

    Raises
    ------
    PolicyError, UnknownPropositionError
        Bad input: the policy does not fit the scenario (sha256, formula, agents, options, cells).
    InconsistencyError
        When the two automata (or the lasso semantics) disagree: a bug, reported loudly.

    Examples
    --------
    >>> from ltlrl.envs import parse_scenario
    >>> from ltlrl.policy import Policy
    >>> sc = parse_scenario('task = "F goal & G !obs"\\nmap = ["1.G"]\\n[[agents]]\\nname = "r1"\\n'
    ...                     '[propositions]\\ngoal = { agent = "r1", region = "G" }\\n')
    >>> aut = translate(sc.formula, backend="builtin")
    >>> decide = {(((0, 0),), m, (None,)): ("right",) for m in range(aut.n_states)}
    >>> decide |= {(((0, 1),), m, (None,)): ("right",) for m in range(aut.n_states)}
    >>> decide |= {(((0, 2),), m, (None,)): ("stay",) for m in range(aut.n_states)}
    >>> names = ("up", "down", "left", "right", "stay")
    >>> policy = Policy(sc.sha256, sc.task, ("r1",), (names,), aut, decide)
    >>> cert = verify_policy(sc, policy, backend="builtin")
    >>> cert.verdict, cert.plan_cost
    ('certified', (2, 1))
    """
    t0 = time.perf_counter()
    notion, min_probability = _notion(notion, min_probability, slip=scenario.slip if isinstance(
        scenario, Scenario) else 0.0)
    if not isinstance(policy, Policy):
        raise TypeError(f"verify_policy expects an ltlrl.policy.Policy, got {type(policy).__name__}")
    if not isinstance(scenario, Scenario):
        raise TypeError(f"verify_policy expects an ltlrl.envs.Scenario, got {type(scenario).__name__}")
    _check_matches(scenario, policy, source)
    props = _invariant_props(scenario, invariants)
    world = GridWorld.from_scenario(scenario)
    check_policy_fits(world, policy, source=source)
    t1 = time.perf_counter()
    used = _resolve_backend(backend)
    aut = _translate(scenario.formula, used)
    neg = _translate(Not(scenario.formula), used)
    t2 = time.perf_counter()
    system = build_induced(world, policy, max_states=max_states)
    t3 = time.perf_counter()
    prod = build_product(system, aut)
    nprod = build_product(system, neg)
    lasso = best_lasso(prod.adj, prod.initial, prod.accepting)
    nlasso = best_lasso(nprod.adj, nprod.initial, nprod.accepting)
    accepts = lasso is not None
    negation_empty = nlasso is None
    complete = system.complete
    deterministic = system.deterministic
    formula_text = to_string(scenario.formula)
    runs = _Runs(system)

    # the independent opinions must agree
    if complete and deterministic and accepts != negation_empty:
        raise InconsistencyError(
            f"formula {formula_text!r}: the policy's single run is "
            f"{'accepted' if accepts else 'rejected'} by "
            f"the automaton of φ but the product with the automaton of ¬φ is "
            f"{'empty' if negation_empty else 'non-empty'} (backend {used}); the translations disagree"
        )
    if complete and negation_empty and not accepts:
        raise InconsistencyError(
            f"formula {formula_text!r}: no run of the induced system satisfies φ, yet none satisfies ¬φ "
            f"(backend {used}); the translations disagree"
        )
    semantic: bool | None = None
    if complete and deterministic:
        seq, loop_at = runs.walk_on([0])
        assert loop_at is not None
        pre, cyc = runs.steps(seq, [system.memory[x] for x in seq], loop_at)
        word = Lasso(tuple(pre), tuple(cyc)).word()
        semantic = evaluate(scenario.formula, *word)
        if semantic != accepts:
            raise InconsistencyError(
                f"formula {formula_text!r}: the lasso semantics says the policy's run "
                f"{'satisfies' if semantic else 'violates'} φ, the automata say the opposite (backend {used})"
            )

    # invariants on every reachable step
    bit = {p: 1 << world.aps.index(p) for p in props}
    mask = sum(bit.values())
    holds_ok = {p: True for p in props}
    first_bad: tuple[int, int, int] | None = None  # (t, v, w): step v -> w (v = -1: the initial letter)
    if system.init_label & mask:
        first_bad = (0, -1, 0)
        for p, b in bit.items():
            if system.init_label & b:
                holds_ok[p] = False
    edges = system.edges
    if mask and edges is not None:  # the same scan over the CSR arrays (edges in node order, then row order)
        hit = np.flatnonzero(edges[2] & mask)
        if len(hit):
            seen = int(np.bitwise_or.reduce(edges[2][hit]))
            for p, b in bit.items():
                if seen & b:
                    holds_ok[p] = False
            if first_bad is None:
                e = int(hit[0])
                v = int(np.searchsorted(edges[0], e, side="right")) - 1
                first_bad = (system.depth(v) + 1, v, int(edges[1][e]))
    elif mask:
        # nodes are numbered in BFS order, so the first offending edge found leaves a shallowest node
        for v, out in enumerate(system.succ):
            for w, bits, _p in out:
                if bits & mask:
                    for p, b in bit.items():
                        if bits & b:
                            holds_ok[p] = False
                    if first_bad is None:
                        first_bad = (system.depth(v) + 1, v, w)
    inv = {f"!{p}": ok for p, ok in holds_ok.items()}
    surely = complete and negation_empty and all(holds_ok.values())
    t_prob = time.perf_counter()
    solved, prob_json = _probabilities(
        scenario, system, props, used, accepts=accepts, negation_empty=negation_empty,
        invariants_hold=all(holds_ok.values()), surely=surely, max_automaton_states=max_automaton_states)
    t_prob = time.perf_counter() - t_prob
    both = prob_json["both"]
    if notion == "surely":
        certified = surely
    elif notion == "almost-surely":
        certified = prob_json["qualitative"]["both"] == "one"
    else:
        assert min_probability is not None
        first = solved.get("both")
        exact = None if first is None else first.exact
        certified = (exact >= Fraction(min_probability)) if exact is not None else both >= min_probability

    witness: Lasso | None = None
    cost: tuple[int, int] | None = None
    if lasso is not None:
        path, cycle = lasso
        cost = (len(path) - 1, len(cycle))
    if not deterministic:  # the shortest accepting lasso over slip paths is no plan: the slip-free run
        cost = _nominal_cost(system, aut)
    if lasso is not None:
        nodes = path[:-1] + cycle
        pre, cyc = runs.steps([prod.xs[k] for k in nodes], [prod.qs[k] for k in nodes], len(path) - 1)
        witness = Lasso(tuple(pre), tuple(cyc), "phi")

    cex: Counterexample | None = None
    solved_both = solved.get("both")
    if not certified and notion != "surely" and not deterministic and solved_both is not None:
        cex = _probable_counterexample(scenario, system, runs, solved_both, bit)
    if not certified and cex is None:
        cex = _counterexample(scenario, system, runs, nprod, nlasso, first_bad, bit, deterministic)

    t4 = time.perf_counter()
    seconds = t4 - t0
    timings = {"model": t1 - t0, "translate": t2 - t1, "induced": t3 - t2, "check": t4 - t3 - t_prob,
               "probability": t_prob}
    log.debug("verified %s in %.4f s: %s", scenario.name, seconds, "certified" if certified else "violated")
    return Certificate(
        verdict="certified" if certified else "violated",
        formula=formula_text,
        scenario_name=scenario.name,
        scenario_sha256=scenario.sha256,
        policy_sha256=policy_sha256(policy),
        backend=used,
        agents=tuple(world.agent_names),
        deterministic=deterministic,
        automaton_states=aut.n_states,
        negation_states=neg.n_states,
        induced_states=system.n_states,
        induced_transitions=system.n_transitions,
        product_states=prod.n_states,
        product_edges=prod.n_edges,
        negation_product_states=nprod.n_states,
        negation_product_edges=nprod.n_edges,
        accepts=accepts,
        negation_empty=negation_empty,
        complete=complete,
        invariants=inv,
        evaluate=semantic,
        witness=witness,
        counterexample=cex,
        plan_cost=cost,
        plan_cost_of="run" if deterministic else "slip-free run",
        seconds=seconds,
        timings=timings,
        notion=notion,
        min_probability=min_probability,
        probability=prob_json,
        _views={"system": system, "phi": (prod, lasso, aut), "not_phi": (nprod, nlasso, neg),
                "probability": solved},
    )


def _notion(notion: str | None, min_probability: float | None, *, slip: float) -> tuple[str, float | None]:
    """The notion to check and its threshold, from the arguments and the scenario's slip."""
    if min_probability is not None:
        if isinstance(min_probability, bool) or not isinstance(min_probability, (int, float)) or not (
                0.0 <= min_probability <= 1.0):
            raise LtlrlError(f"min_probability must be a probability in [0, 1], got {min_probability!r}")
        min_probability = float(min_probability)
    if notion is not None and notion not in NOTIONS:
        raise LtlrlError(f"notion must be one of {', '.join(NOTIONS)}, got {notion!r}")
    if notion == "surely":
        if min_probability is not None:
            raise LtlrlError("a minimal probability does not go with the 'surely' notion (every path)")
        return "surely", None
    if notion == "almost-surely":
        if min_probability not in (None, 1.0):
            raise LtlrlError(f"'almost-surely' means probability 1, not {min_probability}")
        return "almost-surely", 1.0
    if notion == "probability" and min_probability is None:
        raise LtlrlError("the 'probability' notion needs min_probability")
    if min_probability is not None:
        return ("almost-surely", 1.0) if min_probability == 1.0 else ("probability", min_probability)
    return ("almost-surely", 1.0) if slip > 0 else ("surely", None)


def safety_formula(props: Sequence[str]) -> Formula:
    """``G (!p1 & !p2 & ...)`` (``G true`` without propositions): no forbidden proposition ever holds."""
    body: Formula = TRUE
    for p in props:
        body = Not(Atom(p)) if body == TRUE else And(body, Not(Atom(p)))
    return Globally(body)


def _probabilities(
    scenario: Scenario,
    system: InducedSystem,
    props: Sequence[str],
    backend: str,
    *,
    accepts: bool,
    negation_empty: bool,
    invariants_hold: bool,
    surely: bool,
    max_automaton_states: int,
) -> tuple[dict[str, Solved | None], dict[str, Any]]:
    """P(task), P(safe), P(both) of the induced chain, checked against the qualitative verdicts."""
    chain = chain_of(system)
    formulas = {"task": scenario.formula, "safe": safety_formula(props),
                "both": with_invariants(scenario.formula, props)}
    solved: dict[str, Solved | None] = {}
    try:
        for key, f in formulas.items():
            if key == "both" and f == formulas["task"]:
                solved[key] = solved["task"]
                continue
            solved[key] = formula_probability(chain, _translate(f, backend),
                                              max_automaton_states=max_automaton_states)
    except AutomatonTooLarge as exc:
        if not system.deterministic:
            raise AutomatonTooLarge(f"{exc} (the probabilities of a Markov chain need it; the cap is "
                                    f"{max_automaton_states:,} states: ltlrl verify --max-automaton-states "
                                    f"N, or --surely for the every-path check alone)") from None
        solved = {}  # a single lasso: its probabilities are its verdicts (0 or 1)
    complete = system.complete
    if solved:
        values = {k: v.value for k, v in solved.items() if v is not None}
        qual = {k: v.qualitative for k, v in solved.items() if v is not None}
        method = ("limit-deterministic" if any(v is not None and v.route.startswith("limit") for v in
                                                solved.values()) else "deterministic") + \
            " automaton product, bottom SCCs, " + (
                "sparse LU" if all(v is None or v.unknowns <= LU_MAX_UNKNOWNS for v in solved.values())
                else "ILU-preconditioned BiCGSTAB (sparse LU if it stalls)")
    else:
        det = {"task": complete and accepts, "safe": complete and invariants_hold, "both": surely}
        values = {k: 1.0 if ok else 0.0 for k, ok in det.items()}
        qual = {k: "one" if ok else "zero" for k, ok in det.items()}
        method = "single lasso (the automata are too large for the product; 0 or 1 from the verdict)"
    formula_text = to_string(scenario.formula)
    # the qualitative verdicts and the numbers must agree
    problems = []
    if surely and qual["both"] != "one":
        problems.append(f"every path satisfies the task and the invariants, yet P(both) = {values['both']}")
    if complete and negation_empty and qual["task"] != "one":
        problems.append(f"no run violates the task, yet P(task) = {values['task']}")
    if not accepts and qual["task"] != "zero":
        problems.append(f"no run satisfies the task, yet P(task) = {values['task']}")
    if complete and invariants_hold and qual["safe"] != "one":
        problems.append(f"the invariants hold on every reachable step, yet P(safe) = {values['safe']}")
    if not invariants_hold and qual["safe"] == "one":
        problems.append("a reachable step breaks an invariant, yet P(safe) = 1")
    if system.deterministic and complete and (qual["both"] == "one") != surely:
        problems.append(f"the single run {'satisfies' if surely else 'violates'} the task and invariants, "
                        f"yet P(both) = {values['both']}")
    t, sf, b = values["task"], values["safe"], values["both"]
    if b > min(t, sf) + TOLERANCE or b < t + sf - 1 - TOLERANCE:
        problems.append(f"P(both) = {b} is not between P(task) + P(safe) - 1 and min(P(task), P(safe)) "
                        f"({t}, {sf})")
    second = None
    first = solved.get("both")
    if first is not None and first.route.startswith("deterministic") and not system.deterministic and \
            first.product_states <= SECOND_OPINION_MAX:  # a single lasso has the verdict as its check
        try:
            other: Solved | None = formula_probability(
                chain, _translate(formulas["both"], backend), route="breakpoint",
                max_automaton_states=max_automaton_states)
        except AutomatonTooLarge:
            other = None  # no second opinion within the cap
        second = None if other is None else other.route
        if other is not None and (abs(other.value - first.value) > TOLERANCE or
                                  other.qualitative != first.qualitative):
            problems.append(f"P(both) is {first.value} by the deterministic product, {other.value} by the "
                            f"limit-deterministic one")
    if problems:
        raise InconsistencyError(f"formula {formula_text!r}: the probabilities disagree with the other "
                                 f"checks (backend {backend}): " + "; ".join(problems))
    exact = {k: str(v.exact) for k, v in solved.items() if v is not None and v.exact is not None
             and v.qualitative == "between"}
    out: dict[str, Any] = {
        "task": values["task"],
        "safe": values["safe"],
        "both": values["both"],
        "method": method,
        "tolerance": TOLERANCE,
        "residual": max((v.residual for v in solved.values() if v is not None), default=0.0),
        "chain_states": system.n_states,
        "chain_transitions": system.n_transitions,
        "qualitative": qual,
        "exact": exact or None,
        "product_states": {k: v.product_states for k, v in solved.items() if v is not None},
        "automaton_states": {k: v.automaton_states for k, v in solved.items() if v is not None},
        "second_opinion": second,
        "formulas": {k: to_string(f) for k, f in formulas.items()},
    }
    return solved, out


def _probable_counterexample(
    scenario: Scenario, system: InducedSystem, runs: _Runs, solved: Solved, bit: dict[str, int]
) -> Counterexample | None:
    """The most probable violating run prefix of the chain (Dijkstra on -log p), as a counterexample."""
    found = most_probable_path(solved)
    if found is None:
        return None
    xs, _qs, prob, how = found
    world = system.world
    pre, _ = runs.steps(xs, [system.memory[x] for x in xs], None)
    at = pre[-1].t
    defects = {d.node: d for d in system.defects}
    mask = sum(bit.values())
    last_bits = world.label_bits(pre[-1].label)
    if how == "dead" and xs[-1] in defects and not system.succ[xs[-1]] and not last_bits & mask:
        d = defects[xs[-1]]
        return Counterexample(tuple(pre), (), "policy", kind=d.kind,
                              reason=_defect_reason(scenario, system, d, at), at=at, probability=prob)
    if how == "dead" and last_bits & mask:
        props = [p for p, b in bit.items() if last_bits & b]
        prev = world.cells_of(pre[-2].positions) if len(pre) > 1 else world.cells_of(pre[-1].positions)
        words = _explain_props(scenario, world, props, prev, world.cells_of(pre[-1].positions))
        return Counterexample(tuple(pre), (), "policy", kind="invariant",
                              reason=f"t={at}: " + "; ".join(words), at=at, probability=prob)
    formula_text = to_string(scenario.formula)
    if how == "dead":
        reason = f"t={at}: after this step {formula_text} can no longer hold"
    else:
        reason = (f"t={at}: the run enters a bottom component of the chain where {formula_text} fails "
                  f"with probability 1")
    return Counterexample(tuple(pre), (), "policy", kind="task", reason=reason, at=at, probability=prob)


def _defect_reason(scenario: Scenario, system: InducedSystem, d: Defect, t: int) -> str:
    world = system.world
    names = world.agent_names
    x = d.node
    pos = ", ".join(_fmt_cell(world.cells[c]) for c in system.cells[x])
    act = ", ".join("idle" if a < 0 else world.option_names(i)[a] for i, a in enumerate(system.active[x]))
    m = system.memory[x]
    if d.kind == "incomplete":
        return (
            f"t={t}: policy incomplete at positions [{pos}], automaton {m}, active [{act}]: the policy "
            f"has no decision for this state"
        )
    if d.kind == "not_initiable":
        chosen = system.chosen[x]
        assert chosen is not None
        parts = [
            f"the policy chooses {world.option_names(i)[chosen[i]]!r} for agent {names[i]} at "
            f"{_fmt_cell(world.cells[system.cells[x][i]])}, where it cannot be started"
            for i in d.agents
        ]
        return f"t={t}: " + "; ".join(parts)
    lab = _fmt_label(d.label, world)
    before = d.memory_before
    if d.kind == "stuck":
        return (
            f"t={t}: the policy's memory is stuck: its automaton has no successor of state {before} on "
            f"{lab} (arriving at [{pos}])"
        )
    return (
        f"t={t}: the policy's memory automaton has several successors of state {before} on {lab} "
        f"({', '.join(map(str, d.successors))}) and the policy has no memory entry choosing one "
        f"(arriving at [{pos}])"
    )


def _counterexample(
    scenario: Scenario,
    system: InducedSystem,
    runs: _Runs,
    nprod: Product,
    nlasso: tuple[list[int], list[int]] | None,
    first_bad: tuple[int, int, int] | None,
    bit: dict[str, int],
    deterministic: bool,
) -> Counterexample:
    world = system.world
    defect = system.defects[0] if system.defects else None
    dt = system.depth(defect.node) if defect is not None else None
    if first_bad is not None and (dt is None or first_bad[0] <= dt):
        _t, v, w = first_bad
        seq = [0] if v < 0 else [*runs.tree_path(v), w]
        seq, loop_at = runs.walk_on(seq)
        pre, cyc = runs.steps(seq, [system.memory[x] for x in seq], loop_at)
        mask = sum(bit.values())
        bad_step = next(s for s in pre + cyc if world.label_bits(s.label) & mask)
        at = bad_step.t
        # the cells before and after the offending step
        k = (pre + cyc).index(bad_step)
        allsteps = pre + cyc
        cur = world.cells_of(allsteps[k].positions)
        prev = world.cells_of(allsteps[k - 1].positions) if k > 0 else cur
        props = [p for p, b in bit.items() if world.label_bits(bad_step.label) & b]
        words = _explain_props(scenario, world, props, prev, cur)
        return Counterexample(
            tuple(pre), tuple(cyc), "policy", kind="invariant", reason=f"t={at}: " + "; ".join(words), at=at
        )
    if defect is not None:
        assert dt is not None
        seq = runs.tree_path(defect.node)
        pre, _ = runs.steps(seq, [system.memory[x] for x in seq], None)
        return Counterexample(
            tuple(pre),
            (),
            "policy",
            kind=defect.kind,
            reason=_defect_reason(scenario, system, defect, dt),
            at=dt,
        )
    assert nlasso is not None
    path, cycle = nlasso
    nodes = path[:-1] + cycle
    pre, cyc = runs.steps([nprod.xs[k] for k in nodes], [nprod.qs[k] for k in nodes], len(path) - 1)
    lw = Lasso(tuple(pre), tuple(cyc))
    prefix_w, cycle_w = lw.word()
    hints = _task_hints(scenario, prefix_w, cycle_w, cyc[0].t)
    loop = f"t={cyc[0].t}..{cyc[-1].t}"
    if deterministic:
        head = f"the run loops forever ({loop}) without visiting an accepting state"
    else:
        head = (
            f"some run of the Markov chain (with slips; below) loops forever ({loop}) and violates the task"
        )
    reason = head + (": " + "; ".join(hints) if hints else "")
    return Counterexample(tuple(pre), tuple(cyc), "not_phi", kind="task", reason=reason, at=None)


def verify_run(
    run_dir: str | os.PathLike[str],
    *,
    backend: str = "auto",
    invariants: Iterable[str] = (),
    max_states: int = MAX_INDUCED_STATES,
    min_probability: float | None = None,
    notion: str | None = None,
    max_automaton_states: int = MAX_LDBA_STATES,
) -> Certificate:
    """Verify the policy of a run directory (``RUN_DIR/scenario.toml`` and ``RUN_DIR/policy.json``).

    The keyword arguments are those of :func:`verify_policy`.

    Raises
    ------
    RunDirError
        When the folder or one of the two files is missing.
    ScenarioError, PolicyError
        For malformed files.
    """
    d = Path(run_dir)
    if not d.is_dir():
        raise RunDirError(
            f"{str(d)!r} is not a run directory (expected a folder with scenario.toml and "
            f"policy.json, as written by 'ltlrl learn' or 'ltlrl plan')"
        )
    # only what is not there at all is "missing"; a directory, a symlink loop or an unreadable file in
    # its place is reported precisely by the readers below
    missing = [f for f in ("scenario.toml", "policy.json") if not os.path.lexists(d / f)]
    if missing:
        raise RunDirError(
            f"run directory {str(d)!r} lacks {' and '.join(missing)} (a run directory holds "
            f"scenario.toml and policy.json, as written by 'ltlrl learn' or 'ltlrl plan')"
        )
    scenario = load_scenario(d / "scenario.toml")
    policy = read_policy(d / "policy.json")
    return verify_policy(
        scenario,
        policy,
        backend=backend,
        invariants=invariants,
        max_states=max_states,
        source=str(d / "policy.json"),
        min_probability=min_probability,
        notion=notion,
        max_automaton_states=max_automaton_states,
    )


def _doctest_certificate() -> Certificate:
    """A small certified certificate for doctests (one agent walking right to its goal)."""
    from ltlrl.envs import parse_scenario

    sc = parse_scenario(
        'task = "F goal & G !obs"\nmap = ["1.G"]\n[[agents]]\nname = "r1"\n'
        '[propositions]\ngoal = { agent = "r1", region = "G" }\n'
    )
    aut = translate(sc.formula, backend="builtin")
    decide: dict[Any, tuple[str, ...]] = {}
    for m in range(aut.n_states):
        decide[(((0, 0),), m, (None,))] = ("right",)
        decide[(((0, 1),), m, (None,))] = ("right",)
        decide[(((0, 2),), m, (None,))] = ("stay",)
    names = ("up", "down", "left", "right", "stay")
    return verify_policy(sc, Policy(sc.sha256, sc.task, ("r1",), (names,), aut, decide), backend="builtin")
