"""The exact probabilities of a policy's induced Markov chain: numbers, notions, evidence, bad input."""

from __future__ import annotations

import json
import math
import shutil
from fractions import Fraction
from pathlib import Path

import pytest

from ltlrl.automata import translate
from ltlrl.cli import main
from ltlrl.envs import GridWorld, load_scenario
from ltlrl.errors import LtlrlError
from ltlrl.ltl import parse
from ltlrl.policy import read_policy
from ltlrl.verify import build_induced, verify_policy, verify_run
from ltlrl.verify.certificate import upgrade_certificate
from ltlrl.verify.probability import chain_of, formula_probability, most_probable_path

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "verify" / "cases"
EXAMPLES = ROOT / "examples"
RA = (
    "--scenario",
    str(EXAMPLES / "slippery_reach_avoid.toml"),
    "--policy",
    str(EXAMPLES / "policies" / "slippery_reach_avoid.json"),
)


def _chain(case: str):  # type: ignore[no-untyped-def]
    sc = load_scenario(CASES / case / "scenario.toml")
    system = build_induced(GridWorld.from_scenario(sc), read_policy(CASES / case / "policy.json"))
    return sc, system, chain_of(system)


def test_ledge_matches_the_hand_solution_exactly() -> None:
    cert = verify_run(CASES / "ledge_slip_likely", backend="builtin", min_probability=0.9)
    pr = cert.probability
    assert cert.certified and cert.notion == "probability" and pr is not None
    assert pr["exact"]["both"] == "1369/1407" and abs(pr["both"] - 1369 / 1407) <= 1e-12
    assert pr["residual"] <= pr["tolerance"] == 1e-9
    assert pr["chain_states"] == cert.induced_states and pr["chain_transitions"] == cert.induced_transitions
    assert pr["second_opinion"] is not None  # the breakpoint route agreed


def test_formulas_without_a_deterministic_buchi_automaton() -> None:
    _sc, _system, chain = _chain("corridor_slip_violated")
    # at G the robot stays, slips out (left) with probability 0.025 per step, and walks back
    for text, want in (
        ("F G goal", 0.0),
        ("G F goal", 1.0),
        ("!(G F goal)", 0.0),
        ("G F goal -> G F !goal", 1.0),
        ("F G !goal | G F goal", 1.0),
    ):
        solved = formula_probability(chain, translate(parse(text), backend="builtin"))
        assert solved.value == want and solved.qualitative == ("one" if want else "zero"), text
    assert not translate(parse("F G goal"), backend="builtin").is_deterministic()


def test_breakpoint_route_equals_the_plain_product() -> None:
    _sc, _system, chain = _chain("ledge_slip_likely")
    aut = translate(parse("!obs U goal"), backend="builtin")
    assert aut.is_deterministic()
    a = formula_probability(chain, aut, route="deterministic")
    b = formula_probability(chain, aut, route="breakpoint")
    assert a.exact == b.exact == Fraction(1369, 1407)
    assert a.route.startswith("deterministic") and b.route.startswith("limit-deterministic")


def test_planner_pmax_equals_the_verifier_probability_of_its_policy() -> None:
    from ltlrl.plan import plan_max_probability

    sc = load_scenario(EXAMPLES / "slippery_reach_avoid.toml")
    best = plan_max_probability(sc)
    cert = verify_policy(sc, read_policy(EXAMPLES / "policies" / "slippery_reach_avoid.json"))
    assert cert.probability is not None
    assert abs(cert.probability["both"] - best.probability) <= 1e-9
    assert 0.85 < cert.probability["both"] < 0.95  # "reach-avoid met with P ≈ 0.9"


def test_patrol_almost_surely_but_not_surely() -> None:
    sc = load_scenario(EXAMPLES / "slippery_patrol.toml")
    pol = read_policy(EXAMPLES / "policies" / "slippery_patrol.json")
    almost = verify_policy(sc, pol)
    assert almost.certified and almost.notion == "almost-surely" and almost.probability["both"] == 1.0
    assert almost.probability["qualitative"] == {"task": "one", "safe": "one", "both": "one"}
    surely = verify_policy(sc, pol, notion="surely")
    assert not surely.certified and surely.counterexample is not None


def test_most_probable_violating_prefix_is_a_real_run() -> None:
    sc = load_scenario(EXAMPLES / "slippery_reach_avoid.toml")
    pol = read_policy(EXAMPLES / "policies" / "slippery_reach_avoid.json")
    cert = verify_policy(sc, pol)
    cex = cert.counterexample
    assert not cert.certified and cex is not None and cex.probability is not None and not cex.cycle
    assert 0 < cex.probability <= 1 - cert.probability["both"] + 1e-12
    assert "obs" in cex.steps[-1].label and cex.at == cex.steps[-1].t
    # its probability is the product of the step probabilities along the chain
    system = cert.induced_system
    world = system.world
    node, p = 0, 1.0
    for s in cex.steps[1:]:
        cells = world.cells_of(s.positions)
        options = [(w, q) for w, _b, q in system.succ[node] if system.cells[w] == cells]
        assert options, s
        node, q = options[0]
        p *= q
    assert math.isclose(p, cex.probability, rel_tol=1e-9)
    # and no single step of a more probable path leads into the river: Dijkstra's optimum
    solved = cert._views["probability"]["both"]
    _xs, _qs, prob, how = most_probable_path(solved)
    assert how == "dead" and math.isclose(prob, cex.probability)


@pytest.mark.parametrize("case", sorted(p.name for p in CASES.iterdir() if (p / "expected.json").is_file()))
def test_slip_zero_probability_agrees_with_the_verdict(case: str) -> None:
    cert = verify_run(CASES / case, backend="builtin", notion="surely")
    pr = cert.probability
    assert pr is not None
    if cert.deterministic:
        assert pr["both"] in (0.0, 1.0) and (pr["both"] == 1.0) == cert.certified
    elif cert.certified:
        assert pr["both"] == 1.0


def test_cli_prints_three_probabilities_and_the_verdict(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", *RA, "--min-probability", "0.85"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(
        "certified: the policy satisfies !obs U goal and the invariants with probability 0.893205 ≥ 0.85"
    )
    assert "P(task) = 0.893205, P(safe) = 1, P(task and safe) = 0.893205" in out
    assert main(["verify", *RA]) == 1
    out = capsys.readouterr().out
    assert out.startswith("violated: P(task and safe) = 0.893205 < 1 (almost surely)")
    assert "most probable violating run prefix, probability" in out and "✗ 5" in out


def test_cli_json_carries_the_probabilities(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    cert_file = tmp_path / "c.json"
    assert main(["verify", *RA, "--min-probability", "0.95", "--json", "--certificate", str(cert_file)]) == 1
    obj = json.loads(capsys.readouterr().out)
    assert obj == json.loads(cert_file.read_text(encoding="utf-8"))
    assert obj["schema"] == "ltlrl.certificate/2" and obj["notion"] == "probability"
    assert obj["min_probability"] == 0.95 and obj["verdict"] == "violated"
    pr = obj["probability"]
    for key in ("task", "safe", "both", "method", "tolerance", "chain_states", "chain_transitions"):
        assert key in pr
    assert obj["counterexample"]["probability"] > 0
    assert main(["verify", *RA, "--surely", "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["notion"] == "surely"


def test_old_certificates_stay_readable() -> None:
    old = {"schema": "ltlrl.certificate/1", "verdict": "certified", "formula": "F goal"}
    new = upgrade_certificate(old)
    assert new["notion"] == "surely" and new["probability"] is None and new["formula"] == "F goal"
    with pytest.raises(ValueError, match="unknown certificate schema"):
        upgrade_certificate({"schema": "ltlrl.certificate/9"})


@pytest.mark.parametrize("value", ["1.5", "-0.1", "nan", "lots"])
def test_cli_bad_threshold_is_exit_2(capsys: pytest.CaptureFixture[str], value: str) -> None:
    assert main(["verify", *RA, "--min-probability", value]) == 2
    assert "expected a probability in [0, 1]" in capsys.readouterr().err


def test_cli_limits_are_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["verify", *RA, "--max-states", "10"]) == 2
    assert "more than 10 reachable states" in capsys.readouterr().err
    d = tmp_path / "fg"
    shutil.copytree(CASES / "corridor_slip_violated", d)
    text = (d / "scenario.toml").read_text(encoding="utf-8").replace('task = "F goal"', 'task = "F G goal"')
    (d / "scenario.toml").write_text(text, encoding="utf-8")
    sc = load_scenario(d / "scenario.toml")
    pol = json.loads((d / "policy.json").read_text(encoding="utf-8"))
    pol.update(scenario_sha256=sc.sha256, formula="F G goal")
    (d / "policy.json").write_text(json.dumps(pol), encoding="utf-8")
    assert main(["verify", str(d), "--backend", "builtin", "--max-automaton-states", "2"]) == 2
    err = capsys.readouterr().err
    assert "limit-deterministic automaton" in err and "--max-automaton-states" in err
    assert "Traceback" not in err
    assert main(["verify", str(d), "--backend", "builtin"]) == 1  # F G goal: probability 0


def test_library_refuses_bad_notions() -> None:
    sc = load_scenario(CASES / "ledge_slip_likely" / "scenario.toml")
    pol = read_policy(CASES / "ledge_slip_likely" / "policy.json")
    for kwargs in (
        {"min_probability": 1.5},
        {"notion": "maybe"},
        {"notion": "surely", "min_probability": 0.5},
        {"notion": "probability"},
        {"notion": "almost-surely", "min_probability": 0.5},
    ):
        with pytest.raises(LtlrlError):
            verify_policy(sc, pol, **kwargs)  # type: ignore[arg-type]


def test_cli_draws_the_chain(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "chain.dot"
    assert main(["verify", str(CASES / "ledge_slip_likely"), "-o", str(out)]) == 1
    dot = out.read_text(encoding="utf-8")
    assert dot.startswith("digraph chain {") and 'label="0.925 {goal}"' in dot
    assert "most probable violating run" in dot and "P(task and safe) = 0.972992" in dot
    big = tmp_path / "big.dot"
    assert main(["verify", *RA, "-o", str(big)]) == 1
    text = big.read_text(encoding="utf-8")
    assert "the chain has 97 states: 30 are drawn" in text and 'more [label="…"' in text
    from ltlrl.verify.dot import chain_to_dot

    sc = load_scenario(EXAMPLES / "slippery_reach_avoid.toml")
    cert = verify_policy(sc, read_policy(EXAMPLES / "policies" / "slippery_reach_avoid.json"))
    full = chain_to_dot(cert, max_nodes=200)
    assert "#CCEBDD" in full  # the bottom component after the goal: the task holds with probability 1
    capsys.readouterr()
    surely = tmp_path / "product.dot"
    assert main(["verify", *RA, "--surely", "-o", str(surely)]) == 1
    assert surely.read_text(encoding="utf-8").startswith("digraph product {")


def test_iterative_solver_equals_the_lu(monkeypatch: pytest.MonkeyPatch) -> None:
    import ltlrl.verify.probability as prob

    sc = load_scenario(EXAMPLES / "slippery_reach_avoid.toml")
    system = build_induced(GridWorld.from_scenario(sc), read_policy(EXAMPLES / "policies" /
                                                                     "slippery_reach_avoid.json"))
    aut = translate(sc.formula, backend="builtin")
    lu = formula_probability(chain_of(system), aut, exact_max=0)
    monkeypatch.setattr(prob, "LU_MAX_UNKNOWNS", 5)  # the ILU-preconditioned BiCGSTAB route
    it = formula_probability(chain_of(system), aut, exact_max=0)
    assert lu.unknowns > 5 and abs(lu.value - it.value) <= 1e-12 and it.residual <= 1e-9
