"""Re-check a policy's decisions on a changed world: "an obstacle at (1, 2): does the old plan still work?"

A policy is pinned to the exact scenario it was made for (``scenario_sha256``); :func:`verify_policy`
refuses any other. :func:`recheck_policy` deliberately lifts that pin: it keeps the policy's decisions
and memory, and checks them on an *edited* scenario with the same agents and options — the map, the
regions, the starts, the task, the invariants or the slip may differ. Decisions at cells that are now
walls (or off the grid) no longer apply and are dropped (and reported); every other decision is used as
it is, so the verdict says exactly what the old policy does in the new world. The independent verifier
does the checking; nothing here knows about the learner or the planner.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from ltlrl.envs.grid import Cell
from ltlrl.envs.scenario import Scenario
from ltlrl.errors import PolicyError
from ltlrl.policy import Policy
from ltlrl.verify.certificate import Certificate, Lasso
from ltlrl.verify.check import verify_policy
from ltlrl.verify.induced import MAX_INDUCED_STATES

__all__ = ["Recheck", "recheck_policy", "scenario_changes"]


def _cells(cells: Iterable[Cell]) -> str:
    return ", ".join(f"({r}, {c})" for r, c in sorted(cells))


def _kind(scenario: Scenario, cell: Cell) -> str:
    g = scenario.grid
    if not (0 <= cell[0] < g.height and 0 <= cell[1] < g.width):
        return "off the grid"
    if cell in g.walls:
        return "wall"
    if cell in g.obstacles:
        return "obstacle"
    return "free"


def scenario_changes(before: Scenario, after: Scenario) -> list[str]:
    """What differs between two scenarios, in words, one change per item (empty: the same model).

    Examples
    --------
    >>> from ltlrl.envs import parse_scenario
    >>> a = parse_scenario('task = "F g"\\nmap = ["1.G"]\\n[[agents]]\\nname = "r1"\\n'
    ...                    '[propositions]\\ng = { region = "G" }\\n')
    >>> b = parse_scenario('task = "F g"\\nmap = ["1oG"]\\n[[agents]]\\nname = "r1"\\n'
    ...                    '[propositions]\\ng = { region = "G" }\\n')
    >>> scenario_changes(a, b)
    ['obstacle added at (0, 1)']
    >>> scenario_changes(a, a)
    []
    """
    out: list[str] = []
    ga, gb = before.grid, after.grid
    if (ga.height, ga.width) != (gb.height, gb.width):
        out.append(f"the grid is {gb.height}x{gb.width} instead of {ga.height}x{ga.width}")
    cells = {(r, c) for g in (ga, gb) for r in range(g.height) for c in range(g.width)}
    moved: dict[tuple[str, str], list[Cell]] = {}
    for cell in cells:
        ka, kb = _kind(before, cell), _kind(after, cell)
        if ka != kb and {ka, kb} != {"off the grid", "free"}:  # new free cells: said by the size
            moved.setdefault((ka, kb), []).append(cell)
    for (ka, kb), where in sorted(moved.items()):
        if kb in ("wall", "obstacle") and ka in ("free", "off the grid"):
            out.append(f"{kb} added at {_cells(where)}")
        elif ka in ("wall", "obstacle") and kb in ("free", "off the grid"):
            out.append(f"{ka} removed at {_cells(where)}")
        else:
            out.append(f"{ka} → {kb} at {_cells(where)}")
    ra, rb = ga.regions, gb.regions
    for name in sorted(set(ra) | set(rb)):
        if name not in rb:
            out.append(f"region {name} removed")
        elif name not in ra:
            out.append(f"region {name} added at {_cells(rb[name])}")
        elif ra[name] != rb[name]:
            out.append(f"region {name} is at {_cells(rb[name])} instead of {_cells(ra[name])}")
    starts = {a.name: a for a in before.agents}
    for agent in after.agents:
        old = starts.get(agent.name)
        if old is not None and old.start != agent.start:
            out.append(f"{agent.name} starts at {_cells([agent.start])} instead of {_cells([old.start])}")
    props = {p.name: p for p in before.propositions}
    for p in after.propositions:
        if p.name not in props:
            out.append(f"proposition {p.name} added")
        elif props[p.name] != p:
            out.append(f"proposition {p.name} changed")
    out += [f"proposition {n} removed" for n in sorted(set(props) - set(after.aps))]
    if before.formula != after.formula:
        out.append(f"the task is {after.task!r} instead of {before.task!r}")
    if before.forbidden != after.forbidden:
        out.append(f"the invariants are {list(after.forbidden)} instead of {list(before.forbidden)}")
    if before.slip != after.slip:
        out.append(f"slip is {after.slip} instead of {before.slip}")
    if before.actions != after.actions:
        out.append(f"the actions are {list(after.actions)} instead of {list(before.actions)}")
    return out


@dataclass(frozen=True)
class Recheck:
    """The outcome of :func:`recheck_policy`.

    Attributes
    ----------
    certificate : Certificate
        The verifier's verdict on the edited scenario (with its witness or counterexample).
    before : Certificate or None
        The verdict on the original scenario, when it was given.
    changes : tuple of str
        What differs between the original and the edited scenario (:func:`scenario_changes`); empty
        when no original was given, or when only the text differs (comments, formatting).
    dropped : tuple of str
        Decisions and memory entries that no longer apply (their cells are walls now, or off the grid).
    diverges_at : int or None
        The first step at which the run in the edited world leaves the original run (deterministic
        runs, original given); None when they agree for as long as both are known.
    """

    certificate: Certificate
    before: Certificate | None
    changes: tuple[str, ...]
    dropped: tuple[str, ...]
    diverges_at: int | None

    @property
    def breaks(self) -> bool:
        """The policy was certified before (or nothing is known about before) and is violated now."""
        return not self.certificate.certified and (self.before is None or self.before.certified)

    def explain(self) -> str:
        """What changed, what breaks, then the verifier's summary of the edited world."""
        lines = []
        if self.before is not None:
            lines.append("changes: " + ("; ".join(self.changes) if self.changes else
                                        "none to the model (only the file's text differs)"))
        if self.dropped:
            lines.append(f"dropped (they no longer apply): {'; '.join(self.dropped)}")
        if self.before is not None:
            lines.append(f"before: {_verdict(self.before)}")
        lines.append(f"now:    {_verdict(self.certificate)}")
        if self.before is not None and self.diverges_at is not None:
            lines.append(f"the run follows the old one up to t={self.diverges_at - 1} and differs from "
                         f"t={self.diverges_at} on")
        elif self.before is not None and self.before.deterministic and self.certificate.deterministic:
            lines.append("the run is the same as before")
        head = "recheck: the policy's decisions, unchanged, on the edited scenario"
        return "\n".join([head, *("  " + x for x in lines), "", self.certificate.explain()])


def _verdict(cert: Certificate) -> str:
    if cert.certified:
        cost = f" (prefix {cert.plan_cost[0]} + cycle {cert.plan_cost[1]})" if cert.plan_cost else ""
        return f"certified{cost}"
    reason = cert.counterexample.reason if cert.counterexample is not None else ""
    return f"violated: {reason}"


def _run(cert: Certificate) -> Lasso | None:
    return cert.witness if cert.certified or cert.counterexample is None else cert.counterexample


def _at(lasso: Lasso, t: int) -> tuple[tuple[int, int], ...] | None:
    """The robots' cells at time ``t`` of the run ``prefix · cycle^ω`` (None after a run that stops)."""
    if t < len(lasso.prefix):
        return lasso.prefix[t].positions
    if not lasso.cycle:
        return None
    return lasso.cycle[(t - len(lasso.prefix)) % len(lasso.cycle)].positions


def _divergence(before: Certificate, after: Certificate) -> int | None:
    """The first time step at which the two (deterministic) runs put some robot in another cell."""
    a, b = _run(before), _run(after)
    if a is None or b is None or not (before.deterministic and after.deterministic):
        return None
    horizon = max(len(a.steps), len(b.steps)) + max(len(a.cycle), len(b.cycle), 1)
    for t in range(horizon):  # both runs are periodic beyond this
        x, y = _at(a, t), _at(b, t)
        if x is None or y is None:
            return None if x is None and y is None else t
        if x != y:
            return t
    return None


def _fits(edited: Scenario, cells: Sequence[Cell]) -> bool:
    g = edited.grid
    return all(0 <= r < g.height and 0 <= c < g.width and (r, c) not in g.walls for r, c in cells)


def _retarget(policy: Policy, edited: Scenario) -> tuple[Policy, list[str]]:
    """The policy, pinned to ``edited``, without the decisions and memory entries at cells it lacks."""
    if tuple(policy.agents) != edited.agent_names:
        raise PolicyError(f"--recheck keeps the agents: the policy is for {list(policy.agents)}, the edited "
                          f"scenario has {list(edited.agent_names)}")
    decisions = {k: v for k, v in policy.decisions.items() if _fits(edited, k[0])}
    memory = {k: v for k, v in policy.memory.items() if _fits(edited, k[0])}
    dropped = []
    gone = sorted({c for k in policy.decisions if k not in decisions for c in k[0] if not _fits(edited, [c])})
    if len(decisions) < len(policy.decisions):
        n = len(policy.decisions) - len(decisions)
        dropped.append(f"{n} decision{'s' if n > 1 else ''} at {_cells(gone)}")
    if len(memory) < len(policy.memory):
        n = len(policy.memory) - len(memory)
        dropped.append(f"{n} memory entr{'ies' if n > 1 else 'y'}")
    moved = dataclasses.replace(policy, scenario_sha256=edited.sha256, formula=edited.task,
                                decisions=decisions, memory=memory)
    return moved, dropped


def recheck_policy(edited: Scenario, policy: Policy, *, original: Scenario | None = None,
                   backend: str = "auto", invariants: Iterable[str] = (),
                   max_states: int = MAX_INDUCED_STATES, source: str = "policy.json",
                   min_probability: float | None = None, notion: str | None = None,
                   max_automaton_states: int | None = None) -> Recheck:
    """Check ``policy``'s decisions, unchanged, on ``edited`` (same agents and options, a changed world).

    Parameters
    ----------
    edited : Scenario
        The changed scenario. Its task is the one checked (the policy's memory automaton stays its own).
    policy : Policy
        The policy, made for ``original`` (its ``scenario_sha256`` is not required to match ``edited``).
    original : Scenario, optional
        The scenario the policy was made for: then the result says what changed, the verdict before,
        and where the run starts to differ.
    backend, invariants, max_states, source, min_probability, notion, max_automaton_states
        As for :func:`~ltlrl.verify.verify_policy` (the same threshold and notion for the verdict before).

    Raises
    ------
    PolicyError
        When the agents differ, or an option or proposition the policy uses does not exist in ``edited``
        (a recheck keeps the agents and options).

    Examples
    --------
    >>> from pathlib import Path
    >>> from ltlrl.envs import load_scenario, parse_scenario
    >>> from ltlrl.policy import read_policy
    >>> case = Path(__file__).resolve().parents[2] / "verify" / "cases" / "tiny_ok"
    >>> sc = load_scenario(case / "scenario.toml")
    >>> edited = parse_scenario(sc.text.replace('"1..",', '"1.o",'))  # an obstacle at (0, 2)
    >>> r = recheck_policy(edited, read_policy(case / "policy.json"), original=sc, backend="builtin")
    >>> r.changes, r.before.verdict, r.certificate.verdict
    (('obstacle added at (0, 2)',), 'certified', 'violated')
    >>> r.certificate.counterexample.reason
    't=2: agent r1 enters obstacle at (0, 2)'
    """
    moved, dropped = _retarget(policy, edited)
    quant: dict[str, Any] = {"min_probability": min_probability, "notion": notion}
    if max_automaton_states is not None:
        quant["max_automaton_states"] = max_automaton_states
    cert = verify_policy(edited, moved, backend=backend, invariants=invariants, max_states=max_states,
                         source=source, **quant)
    before = None
    changes: list[str] = []
    if original is not None:
        before = verify_policy(original, policy, backend=backend, invariants=invariants,
                               max_states=max_states, source=source, **quant)
        changes = scenario_changes(original, edited)
    return Recheck(certificate=cert, before=before, changes=tuple(changes), dropped=tuple(dropped),
                   diverges_at=_divergence(before, cert) if before is not None else None)
