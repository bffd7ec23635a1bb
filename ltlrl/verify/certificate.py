"""Certificates (schema ``ltlrl.certificate/2``): verdict, notion, probabilities, sizes, witness, evidence.

The JSON schema is documented in docs/reference.md; other tools rely on it. Steps use the shared STEP
shape ``{"t", "positions", "options", "label", "automaton"}`` of docs/architecture.md. Version 2 adds
``notion`` (which of "surely", "almost surely", "with probability ≥ P" was checked), ``min_probability``
and ``probability``; :func:`upgrade_certificate` reads version-1 files into the version-2 shape.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ltlrl._style import letter_text

__all__ = [
    "CERTIFICATE_SCHEMA",
    "CERTIFICATE_SCHEMAS",
    "NOTIONS",
    "VERDICTS",
    "Certificate",
    "Counterexample",
    "Lasso",
    "Step",
    "upgrade_certificate",
]

#: The schema version written into every certificate.
CERTIFICATE_SCHEMA = "ltlrl.certificate/2"

#: Every schema version :func:`upgrade_certificate` reads.
CERTIFICATE_SCHEMAS = ("ltlrl.certificate/1", "ltlrl.certificate/2")

#: What "certified" means: every path satisfies the task (``surely``, the only notion of version 1), the
#: probability of the task and the invariants is 1 (``almost-surely``, by graph analysis alone), or it
#: is at least ``min_probability`` (``probability``).
NOTIONS = ("surely", "almost-surely", "probability")

#: The two verdicts.
VERDICTS = ("certified", "violated")


@dataclass(frozen=True)
class Step:
    """One step of a run: where the agents are, what they run next, the letter read here, automaton state.

    ``label`` is the set of propositions true on arrival here (``L_t`` of the product convention) and
    ``automaton`` the automaton state after reading it (``q_t``); which automaton is said by the enclosing
    :class:`Lasso` (``automaton_of``).
    """

    t: int
    positions: tuple[tuple[int, int], ...]
    options: tuple[str | None, ...]
    label: tuple[str, ...]
    automaton: int

    def to_json(self) -> dict[str, Any]:
        """The STEP JSON object."""
        return {
            "t": self.t,
            "positions": [list(p) for p in self.positions],
            "options": list(self.options),
            "label": list(self.label),
            "automaton": self.automaton,
        }


@dataclass(frozen=True)
class Lasso:
    """A run ``prefix · cycle^ω`` as steps (``cycle`` empty for a run that cannot go on).

    ``automaton_of`` says whose states the steps' ``automaton`` fields are: ``"phi"`` (the automaton of the
    formula), ``"not_phi"`` (of its negation) or ``"policy"`` (the policy's memory).
    """

    prefix: tuple[Step, ...]
    cycle: tuple[Step, ...]
    automaton_of: str = "phi"

    @property
    def steps(self) -> tuple[Step, ...]:
        """Prefix then cycle."""
        return self.prefix + self.cycle

    def word(self) -> tuple[list[frozenset[str]], list[frozenset[str]]]:
        """The lasso word ``(prefix letters, cycle letters)``."""
        return [frozenset(s.label) for s in self.prefix], [frozenset(s.label) for s in self.cycle]

    def to_json(self) -> dict[str, Any]:
        """``{"prefix": [STEP], "cycle": [STEP], "automaton_of": ...}``."""
        return {
            "prefix": [s.to_json() for s in self.prefix],
            "cycle": [s.to_json() for s in self.cycle],
            "automaton_of": self.automaton_of,
        }


#: Kinds of counterexample: the task fails, an invariant fails, or the policy cannot go on.
COUNTEREXAMPLE_KINDS = ("task", "invariant", "incomplete", "not_initiable", "stuck", "ambiguous")


@dataclass(frozen=True)
class Counterexample(Lasso):
    """A run showing a violation; ``kind`` (one of ``task, invariant, incomplete, not_initiable, stuck,
    ambiguous``), ``reason`` in words, and ``at`` the offending step's ``t`` (None for ``task``).

    ``probability`` is set for the most probable violating prefix of a Markov chain (then ``cycle`` is
    empty): the probability that a run starts with exactly these steps."""

    kind: str = "task"
    reason: str = ""
    at: int | None = None
    probability: float | None = None

    def to_json(self) -> dict[str, Any]:
        """The lasso JSON plus ``kind``, ``reason``, ``at`` (and ``probability`` for a chain's prefix)."""
        out = super().to_json()
        out.update(kind=self.kind, reason=self.reason, at=self.at)
        if self.probability is not None:
            out["probability"] = self.probability
        return out


@dataclass(frozen=True)
class Certificate:
    """The verifier's result. ``to_json()`` gives the documented certificate; ``explain()`` the prose.

    Attributes
    ----------
    verdict : str
        ``"certified"`` or ``"violated"``.
    formula : str
        The task formula (from the scenario), printed in LTL syntax.
    scenario_name, scenario_sha256, policy_sha256 : str
    backend : str
        The translation backend that built the automata (``"builtin"`` or ``"spot"``).
    agents : tuple of str
    deterministic : bool
        The induced system is a single lasso (slip = 0); else it is a Markov chain and "certified" means
        every path satisfies the task.
    automaton_states, negation_states : int
        States of the automata of φ and ¬φ.
    induced_states, induced_transitions : int
    product_states, product_edges, negation_product_states, negation_product_edges : int
    accepts : bool
        Some run of the induced system satisfies φ (an accepting cycle is reachable in the product).
    negation_empty : bool
        No run satisfies ¬φ (the product with the automaton of ¬φ is empty).
    complete : bool
        The policy can always go on (a decision everywhere, initiable options, memory always moves).
    invariants : mapping
        ``"!p" -> bool`` for every forbidden proposition ``p``.
    evaluate : bool or None
        For a deterministic complete system, the automaton-free check of the run's lasso word (a third
        opinion); None otherwise.
    witness : Lasso or None
        An accepting run of the product with φ's automaton (the policy's run when deterministic).
    counterexample : Counterexample or None
        When violated: the earliest problem found.
    plan_cost : (int, int) or None
        ``(prefix, cycle)`` per "Plan cost of a lasso" in docs/architecture.md: of the policy's run
        (slip 0), or of its slip-free run for a Markov chain (every robot moving as intended; None when
        that run does not satisfy the task). ``plan_cost_of`` says which: ``"run"`` or ``"slip-free run"``.
    seconds : float
        Wall time of the check (rebuilding the model, translating, exploring, checking).
    timings : mapping
        Seconds per phase: ``model`` (scenario to GridWorld, policy fit), ``translate`` (φ and ¬φ),
        ``induced`` (exploring the system), ``check`` (products, emptiness, invariants, witness),
        ``probability`` (the three probabilities).
    notion : str
        What ``verdict`` was decided on (one of :data:`NOTIONS`).
    min_probability : float or None
        The threshold of the ``probability`` notion (1.0 for ``almost-surely``; None for ``surely``).
    probability : mapping or None
        ``{"task", "safe", "both", "method", "tolerance", "residual", "chain_states",
        "chain_transitions", ...}`` (docs/reference.md): P(task), P(no forbidden proposition ever holds)
        and P(both) of the induced Markov chain.
    """

    verdict: str
    formula: str
    scenario_name: str
    scenario_sha256: str
    policy_sha256: str
    backend: str
    agents: tuple[str, ...]
    deterministic: bool
    automaton_states: int
    negation_states: int
    induced_states: int
    induced_transitions: int
    product_states: int
    product_edges: int
    negation_product_states: int
    negation_product_edges: int
    accepts: bool
    negation_empty: bool
    complete: bool
    invariants: Mapping[str, bool]
    evaluate: bool | None
    witness: Lasso | None
    counterexample: Counterexample | None
    plan_cost: tuple[int, int] | None
    seconds: float
    plan_cost_of: str = "run"
    timings: Mapping[str, float] = field(default_factory=dict, compare=False)
    notion: str = "surely"
    min_probability: float | None = None
    probability: Mapping[str, Any] | None = None
    _views: Any = field(default=None, compare=False, repr=False)

    @property
    def induced_system(self) -> Any:
        """The explored :class:`~ltlrl.verify.InducedSystem` (None for a certificate read back from JSON)."""
        return None if self._views is None else self._views["system"]

    @property
    def certified(self) -> bool:
        """``verdict == "certified"``."""
        return self.verdict == "certified"

    @property
    def exit_code(self) -> int:
        """0 certified, 1 violated (the CLI's exit codes)."""
        return 0 if self.certified else 1

    def to_json(self) -> dict[str, Any]:
        """The certificate as JSON-ready data (schema ``ltlrl.certificate/2``; see docs/reference.md).

        Examples
        --------
        >>> sorted(_example().to_json())[:6]
        ['agents', 'automaton', 'backend', 'checks', 'counterexample', 'deterministic']
        """
        return {
            "schema": CERTIFICATE_SCHEMA,
            "verdict": self.verdict,
            "notion": self.notion,
            "min_probability": self.min_probability,
            "probability": None if self.probability is None else dict(self.probability),
            "formula": self.formula,
            "scenario": self.scenario_name,
            "scenario_sha256": self.scenario_sha256,
            "policy_sha256": self.policy_sha256,
            "backend": self.backend,
            "agents": list(self.agents),
            "deterministic": self.deterministic,
            "automaton": {"states": self.automaton_states, "negation_states": self.negation_states},
            "induced": {"states": self.induced_states, "transitions": self.induced_transitions},
            "product": {
                "states": self.product_states,
                "edges": self.product_edges,
                "negation_states": self.negation_product_states,
                "negation_edges": self.negation_product_edges,
            },
            "checks": {
                "accepts": self.accepts,
                "negation_empty": self.negation_empty,
                "complete": self.complete,
                "invariants": dict(self.invariants),
                "evaluate": self.evaluate,
            },
            "witness": None if self.witness is None else self.witness.to_json(),
            "counterexample": None if self.counterexample is None else self.counterexample.to_json(),
            "plan_cost": None
            if self.plan_cost is None
            else {"prefix": self.plan_cost[0], "cycle": self.plan_cost[1]},
            "plan_cost_of": self.plan_cost_of,
            "seconds": round(self.seconds, 6),
            "timings": {k: round(v, 6) for k, v in self.timings.items()},
        }

    def explain(self, *, max_steps: int = 60) -> str:
        """The human summary: verdict, sizes, time; for a violation, what went wrong and a step table.

        Examples
        --------
        >>> print(_example().explain().splitlines()[0])
        certified: the policy satisfies F goal
        """
        return _explain(self, max_steps=max_steps)


# ---------------------------------------------------------------------------------------------------------
# prose

    def _repr_svg_(self) -> str | None:
        """SVG for Jupyter; None (IPython then shows the text) when matplotlib or dot is missing."""
        from ltlrl.render.notebook import svg_of

        return svg_of(self)

def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def _fmt_time(seconds: float) -> str:
    return f"{seconds * 1000:.1f} ms" if seconds < 1 else f"{seconds:.2f} s"


def step_table(
    steps: Sequence[Step],
    agents: Sequence[str],
    *,
    loop_start: int | None = None,
    mark: int | None = None,
    automaton_header: str = "q",
    max_steps: int = 60,
) -> str:
    """A plain-text table of steps: t, one position column per agent, options, label, automaton state.

    Examples
    --------
    >>> s = [Step(0, ((0, 0),), ("right",), (), 0), Step(1, ((0, 1),), ("stay",), ("goal",), 1)]
    >>> print(step_table(s, ["r1"], loop_start=1))
         t  r1      options  label   q
         0  (0, 0)  right    ∅       0
       ↻ 1  (0, 1)  stay     {goal}  1
    """
    rows = []
    for s in steps:
        pos = [f"({r}, {c})" for r, c in s.positions]
        opts = ", ".join("idle" if o is None else o for o in s.options)
        lab = letter_text(s.label)
        rows.append([str(s.t), *pos, opts, lab, str(s.automaton)])
    header = ["t", *agents, "options", "label", automaton_header]
    shown = rows
    cut = None
    if len(rows) > max_steps:
        half = max_steps // 2
        shown = rows[:half] + rows[-half:]
        cut = half
    widths = [max(len(r[k]) for r in [header, *shown]) for k in range(len(header))]

    def fmt(cells: list[str], marker: str) -> str:
        parts = [cells[0].rjust(widths[0])] + [c.ljust(w) for c, w in zip(cells[1:], widths[1:], strict=True)]
        return (f"  {marker:>2} " + "  ".join(parts)).rstrip()

    lines = [fmt(header, "")]
    for k, r in enumerate(shown):
        if cut is not None and k == cut:
            lines.append(f"     … {len(rows) - 2 * cut} more steps …")
        t = int(r[0])
        marker = (
            "✗"
            if mark is not None and t == mark
            else ("↻" if loop_start is not None and t == loop_start else "")
        )
        lines.append(fmt(r, marker))
    return "\n".join(lines)


def format_probability(p: float) -> str:
    """A probability for people: 6 significant digits, exactly ``0`` and ``1`` as such.

    Examples
    --------
    >>> format_probability(0.8932047265674126), format_probability(1.0), format_probability(1e-12)
    ('0.893205', '1', '1e-12')
    """
    return "0" if p == 0 else "1" if p == 1 else f"{p:.6g}"


def _required(cert: Certificate) -> str:
    if cert.notion == "almost-surely":
        return "1 (almost surely)"
    return f"{format_probability(cert.min_probability or 0.0)} (--min-probability)"


def _explain(cert: Certificate, *, max_steps: int) -> str:
    out = []
    inv = ", ".join(cert.invariants) if cert.invariants else "none"
    pr = cert.probability
    probabilistic = cert.notion != "surely" and pr is not None
    if cert.certified and probabilistic:
        assert pr is not None
        how = ("almost surely (with probability 1)" if cert.notion == "almost-surely"
               else f"with probability {format_probability(pr['both'])} ≥ {_required(cert)}")
        out.append(f"certified: the policy satisfies {cert.formula} and the invariants {how}")
        out.append(f"  invariants: {inv}")
    elif cert.certified:
        every = "" if cert.deterministic else " on every path of the Markov chain"
        out.append(f"certified: the policy satisfies {cert.formula}{every}")
        out.append(f"  invariants hold on every reachable state: {inv}")
    elif probabilistic:
        assert pr is not None
        out.append(f"violated: P(task and safe) = {format_probability(pr['both'])} < {_required(cert)}")
        pcex = cert.counterexample
        if pcex is not None:
            pp = "" if pcex.probability is None else f" (probability {format_probability(pcex.probability)})"
            out.append(f"  most probable violating run{pp}: {pcex.reason}")
    else:
        assert cert.counterexample is not None
        out.append(f"violated: {cert.counterexample.reason}")
        failed = [k for k, ok in cert.invariants.items() if not ok]
        checks = []
        if not cert.complete:
            checks.append("the policy cannot always go on")
        if not cert.negation_empty:
            checks.append(
                f"some run violates {cert.formula}"
                if not cert.deterministic
                else f"the run violates {cert.formula}"
            )
        if failed:
            checks.append(f"invariants {', '.join(failed)} fail" if len(failed) > 1
                          else f"invariant {failed[0]} fails")
        if checks:
            out.append("  failed: " + "; ".join(checks))
    out.append(
        f"  scenario {cert.scenario_name} (sha256 {cert.scenario_sha256[:12]}…), "
        f"policy sha256 {cert.policy_sha256[:12]}…"
    )
    if pr is not None:
        out.append(f"  P(task) = {format_probability(pr['task'])}, "
                   f"P(safe) = {format_probability(pr['safe'])}, "
                   f"P(task and safe) = {format_probability(pr['both'])}  ({pr['method']}; residual ≤ "
                   f"{pr['tolerance']:g}{', exact rationals' if pr.get('exact') else ''})")
    kind = "a single lasso" if cert.deterministic else "a Markov chain"
    out.append(
        f"  automaton of φ: {_plural(cert.automaton_states, 'state')}, of ¬φ: "
        f"{_plural(cert.negation_states, 'state')} ({cert.backend}); induced system: "
        f"{_plural(cert.induced_states, 'state')}, {_plural(cert.induced_transitions, 'transition')} "
        f"({kind}); products: {cert.product_states} + {cert.negation_product_states} states"
    )
    of = "" if cert.plan_cost_of == "run" else f" of the {cert.plan_cost_of}"
    if cert.plan_cost is not None:
        p, c = cert.plan_cost
        out.append(f"  plan cost{of}: prefix {p} + cycle {c} = {p + c} steps")
    elif of:
        out.append(f"  the {cert.plan_cost_of} (every move as intended) does not satisfy the task")
    out.append(f"  checked in {_fmt_time(cert.seconds)}")
    cex = cert.counterexample
    if cex is not None:
        header = {"phi": "q", "not_phi": "q¬φ", "policy": "m"}[cex.automaton_of]
        out.append("")
        what = "counterexample (↻ marks where the loop starts; ✗ the offending step):"
        if not cex.cycle:
            what = "counterexample (the run stops at ✗):"
        if cex.probability is not None:
            mark = "the task now fails with probability 1" if cex.kind == "task" else "the failing step"
            what = (f"most probable violating run prefix, probability {format_probability(cex.probability)} "
                    f"(✗: {mark}):")
        out.append(what)
        loop = cex.cycle[0].t if cex.cycle else None
        out.append(
            step_table(
                cex.steps,
                cert.agents,
                loop_start=loop,
                mark=cex.at,
                automaton_header=header,
                max_steps=max_steps,
            )
        )
        if cex.cycle:
            out.append(f"     … then back to t={cex.cycle[0].t}, forever")
        column = {
            "phi": "q: state of the automaton of φ",
            "not_phi": "q¬φ: state of the automaton of ¬φ",
            "policy": "m: the policy's memory state",
        }[cex.automaton_of]
        out.append(f"  ({column}; label: the propositions true on arrival)")
    return "\n".join(out)


def upgrade_certificate(obj: Mapping[str, Any]) -> dict[str, Any]:
    """A certificate JSON object of any known schema version, in the shape of the current one.

    Version 1 had no ``notion``, ``min_probability`` nor ``probability``: its verdict was always "every
    path" (``surely``).

    Raises
    ------
    ValueError
        For an unknown schema.

    Examples
    --------
    >>> old = {"schema": "ltlrl.certificate/1", "verdict": "certified"}
    >>> new = upgrade_certificate(old)
    >>> new["schema"], new["notion"], new["probability"]
    ('ltlrl.certificate/2', 'surely', None)
    """
    schema = obj.get("schema")
    if schema not in CERTIFICATE_SCHEMAS:
        raise ValueError(f"unknown certificate schema {schema!r}; known: {', '.join(CERTIFICATE_SCHEMAS)}")
    out = dict(obj)
    if schema == "ltlrl.certificate/1":
        out.update(schema=CERTIFICATE_SCHEMA, notion="surely", min_probability=None, probability=None)
    # written before plan_cost_of: a chain's plan_cost was its shortest accepting lasso over slip paths
    out.setdefault("plan_cost_of", "run" if out.get("deterministic", True) else "shortest slip path")
    return out


def _example() -> Certificate:
    step = Step(0, ((0, 0),), ("stay",), ("goal",), 1)
    return Certificate(
        verdict="certified",
        formula="F goal",
        scenario_name="demo",
        scenario_sha256="0" * 64,
        policy_sha256="1" * 64,
        backend="builtin",
        agents=("r1",),
        deterministic=True,
        automaton_states=2,
        negation_states=1,
        induced_states=1,
        induced_transitions=1,
        product_states=1,
        product_edges=1,
        negation_product_states=1,
        negation_product_edges=1,
        accepts=True,
        negation_empty=True,
        complete=True,
        invariants={"!obs": True},
        evaluate=True,
        witness=Lasso((), (step,)),
        counterexample=None,
        plan_cost=(0, 1),
        seconds=0.001,
    )
