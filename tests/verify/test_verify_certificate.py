"""Certificates: schema, witnesses re-checked without automata, plan costs, Markov-chain semantics, limits."""

from __future__ import annotations

import itertools
import json
import re
from pathlib import Path

import pytest

from ltlrl.envs import load_scenario
from ltlrl.errors import LtlrlError
from ltlrl.ltl import evaluate
from ltlrl.policy import read_policy
from ltlrl.verify import CERTIFICATE_SCHEMA, Certificate, certificate_to_dot, verify_policy, verify_run

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "verify" / "cases"


def recheck_witness(cert: Certificate, scenario_path: Path) -> None:
    """The witness's labels satisfy φ (lasso semantics) and it is a legal grid run from the start."""
    sc = load_scenario(scenario_path)
    w = cert.witness
    assert w is not None and w.cycle
    prefix, cycle = w.word()
    assert evaluate(sc.formula, prefix, cycle)
    assert [list(p) for p in w.steps[0].positions] == [list(a.start) for a in sc.agents]
    seq = [*w.steps, w.cycle[0]]
    for a, b in itertools.pairwise(seq):
        for p, q in zip(a.positions, b.positions, strict=True):
            assert abs(p[0] - q[0]) + abs(p[1] - q[1]) <= 1
            assert sc.grid.in_bounds(q) and q not in sc.grid.walls
    for s in w.steps:  # invariants hold along the witness of a certified policy
        if cert.certified:
            assert not set(s.label) & set(sc.forbidden)


@pytest.mark.parametrize("case", sorted(p.name for p in CASES.iterdir() if p.is_dir()))
def test_every_witness_rechecks(case: str) -> None:
    cert = verify_run(CASES / case, backend="builtin")
    if cert.witness is not None:
        recheck_witness(cert, CASES / case / "scenario.toml")
    obj = cert.to_json()
    assert obj["schema"] == CERTIFICATE_SCHEMA
    assert json.loads(json.dumps(obj)) == obj
    assert (obj["witness"] is None) == (not obj["checks"]["accepts"])
    assert (obj["counterexample"] is None) == (obj["verdict"] == "certified")
    if cert.deterministic and cert.complete:
        assert cert.evaluate == cert.accepts == cert.negation_empty


def test_json_numbers_are_consistent() -> None:
    cert = verify_run(CASES / "reach_avoid_5x5_ok", backend="builtin")
    obj = cert.to_json()
    assert obj["induced"] == {"states": 13, "transitions": 13}
    assert obj["automaton"]["states"] >= 1 and obj["product"]["states"] >= obj["induced"]["states"]
    assert obj["plan_cost"] == {"prefix": 12, "cycle": 1}
    assert len(obj["witness"]["prefix"]) + len(obj["witness"]["cycle"]) >= 13
    assert set(obj["timings"]) == {"model", "translate", "induced", "check", "probability"}
    assert obj["seconds"] >= 0


def test_markov_chain_semantics() -> None:
    cert = verify_run(CASES / "corridor_slip_violated", backend="builtin", notion="surely")
    assert not cert.deterministic and cert.evaluate is None
    assert cert.accepts and not cert.negation_empty  # some path reaches G, some never does
    assert cert.counterexample is not None and cert.counterexample.kind == "task"
    assert cert.counterexample.automaton_of == "not_phi"
    prefix, cycle = cert.counterexample.word()
    assert not evaluate("F goal", prefix, cycle)
    ok = verify_run(CASES / "walled_slip_ok", backend="builtin", notion="surely")
    assert ok.certified and not ok.deterministic and ok.induced_transitions > ok.induced_states
    assert "on every path of the Markov chain" in ok.explain()
    # the default with slip: almost surely (P = 1 by graph analysis), which the corridor meets
    almost = verify_run(CASES / "corridor_slip_violated", backend="builtin")
    assert almost.notion == "almost-surely" and almost.certified
    assert almost.probability is not None and almost.probability["qualitative"]["both"] == "one"


def test_exploration_cap() -> None:
    sc = load_scenario(CASES / "walled_slip_ok" / "scenario.toml")
    pol = read_policy(CASES / "walled_slip_ok" / "policy.json")
    with pytest.raises(LtlrlError, match="more than 2 reachable states"):
        verify_policy(sc, pol, max_states=2)


def test_dot_truncates_large_products() -> None:
    cert = verify_run(CASES / "patrol_ok", backend="builtin")
    dot = certificate_to_dot(cert, max_nodes=5)
    assert "more states are not" in dot and dot.count("peripheries=2") <= 5
    assert len(re.findall(r"^  p\d+ \[", dot, flags=re.M)) == 5  # the first states of the witness only
    full = certificate_to_dot(cert)
    assert "more states" not in full and "q=" in full


def test_explain_mentions_sizes_and_time() -> None:
    text = verify_run(CASES / "two_one_goal", backend="builtin").explain()
    assert text.splitlines()[0].startswith(
        "violated: the run loops forever (t=2..2) without visiting an "
        "accepting state: agent r2 never reaches goal2 (region B)"
    )
    assert "induced system: 3 states" in text and "checked in" in text and "↻" in text


def test_planner_policies_certified_with_equal_cost() -> None:
    plan_mod = pytest.importorskip("ltlrl.plan")
    for name in ("reach_avoid_5x5", "patrol", "single_agent_8x8"):
        path = ROOT / "examples" / f"{name}.toml"
        sc = load_scenario(path)
        result = plan_mod.plan(sc)
        cert = verify_policy(sc, result.policy(), backend="builtin")
        assert cert.certified, cert.explain()
        recheck_witness(cert, path)
        assert cert.plan_cost is not None and sum(cert.plan_cost) == sum(result.cost), (name, cert.plan_cost)
