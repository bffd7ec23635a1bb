"""The policy file format: round trips, stable bytes, and one located message per kind of bad input."""

from __future__ import annotations

import copy
import hashlib
import json
import pickle
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ltlrl.automata.buchi import BuchiAutomaton
from ltlrl.errors import PolicyError
from ltlrl.ltl.formula import TRUE, Atom
from ltlrl.policy import (
    SCHEMA,
    Policy,
    policy_from_json,
    policy_sha256,
    policy_to_json,
    read_policy,
    write_policy,
)

SHA = "ab" * 32
G1, G2 = Atom("goal1"), Atom("goal2")
# F goal1 memory: 0 --goal1--> 1 (accepting, true loop); nondeterministic on goal1 (0 may stay in 0)
AUT = BuchiAutomaton(("goal1", "goal2"), 2, 0, frozenset({1}),
                     ((0, TRUE, 0), (0, G1, 1), (1, TRUE, 1)))
OPTS = (("up", "down", "left", "right", "stay", "go_to(G1)", "go_to(G2)"),
        ("up", "down", "left", "right", "stay", "go_to(G1)", "go_to(G2)"))


def _policy(**over: Any) -> Policy:
    kw: dict[str, Any] = dict(
        scenario_sha256=SHA, formula="F goal1", agents=("r1", "r2"), options=OPTS, automaton=AUT,
        decisions={
            (((0, 0), (1, 1)), 0, (None, None)): ("go_to(G1)", "stay"),
            (((0, 3), (1, 1)), 1, (None, "stay")): ("stay", "stay"),
            (((0, 2), (1, 1)), 0, ("go_to(G1)", None)): ("go_to(G1)", "go_to(G2)"),
        },
        memory={(((0, 3), (1, 1)), (None, "stay"), 0, frozenset({"goal1", "obs"})): 1},
        meta={"source": "test", "seed": 3},
    )
    kw.update(over)
    return Policy(**kw)


def _obj() -> dict[str, Any]:
    return policy_to_json(_policy())


def test_round_trip_and_lookup() -> None:
    p = _policy()
    q = policy_from_json(policy_to_json(p))
    assert q == p
    assert q.decide([(0, 0), (1, 1)], 0, [None, None]) == ("go_to(G1)", "stay")
    assert q.decide([(0, 0), (1, 1)], 1, [None, None]) is None
    # the memory entry's label was stored restricted to the automaton's propositions
    assert next(iter(q.memory))[3] == frozenset({"goal1"})
    assert q.memory_next([(0, 3), (1, 1)], [None, "stay"], 0, {"goal1", "collision"}) == 1
    assert q.memory_next([(0, 3), (1, 1)], [None, "stay"], 0, set()) == 0  # unique successor
    assert q.memory_next([(0, 4), (1, 1)], [None, "stay"], 0, {"goal1"}) is None  # ambiguous, no entry
    assert q.meta == {"source": "test", "seed": 3}


def test_pickle_and_copy() -> None:
    p = _policy()
    assert pickle.loads(pickle.dumps(p)) == p
    assert copy.deepcopy(p) == p
    assert policy_sha256(pickle.loads(pickle.dumps(p))) == policy_sha256(p)


def test_json_is_sorted_and_readable() -> None:
    obj = _obj()
    assert obj["schema"] == SCHEMA
    assert [d["automaton"] for d in obj["decisions"]] == [0, 0, 1]
    assert obj["decisions"][0] == {"positions": [[0, 0], [1, 1]], "automaton": 0, "active": [None, None],
                                   "choose": ["go_to(G1)", "stay"]}
    assert obj["memory"] == [{"positions": [[0, 3], [1, 1]], "active": [None, "stay"], "automaton": 0,
                              "label": ["goal1"], "next": 1}]
    json.dumps(obj)  # JSON-ready


def test_write_is_byte_stable_and_hash_matches_file(tmp_path: Path) -> None:
    p = _policy()
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    write_policy(a, p)
    write_policy(b, read_policy(a))
    assert a.read_bytes() == b.read_bytes()
    assert policy_sha256(p) == hashlib.sha256(a.read_bytes()).hexdigest()
    # decision order in the input does not matter
    shuffled = _policy(decisions=dict(reversed(list(_policy().decisions.items()))))
    assert policy_sha256(shuffled) == policy_sha256(p)
    assert not list(tmp_path.glob(".*.tmp"))


def test_hand_written_file_with_other_formatting(tmp_path: Path) -> None:
    obj = _obj()
    obj["decisions"].reverse()
    del obj["memory"]
    del obj["meta"]
    f = tmp_path / "policy.json"
    f.write_text(json.dumps(obj), encoding="utf-8")
    p = read_policy(f)
    assert len(p.decisions) == 3 and not p.memory and dict(p.meta) == {}


def _mutated(path: str, value: Any) -> dict[str, Any]:
    obj = copy.deepcopy(_obj())
    *parents, last = path.split(".")
    cur: Any = obj
    for part in parents:
        cur = cur[int(part)] if part.isdigit() else cur[part]
    if value is _DELETE:
        del cur[int(last) if last.isdigit() else last]
    else:
        cur[int(last) if last.isdigit() else last] = value
    return obj


_DELETE = object()

BAD = [
    ("schema", "ltlrl.policy/2", "policy.json: schema: expected 'ltlrl.policy/1', got 'ltlrl.policy/2'"),
    ("decisoins", [], "unknown key 'decisoins' (did you mean 'decisions'?)"),
    ("decisions", _DELETE, "policy.json: missing key 'decisions'"),
    ("scenario_sha256", "xyz", "policy.json: scenario_sha256: expected 64 lowercase hex digits"),
    ("formula", "F (goal1", "policy.json: formula:"),
    ("agents", ["r1", "r1"], "agent names must be distinct; repeated: ['r1']"),
    ("options", [["stay"]], "policy.json: options: expected 2 lists (one per agent: r1, r2), got 1"),
    ("automaton.initial", 7, "policy.json: automaton:"),
    ("decisions.1.choose.1", "go_to(G3)",
     "policy.json: decisions[1].choose[1]: unknown option 'go_to(G3)' for agent r2 "
     "(did you mean 'go_to(G2)'?)"),
    ("decisions.0.positions", [[0, 0]], "policy.json: decisions[0].positions: expected 2 [row, col] pairs"),
    ("decisions.0.positions.1", [1, -1], "policy.json: decisions[0].positions[1]: expected [row, col]"),
    ("decisions.0.automaton", 2, "policy.json: decisions[0].automaton: expected a state of the policy's "
                                 "automaton (0..1), got 2"),
    ("decisions.0.active", [None], "policy.json: decisions[0].active: expected 2 entries"),
    ("decisions.0.active", ["stay", "stay"], "policy.json: decisions[0]: no agent is idle"),
    ("decisions.0.choose", ["stay"], "policy.json: decisions[0].choose: expected 2 option names"),
    ("decisions.0.extra", 1, "policy.json: decisions[0]: unknown key 'extra'"),
    ("decisions.1.choose.0", "stay",
     "policy.json: decisions[1].choose[0]: agent r1 is busy with 'go_to(G1)'"),
    ("memory.0.next", 0, None),  # 0 is a successor of 0 on goal1: valid
    ("memory.0.label", [], "policy.json: memory[0].next: 1 is not a successor of automaton state 0 on [] "
                           "(successors: 0)"),
    ("memory.0.label", "goal1", "policy.json: memory[0].label: expected a list of proposition names"),
    ("meta", [], "policy.json: meta: expected a JSON object"),
]


@pytest.mark.parametrize(("path", "value", "message"), BAD, ids=[f"{b[0]}={b[1]!r}" for b in BAD])
def test_bad_input_is_located(path: str, value: Any, message: str | None) -> None:
    obj = _mutated(path, value)
    if message is None:
        policy_from_json(obj)
        return
    with pytest.raises(PolicyError) as info:
        policy_from_json(obj)
    assert message in str(info.value)


def test_duplicates() -> None:
    obj = _obj()
    obj["decisions"].append(copy.deepcopy(obj["decisions"][0]))
    with pytest.raises(PolicyError, match=r"decisions\[3\]: duplicate of decisions\[0\]"):
        policy_from_json(obj)
    obj = _obj()
    obj["memory"].append(copy.deepcopy(obj["memory"][0]))
    with pytest.raises(PolicyError, match=r"memory\[1\]: duplicate of memory\[0\]"):
        policy_from_json(obj)


def test_file_errors(tmp_path: Path) -> None:
    with pytest.raises(PolicyError, match="no such file"):
        read_policy(tmp_path / "missing.json")
    f = tmp_path / "p.json"
    f.write_text('{\n  "schema": "ltlrl.policy/1",\n  oops\n}', encoding="utf-8")
    with pytest.raises(PolicyError, match=r"p\.json:3:3: not valid JSON"):
        read_policy(f)
    f.write_text('{"schema": "ltlrl.policy/1", "schema": "ltlrl.policy/1"}', encoding="utf-8")
    with pytest.raises(PolicyError, match="duplicate key 'schema'"):
        read_policy(f)
    f.write_text("[1, 2]", encoding="utf-8")
    with pytest.raises(PolicyError, match="expected a JSON object"):
        read_policy(f)
    f.write_text(json.dumps({**_obj(), "meta": {"x": float("nan")}}), encoding="utf-8")
    with pytest.raises(PolicyError, match="NaN is not valid JSON"):
        read_policy(f)


def test_constructor_validates() -> None:
    with pytest.raises(PolicyError, match="unknown option 'fly' for agent r1"):
        _policy(decisions={(((0, 0), (1, 1)), 0, (None, None)): ("fly", "stay")})
    with pytest.raises(PolicyError, match="meta must be JSON data"):
        _policy(meta={"x": object()})
    with pytest.raises(PolicyError, match="scenario_sha256"):
        _policy(scenario_sha256="AB" * 32)


_cells = st.tuples(st.integers(0, 9), st.integers(0, 9))


@st.composite
def _policies(draw: st.DrawFn) -> Policy:
    n = draw(st.integers(1, 3))
    agents = tuple(f"a{i}" for i in range(n))
    opts = tuple(("stay", "up", "go_to(G)") for _ in range(n))
    decisions = {}
    for _ in range(draw(st.integers(0, 6))):
        cells = tuple(draw(_cells) for _ in range(n))
        active = list(draw(st.sampled_from([None, "up", "go_to(G)"])) for _ in range(n))
        active[draw(st.integers(0, n - 1))] = None
        choose = tuple(a if a is not None else draw(st.sampled_from(opts[0])) for a in active)
        decisions[(cells, draw(st.integers(0, 1)), tuple(active))] = choose
    return Policy(SHA, "F goal1", agents, opts, AUT, decisions, {}, {"seed": draw(st.integers(0, 99))})


@given(_policies())
def test_round_trip_property(p: Policy) -> None:
    obj = policy_to_json(p)
    q = policy_from_json(json.loads(json.dumps(obj)))
    assert q == p
    assert policy_to_json(q) == obj
    assert policy_sha256(q) == policy_sha256(p)
