"""The policy file format (``policy.json``, schema ``ltlrl.policy/1``): the Policy object, read/write, checks.

A policy is deterministic and finite-memory: at a system state ``(cells, active, m)`` where some agent is
idle it names the joint option to run; its memory ``m`` is a state of its own Büchi automaton, updated by
the label of every step (see "Execution semantics of a policy" in docs/architecture.md and the full schema
in docs/reference.md). The learner and the planner write policies; the verifier reads them through this
module only, so it never needs the learner.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from ltlrl._io import atomic_write_json, dumps_json, read_json, sha256_text
from ltlrl.automata.buchi import BuchiAutomaton
from ltlrl.errors import FormulaSyntaxError, InvalidAutomatonError, PolicyError, clip, did_you_mean

__all__ = [
    "MAX_POLICY_BYTES",
    "SCHEMA",
    "Cell",
    "DecisionKey",
    "MemoryKey",
    "Policy",
    "policy_from_json",
    "policy_sha256",
    "policy_to_json",
    "read_policy",
    "write_policy",
]

#: The schema version written into (and required from) every policy file.
SCHEMA = "ltlrl.policy/1"

#: The largest policy file read, in bytes: about 250 000 decisions (the learner checks at most 200 000
#: states). Reading costs about ten times the file's size in memory (Python objects) and about a CPU second,
#: so even a refused file stays well below 1 GB and 2 s (issue 13).
MAX_POLICY_BYTES = 32 * 1024 * 1024

#: A grid cell ``(row, col)``.
Cell = tuple[int, int]
#: The key of a decision: ``(cells, m, active)`` — one cell and one running option (or None) per agent.
DecisionKey = tuple[tuple[Cell, ...], int, tuple[str | None, ...]]
#: The key of a memory entry: ``(cells', active', m_before, label)``; the label restricted to the
#: memory automaton's propositions.
MemoryKey = tuple[tuple[Cell, ...], tuple[str | None, ...], int, frozenset[str]]

_TOP_KEYS = ("schema", "scenario_sha256", "formula", "agents", "options", "automaton", "decisions",
             "memory", "meta")
_OPTIONAL_TOP = ("memory", "meta")
_MAX_NAME = 256  # agent and option names (the scenario's are identifiers or go_to(REGION))
_DECISION_KEYS = ("positions", "automaton", "active", "choose")
_MEMORY_KEYS = ("positions", "active", "automaton", "label", "next")


def _is_int(x: object) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _fmt_cells(cells: Sequence[Cell]) -> str:
    return "[" + ", ".join(f"({r}, {c})" for r, c in cells) + "]"


def _fmt_active(active: Sequence[str | None]) -> str:
    return "[" + ", ".join("idle" if a is None else a for a in active) + "]"


def _describe_decision(key: DecisionKey) -> str:
    cells, m, active = key
    return f"decision at positions {_fmt_cells(cells)}, automaton {m}, active {_fmt_active(active)}"


def _describe_memory(key: MemoryKey) -> str:
    cells, active, m, label = key
    return (f"memory entry at positions {_fmt_cells(cells)}, active {_fmt_active(active)}, automaton {m}, "
            f"label {sorted(label)}")


# ---------------------------------------------------------------------------------------------------------
# the Policy object


@dataclass(frozen=True)
class Policy:
    """A deterministic finite-memory policy for a scenario (the content of a ``policy.json``).

    Parameters
    ----------
    scenario_sha256 : str
        The sha256 (64 lowercase hex digits) of the scenario file text the policy was made for.
    formula : str
        The task formula, in LTL syntax (informative; the verifier takes the formula from the scenario and
        checks that both agree).
    agents : tuple of str
        The agent names, in the scenario's order.
    options : tuple of tuple of str
        Per agent, the names of the options the policy may choose (a subset of the scenario's options).
    automaton : BuchiAutomaton
        The policy's memory: a Büchi automaton over (a subset of) the scenario's propositions, usually the
        formula's automaton the policy was learned or planned with.
    decisions : mapping
        ``(cells, m, active) -> choose``: ``cells`` one ``(row, col)`` per agent, ``m`` a state of
        ``automaton``, ``active`` per agent the running option name or None (idle; at least one agent is
        idle), ``choose`` per agent an option name, equal to ``active[i]`` for busy agents.
    memory : mapping
        ``(cells', active', m_before, label) -> m_next``, only where the memory automaton has several
        successors of ``m_before`` on ``label`` (``m_next`` must be one of them). Labels are stored restricted
        to the automaton's propositions.
    meta : mapping
        Free-form JSON data (e.g. ``{"source": "ltlrl learn", "seed": 3}``).

    Raises
    ------
    PolicyError
        Naming the offending decision or memory entry.

    Examples
    --------
    >>> from ltlrl.ltl.formula import Atom, TRUE
    >>> g = Atom("goal")
    >>> aut = BuchiAutomaton(("goal",), 2, 0, {1}, [(0, ~g, 0), (0, g, 1), (1, TRUE, 1)])
    >>> p = Policy("0" * 64, "F goal", ("r1",), (("right", "stay"),), aut,
    ...            {(((0, 0),), 0, (None,)): ("right",), (((0, 1),), 1, (None,)): ("stay",)})
    >>> p.decide([(0, 0)], 0, [None])
    ('right',)
    >>> p.decide([(0, 1)], 0, [None]) is None
    True
    >>> policy_from_json(policy_to_json(p)) == p
    True
    """

    scenario_sha256: str
    formula: str
    agents: tuple[str, ...]
    options: tuple[tuple[str, ...], ...]
    automaton: BuchiAutomaton
    decisions: Mapping[DecisionKey, tuple[str, ...]] = field(hash=False)
    memory: Mapping[MemoryKey, int] = field(default_factory=dict, hash=False)
    meta: Mapping[str, Any] = field(default_factory=dict, hash=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.scenario_sha256, str) or not _is_sha256(self.scenario_sha256):
            raise PolicyError(f"scenario_sha256 must be 64 lowercase hex digits, "
                              f"got {self.scenario_sha256!r}")
        if not isinstance(self.formula, str) or not self.formula.strip():
            raise PolicyError(f"formula must be a non-empty string, got {self.formula!r}")
        agents = _check_agents(self.agents, "agents")
        set_(self, "agents", agents)
        set_(self, "options", _check_options(self.options, agents, "options"))
        if not isinstance(self.automaton, BuchiAutomaton):
            raise PolicyError(f"automaton must be a BuchiAutomaton, got {type(self.automaton).__name__}")
        # canonical edge order (as in its JSON), so that equality survives a round trip through the file
        set_(self, "automaton", BuchiAutomaton.from_json(self.automaton.to_json(), name=self.automaton.name))
        decisions: dict[DecisionKey, tuple[str, ...]] = {}
        for key, choose in self.decisions.items():
            k, ch = _check_decision(self, key, choose, lambda key=key: _describe_decision(key))
            if k in decisions:  # e.g. positions given as lists and tuples
                raise PolicyError(f"{_describe_decision(k)}: given twice")
            decisions[k] = ch
        set_(self, "decisions", MappingProxyType(decisions))
        memory: dict[MemoryKey, int] = {}
        for mkey, nxt in self.memory.items():
            mk, nx = _check_memory(self, mkey, nxt, lambda mkey=mkey: _describe_memory(mkey))
            if mk in memory and memory[mk] != nx:
                raise PolicyError(f"{_describe_memory(mk)}: given twice with different next states")
            memory[mk] = nx
        set_(self, "memory", MappingProxyType(memory))
        try:
            meta = json.loads(json.dumps(dict(self.meta), allow_nan=False))
        except (TypeError, ValueError) as exc:
            raise PolicyError(f"meta must be JSON data (an object of strings, numbers, lists, ...): {exc}") \
                from None
        set_(self, "meta", MappingProxyType(meta))

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # the read-only mapping views do not pickle; rebuild from plain dicts (validated again)
        return (Policy, (self.scenario_sha256, self.formula, self.agents, self.options, self.automaton,
                         dict(self.decisions), dict(self.memory), dict(self.meta)))

    @property
    def n_agents(self) -> int:
        """The number of agents."""
        return len(self.agents)

    def decide(self, cells: Sequence[Cell], m: int, active: Sequence[str | None]) -> tuple[str, ...] | None:
        """The joint option chosen at ``(cells, m, active)``, or None when the policy has none there."""
        key = (tuple((int(r), int(c)) for r, c in cells), int(m), tuple(active))
        return self.decisions.get(key)

    def memory_next(self, cells: Sequence[Cell], active: Sequence[str | None], m: int,
                    label: Iterable[str]) -> int | None:
        """The memory state after ``m`` reading ``label`` and arriving at ``(cells, active)``, or None.

        The unique successor when the memory automaton has exactly one; else the policy's ``memory`` entry
        (None when there is none, or when the automaton has no successor at all: the policy is stuck).

        Examples
        --------
        >>> from ltlrl.ltl.formula import Atom, TRUE
        >>> aut = BuchiAutomaton(("a",), 2, 0, {1}, [(0, TRUE, 0), (0, Atom("a"), 1), (1, TRUE, 1)])
        >>> mem = {(((0, 0),), ("stay",), 0, frozenset({"a"})): 1}
        >>> p = Policy("0" * 64, "F a", ("r",), (("stay",),), aut, {}, mem)
        >>> p.memory_next([(0, 0)], ["stay"], 0, {"a", "other"}), p.memory_next([(0, 0)], ["stay"], 0, set())
        (1, 0)
        >>> p.memory_next([(0, 1)], ["stay"], 0, {"a"}) is None
        True
        """
        aut = self.automaton
        succ = aut.successors(m, aut.letter_index(label))
        if len(succ) == 1:
            return succ[0]
        if not succ:
            return None
        key = (tuple((int(r), int(c)) for r, c in cells), tuple(active), int(m),
               frozenset(label) & frozenset(aut.aps))
        return self.memory.get(key)

    def __repr__(self) -> str:
        return f"<{self}>"

    def _repr_svg_(self) -> str | None:
        """Jupyter shows a policy as its memory automaton (None and a warning without Graphviz's dot)."""
        from ltlrl.render.notebook import svg_of

        return svg_of(self)

    def __str__(self) -> str:
        return (f"Policy for {self.formula!r}: {self.n_agents} agent{'s' if self.n_agents != 1 else ''} "
                f"({', '.join(self.agents)}), {len(self.decisions)} decisions, {len(self.memory)} memory "
                f"entries, memory automaton with {self.automaton.n_states} states")


def _is_sha256(s: str) -> bool:
    return len(s) == 64 and all(ch in "0123456789abcdef" for ch in s)


def _check_agents(agents: object, where: str) -> tuple[str, ...]:
    if isinstance(agents, str) or not isinstance(agents, Sequence) or not agents:
        raise PolicyError(f"{where}: expected a non-empty list of agent names, got {agents!r}")
    for k, a in enumerate(agents):
        if not isinstance(a, str) or not a:
            raise PolicyError(f"{where}[{k}]: agent names are non-empty strings, got {a!r}")
        if len(a) > _MAX_NAME:
            raise PolicyError(f"{where}[{k}]: agent names have at most {_MAX_NAME} characters, got {clip(a)}")
    out = tuple(agents)
    if len(set(out)) != len(out):
        dup = sorted({a for a in out if out.count(a) > 1})
        raise PolicyError(f"{where}: agent names must be distinct; repeated: {dup}")
    return out


def _check_options(options: object, agents: tuple[str, ...], where: str) -> tuple[tuple[str, ...], ...]:
    if isinstance(options, str) or not isinstance(options, Sequence):
        raise PolicyError(f"{where}: expected one list of option names per agent, got {options!r}")
    if len(options) != len(agents):
        raise PolicyError(f"{where}: expected {len(agents)} lists (one per agent: {', '.join(agents)}), "
                          f"got {len(options)}")
    out = []
    for i, opts in enumerate(options):
        if isinstance(opts, str) or not isinstance(opts, Sequence) or not opts:
            raise PolicyError(f"{where}[{i}]: expected a non-empty list of option names for agent "
                              f"{agents[i]}, got {opts!r}")
        for k, o in enumerate(opts):
            if not isinstance(o, str) or not o:
                raise PolicyError(f"{where}[{i}][{k}]: option names are non-empty strings, got {o!r}")
            if len(o) > _MAX_NAME:
                raise PolicyError(f"{where}[{i}][{k}]: option names have at most {_MAX_NAME} characters, "
                                  f"got {clip(o)}")
        t = tuple(opts)
        if len(set(t)) != len(t):
            dup = sorted({o for o in t if t.count(o) > 1})
            raise PolicyError(f"{where}[{i}]: option names of agent {agents[i]} must be distinct; "
                              f"repeated: {dup}")
        out.append(t)
    return tuple(out)


def _check_cells(cells: object, n: int, where: str) -> tuple[Cell, ...]:
    if isinstance(cells, str) or not isinstance(cells, Sequence):
        raise PolicyError(f"{where}: expected {n} [row, col] pairs (one per agent), got {cells!r}")
    if len(cells) != n:
        raise PolicyError(f"{where}: expected {n} [row, col] pair{'s' if n != 1 else ''} (one per agent), "
                          f"got {len(cells)}")
    out = []
    for i, rc in enumerate(cells):
        if (isinstance(rc, str) or not isinstance(rc, Sequence) or len(rc) != 2
                or not all(_is_int(v) and v >= 0 for v in rc)):
            raise PolicyError(f"{where}[{i}]: expected [row, col] with non-negative integers, got {rc!r}")
        out.append((int(rc[0]), int(rc[1])))
    return tuple(out)


def _check_option_name(policy: Policy, i: int, name: object, where: str) -> str:
    known = policy.options[i]
    if not isinstance(name, str):
        raise PolicyError(f"{where}: expected an option name of agent {policy.agents[i]}, got {name!r}")
    if name not in known:
        raise PolicyError(f"{where}: unknown option {name!r} for agent {policy.agents[i]}"
                          f"{did_you_mean(name, known)} (the policy's options for {policy.agents[i]}: "
                          f"{', '.join(known)})")
    return name


def _check_active(policy: Policy, active: object, where: str) -> tuple[str | None, ...]:
    n = policy.n_agents
    if isinstance(active, str) or not isinstance(active, Sequence) or len(active) != n:
        got = len(active) if isinstance(active, Sequence) and not isinstance(active, str) else repr(active)
        raise PolicyError(f"{where}: expected {n} entr{'ies' if n != 1 else 'y'} (an option name or null per "
                          f"agent), got {got}")
    return tuple(None if a is None else _check_option_name(policy, i, a, f"{where}[{i}]")
                 for i, a in enumerate(active))


def _check_state(policy: Policy, m: object, where: str) -> int:
    n = policy.automaton.n_states
    if not _is_int(m) or not 0 <= m < n:  # type: ignore[operator]
        raise PolicyError(f"{where}: expected a state of the policy's automaton (0..{n - 1}), got {m!r}")
    return int(m)  # type: ignore[call-overload]


def _check_decision(policy: Policy, key: object, choose: object, where_fn: Any,
                    parts: tuple[str, str, str, str] = (": positions", ": automaton", ": active", ": choose"),
                    ) -> tuple[DecisionKey, tuple[str, ...]]:
    if not isinstance(key, tuple) or len(key) != 3:
        raise PolicyError(f"decision key {key!r}: expected (cells, m, active)")
    w = where_fn()
    cells = _check_cells(key[0], policy.n_agents, f"{w}{parts[0]}")
    m = _check_state(policy, key[1], f"{w}{parts[1]}")
    active = _check_active(policy, key[2], f"{w}{parts[2]}")
    if all(a is not None for a in active):
        raise PolicyError(f"{w}: no agent is idle (active {_fmt_active(active)}; a decision is only "
                          f"made where some agent is idle; drop this entry)")
    n = policy.n_agents
    if isinstance(choose, str) or not isinstance(choose, Sequence) or len(choose) != n:
        got = len(choose) if isinstance(choose, Sequence) and not isinstance(choose, str) else repr(choose)
        raise PolicyError(f"{w}{parts[3]}: expected {n} option name{'s' if n != 1 else ''} "
                          f"(one per agent), got {got}")
    ch = []
    for i, o in enumerate(choose):
        name = _check_option_name(policy, i, o, f"{w}{parts[3]}[{i}]")
        if active[i] is not None and name != active[i]:
            raise PolicyError(f"{w}{parts[3]}[{i}]: agent {policy.agents[i]} is busy with {active[i]!r}, "
                              f"so the choice must be {active[i]!r}, got {name!r}")
        ch.append(name)
    return (cells, m, active), tuple(ch)


def _check_memory(policy: Policy, key: object, nxt: object, where_fn: Any,
                  parts: tuple[str, str, str, str, str] = (": positions", ": active", ": automaton",
                                                           ": label", ": next"),
                  ) -> tuple[MemoryKey, int]:
    if not isinstance(key, tuple) or len(key) != 4:
        raise PolicyError(f"memory key {key!r}: expected (cells, active, m, label)")
    w = where_fn()
    cells = _check_cells(key[0], policy.n_agents, f"{w}{parts[0]}")
    active = _check_active(policy, key[1], f"{w}{parts[1]}")
    m = _check_state(policy, key[2], f"{w}{parts[2]}")
    label = key[3]
    if isinstance(label, str) or not isinstance(label, Iterable):
        raise PolicyError(f"{w}{parts[3]}: expected a list of proposition names, got {label!r}")
    props = list(label)
    for k, p in enumerate(props):
        if not isinstance(p, str) or not p:
            raise PolicyError(f"{w}{parts[3]}[{k}]: proposition names are non-empty strings, got {p!r}")
    aut = policy.automaton
    lab = frozenset(props) & frozenset(aut.aps)
    nx = _check_state(policy, nxt, f"{w}{parts[4]}")
    succ = aut.successors(m, aut.letter_index(lab))
    if nx not in succ:
        shown = ", ".join(map(str, succ)) if succ else "none"
        raise PolicyError(f"{w}{parts[4]}: {nx} is not a successor of automaton state {m} on "
                          f"{sorted(lab)} (successors: {shown})")
    return (cells, active, m, lab), nx


# ---------------------------------------------------------------------------------------------------------
# JSON


def _active_json(active: Sequence[str | None]) -> list[str | None]:
    return list(active)


def _sort_active(active: Sequence[str | None]) -> tuple[tuple[int, str], ...]:
    return tuple((0, "") if a is None else (1, a) for a in active)


def policy_to_json(policy: Policy) -> dict[str, Any]:
    """The policy as JSON-ready data (schema ``ltlrl.policy/1``), deterministic and sorted.

    Decisions are sorted by automaton state, then positions, then active options (idle first); memory
    entries likewise. Write it with :func:`write_policy` for stable bytes.

    Examples
    --------
    >>> from ltlrl.ltl.formula import TRUE
    >>> aut = BuchiAutomaton((), 1, 0, {0}, [(0, TRUE, 0)])
    >>> p = Policy("0" * 64, "true", ("r1",), (("stay",),), aut, {(((2, 3),), 0, (None,)): ("stay",)})
    >>> policy_to_json(p)["decisions"]
    [{'positions': [[2, 3]], 'automaton': 0, 'active': [None], 'choose': ['stay']}]
    """
    decisions = sorted(policy.decisions.items(), key=lambda kv: (kv[0][1], kv[0][0], _sort_active(kv[0][2])))
    memory = sorted(policy.memory.items(),
                    key=lambda kv: (kv[0][2], kv[0][0], _sort_active(kv[0][1]), sorted(kv[0][3])))
    return {
        "schema": SCHEMA,
        "scenario_sha256": policy.scenario_sha256,
        "formula": policy.formula,
        "agents": list(policy.agents),
        "options": [list(o) for o in policy.options],
        "automaton": policy.automaton.to_json(),
        "decisions": [
            {"positions": [list(c) for c in cells], "automaton": m, "active": _active_json(active),
             "choose": list(choose)}
            for (cells, m, active), choose in decisions
        ],
        "memory": [
            {"positions": [list(c) for c in cells], "active": _active_json(active), "automaton": m,
             "label": sorted(label), "next": nxt}
            for (cells, active, m, label), nxt in memory
        ],
        "meta": dict(policy.meta),
    }


def _expect_keys(obj: object, required: Sequence[str], optional: Sequence[str],
                 where: str) -> Mapping[str, Any]:
    if not isinstance(obj, Mapping):
        raise PolicyError(f"{where}: expected a JSON object with keys {', '.join(required)}, "
                          f"got {type(obj).__name__}")
    known = (*required, *optional)
    for k in obj:
        if k not in known:
            raise PolicyError(f"{where}: unknown key {k!r}{did_you_mean(str(k), known)} "
                              f"(expected keys: {', '.join(known)})")
    for k in required:
        if k not in obj:
            raise PolicyError(f"{where}: missing key {k!r} (expected keys: {', '.join(known)})")
    return obj


def policy_from_json(obj: object, *, source: str = "policy.json") -> Policy:
    """Read and validate a policy from JSON data (the :func:`policy_to_json` schema).

    Parameters
    ----------
    obj : object
        Parsed JSON (a dict).
    source : str
        The name used in error messages (e.g. the file path).

    Raises
    ------
    PolicyError
        Saying where the problem is, e.g. ``policy.json: decisions[12].choose[1]: unknown option
        'go_to(G3)' for agent r2 (did you mean 'go_to(G2)'?)``.

    Examples
    --------
    >>> policy_from_json({"schema": "ltlrl.policy/0"})
    Traceback (most recent call last):
    ...
    ltlrl.errors.PolicyError: policy.json: schema: expected 'ltlrl.policy/1', got 'ltlrl.policy/0' (...)
    """
    if isinstance(obj, Mapping) and "schema" in obj and obj["schema"] != SCHEMA:
        got = obj["schema"]
        hint = ""
        if isinstance(got, str) and got.startswith("ltlrl.policy/"):
            hint = " (a policy file from a different version of ltlrl; re-create it with this version)"
        raise PolicyError(f"{source}: schema: expected {SCHEMA!r}, got {got!r}{hint}")
    top = _expect_keys(obj, [k for k in _TOP_KEYS if k not in _OPTIONAL_TOP], _OPTIONAL_TOP, source)
    sha = top["scenario_sha256"]
    if not isinstance(sha, str) or not _is_sha256(sha):
        raise PolicyError(f"{source}: scenario_sha256: expected 64 lowercase hex digits, got {sha!r}")
    formula = top["formula"]
    if not isinstance(formula, str) or not formula.strip():
        raise PolicyError(f"{source}: formula: expected a non-empty string in LTL syntax, got {formula!r}")
    from ltlrl.ltl.parser import parse

    try:
        parse(formula)
    except FormulaSyntaxError as exc:
        raise PolicyError(f"{source}: formula: {exc}") from None
    agents = _check_agents(top["agents"], f"{source}: agents")
    options = _check_options(top["options"], agents, f"{source}: options")
    try:
        aut = BuchiAutomaton.from_json(top["automaton"])
    except InvalidAutomatonError as exc:
        raise PolicyError(f"{source}: automaton: {exc}") from None
    meta = top.get("meta", {})
    if not isinstance(meta, Mapping):
        raise PolicyError(f"{source}: meta: expected a JSON object, got {type(meta).__name__}")
    # an empty shell to validate entries against (names, automaton) with located messages
    shell = Policy(sha, formula, agents, options, aut, {}, {}, meta)

    decisions: dict[DecisionKey, tuple[str, ...]] = {}
    first: dict[DecisionKey, int] = {}
    raw = top["decisions"]
    if not isinstance(raw, list):
        raise PolicyError(f"{source}: decisions: expected a list of decision objects, "
                          f"got {type(raw).__name__}")
    for k, d in enumerate(raw):
        w = f"{source}: decisions[{k}]"
        _expect_keys(d, _DECISION_KEYS, (), w)
        key, ch = _check_decision(shell, (d["positions"], d["automaton"], d["active"]), d["choose"],
                                  lambda w=w: w, (".positions", ".automaton", ".active", ".choose"))
        if key in first:
            raise PolicyError(f"{w}: duplicate of decisions[{first[key]}] (same positions, automaton and "
                              f"active; a policy makes one decision per state)")
        first[key] = k
        decisions[key] = ch

    memory: dict[MemoryKey, int] = {}
    mfirst: dict[MemoryKey, int] = {}
    rawm = top.get("memory", [])
    if not isinstance(rawm, list):
        raise PolicyError(f"{source}: memory: expected a list of memory objects, got {type(rawm).__name__}")
    for k, e in enumerate(rawm):
        w = f"{source}: memory[{k}]"
        _expect_keys(e, _MEMORY_KEYS, (), w)
        mkey, nx = _check_memory(shell, (e["positions"], e["active"], e["automaton"], e["label"]), e["next"],
                                 lambda w=w: w, (".positions", ".active", ".automaton", ".label", ".next"))
        if mkey in mfirst:
            raise PolicyError(f"{w}: duplicate of memory[{mfirst[mkey]}] (same positions, active, automaton "
                              f"and label)")
        mfirst[mkey] = k
        memory[mkey] = nx
    return Policy(sha, formula, agents, options, aut, decisions, memory, meta)


def _dumps(policy: Policy) -> str:
    # exactly the bytes atomic_write_json writes
    return dumps_json(policy_to_json(policy)) + "\n"


def policy_sha256(policy: Policy) -> str:
    """The sha256 of the policy's canonical file bytes (what :func:`write_policy` writes).

    For a file written by ltlrl this equals ``sha256sum policy.json``; for a hand-written file it is the hash
    of its canonical form, so formatting does not change it.

    Examples
    --------
    >>> from ltlrl.ltl.formula import TRUE
    >>> aut = BuchiAutomaton((), 1, 0, {0}, [(0, TRUE, 0)])
    >>> p = Policy("0" * 64, "true", ("r1",), (("stay",),), aut, {(((0, 0),), 0, (None,)): ("stay",)})
    >>> len(policy_sha256(p)), policy_sha256(p) == policy_sha256(policy_from_json(policy_to_json(p)))
    (64, True)
    """
    cached = policy.__dict__.get("_sha256")
    if cached is None:
        cached = sha256_text(_dumps(policy))
        object.__setattr__(policy, "_sha256", cached)  # immutable object: the hash never changes
    return cached


def write_policy(path: str | os.PathLike[str], policy: Policy) -> Path:
    """Write ``policy`` to ``path`` atomically as indented, key-sorted JSON (stable bytes); returns it.

    The bytes are those hashed by :func:`policy_sha256` (``ltlrl._io.atomic_write_json``'s format).
    """
    target = Path(path)
    atomic_write_json(target, policy_to_json(policy))
    return target


def read_policy(path: str | os.PathLike[str]) -> Policy:
    """Read and validate a ``policy.json`` file.

    Raises
    ------
    PolicyError
        When the file is missing, is not JSON (with line and column), repeats a key, or does not follow the
        schema (the message names the file and the place in it).
    """
    p = Path(path)
    src = str(p)
    def error(message: str, line: int | None = None, column: int | None = None) -> PolicyError:
        return PolicyError(f"{src}{'' if line is None else f':{line}:{column}'}: {message}")

    obj = read_json(p, what="a policy.json written by 'ltlrl learn', 'ltlrl plan' or by hand",
                    max_bytes=MAX_POLICY_BYTES, error=error)
    return policy_from_json(obj, source=src)
