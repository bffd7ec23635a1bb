"""The independent verifier: policy-induced system ⊗ Büchi automata of φ and ¬φ, SCC emptiness, invariants.

It rebuilds the model from the scenario, translates the formula afresh, explores the system the policy
induces (:mod:`ltlrl.verify.induced`) and decides the task two ways — an accepting cycle in the product with
the automaton of φ, and emptiness of the product with the automaton of ¬φ — plus, for a single lasso, the
automaton-free lasso semantics (:func:`ltlrl.ltl.evaluate`). Disagreement is an
:class:`~ltlrl.errors.InconsistencyError`, never a silent pick.
"""

from __future__ import annotations

import functools
import logging
import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ltlrl._style import letter_text
from ltlrl.automata import BuchiAutomaton, available_backends, translate
from ltlrl.envs.scenario import Scenario, load_scenario
from ltlrl.envs.world import GridWorld
from ltlrl.errors import InconsistencyError, PolicyError, RunDirError, UnknownPropositionError, did_you_mean
from ltlrl.ltl import And, Atom, Finally, Formula, Globally, Not, evaluate, parse, to_string
from ltlrl.policy import Policy, policy_sha256, read_policy
from ltlrl.verify._graph import best_lasso
from ltlrl.verify.certificate import Certificate, Counterexample, Lasso, Step
from ltlrl.verify.induced import MAX_INDUCED_STATES, Defect, InducedSystem, build_induced, check_policy_fits

__all__ = ["Product", "build_product", "clear_translation_cache", "verify_policy", "verify_run"]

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


def build_product(system: InducedSystem, aut: BuchiAutomaton) -> Product:
    """The reachable product of ``system`` and ``aut`` (integer encodings; one successor lookup per edge)."""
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
    succ = system.succ
    k = 0
    while k < len(xs):
        x, q = xs[k], qs[k]
        row = table[q]
        out = []
        for x2, bits, _p in succ[x]:
            base = x2 * nq
            for q2 in row[letter(bits)]:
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


def _conjuncts(f: Formula) -> list[Formula]:
    if isinstance(f, And):
        return _conjuncts(f.left) + _conjuncts(f.right)
    return [f]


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
    for c in _conjuncts(scenario.formula):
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
) -> Certificate:
    """Model-check ``policy`` on ``scenario``: the task and the invariants, on every reachable state.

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

    Returns
    -------
    Certificate
        ``verdict`` ``"certified"`` when the policy can always go on, every run satisfies φ (the product with
        the automaton of ¬φ is empty) and no reachable step makes a forbidden proposition true.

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
    if mask:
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
    certified = complete and negation_empty and all(holds_ok.values())

    witness: Lasso | None = None
    cost: tuple[int, int] | None = None
    if lasso is not None:
        path, cycle = lasso
        cost = (len(path) - 1, len(cycle))
        nodes = path[:-1] + cycle
        pre, cyc = runs.steps([prod.xs[k] for k in nodes], [prod.qs[k] for k in nodes], len(path) - 1)
        witness = Lasso(tuple(pre), tuple(cyc), "phi")

    cex: Counterexample | None = None
    if not certified:
        cex = _counterexample(scenario, system, runs, nprod, nlasso, first_bad, bit, deterministic)

    t4 = time.perf_counter()
    seconds = t4 - t0
    timings = {"model": t1 - t0, "translate": t2 - t1, "induced": t3 - t2, "check": t4 - t3}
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
        seconds=seconds,
        timings=timings,
        _views={"system": system, "phi": (prod, lasso, aut), "not_phi": (nprod, nlasso, neg)},
    )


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
) -> Certificate:
    """Verify the policy of a run directory (``RUN_DIR/scenario.toml`` and ``RUN_DIR/policy.json``).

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
