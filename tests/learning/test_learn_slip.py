"""The probability objective (slip > 0): near Pmax, a complete policy, and "the learner's check passed"
implies the exact probability the verifier's side computes (Storm on the induced chain) is as high."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

from ltlrl.cli import main
from ltlrl.envs import GridWorld, load_scenario, parse_scenario
from ltlrl.learning import learn
from ltlrl.learning._slip import estimate_theta
from ltlrl.learning._slip_product import true_theta
from ltlrl.plan import plan_max_probability
from ltlrl.plan.probabilistic import objective
from ltlrl.verify import verify_policy
from ltlrl.verify.induced import build_induced

ROOT = Path(__file__).resolve().parents[2]

#: One robot, a hazard row beside the way to the goal: Pmax is well inside (0, 1).
LEDGE = '''
name = "ledge"
task = "!hole U goal"
slip = 0.1
forbidden = []
map = ["1...G", ".....", "HH.HH"]
[[agents]]
name = "r"
[propositions]
goal = { region = "G" }
hole = { region = "H" }
'''

#: Two robots must meet no one until both are home; the automaton is nondeterministic nowhere, but the
#: robots' joint moves matter (25 joint actions, 25 joint outcomes).
PAIR = '''
name = "pair"
task = "!collision U (goal1 & goal2)"
slip = 0.05
forbidden = []
map = ["1..2", "....", "A..B"]
[regions]
G1 = "A"
G2 = "B"
[[agents]]
name = "r1"
[[agents]]
name = "r2"
[propositions]
goal1 = { agent = "r1", region = "G1" }
goal2 = { agent = "r2", region = "G2" }
'''

#: G F with slip: the limit-deterministic automaton's accepting part is visited forever (Pmax = 1).
PATROL = '''
name = "patrol"
task = "G F a & G F b"
slip = 0.1
forbidden = []
map = ["A..", "#.#", "..B"]
[[agents]]
name = "r"
start = [1, 1]
[propositions]
a = { region = "A" }
b = { region = "B" }
'''


def _storm(sc, policy) -> float:  # type: ignore[no-untyped-def]
    storm = pytest.importorskip("ltlrl.verify.storm")
    pytest.importorskip("stormpy")
    system = build_induced(GridWorld.from_scenario(sc, use_options=False), policy)
    return float(storm.storm_probability(system, objective(sc)))


@pytest.mark.parametrize("text", [LEDGE, PAIR, PATROL])
def test_learns_within_two_points_of_pmax_and_the_check_holds(text: str) -> None:
    sc = parse_scenario(text)
    pmax = plan_max_probability(sc).probability
    for seed in (0, 1):
        res = learn(sc, seed=seed)
        assert res.objective == "probability"
        assert res.probability is not None and res.probability >= pmax - 0.02, (seed, res.probability, pmax)
        assert res.probability <= pmax + 1e-9
        assert res.certified
        # the contract: the check passed at P, so the verifier certifies the written policy at P
        cert = verify_policy(sc, res.policy, min_probability=max(0.0, res.probability - 1e-9))
        assert cert.verdict == "certified", cert.reason
        assert abs(cert.probability["both"] - res.probability) < 1e-9
        # and the learner's number is the induced chain's, by a third opinion (Storm)
        assert abs(_storm(sc, res.policy) - res.probability) < 1e-6


def test_policy_is_complete_every_reachable_state_decided() -> None:
    sc = parse_scenario(LEDGE)
    res = learn(sc, seed=3)
    system = build_induced(GridWorld.from_scenario(sc, use_options=False), res.policy)  # raises on a gap
    assert system.n_states >= len({cells for cells, _q, _a in res.policy.decisions}) > 1
    # slips reach every cell the chain can reach: decisions exist off the most likely run too
    on_run = {tuple(map(tuple, st["positions"])) for st in res.plan_steps}
    assert {cells for cells, _q, _a in res.policy.decisions} > on_run


def test_pmax_zero_stops_quickly_and_fails_the_check() -> None:
    # the paper's task says G !obs forever: with slip every policy fails almost surely
    sc = parse_scenario(LEDGE.replace('task = "!hole U goal"', 'task = "F goal & G !hole"'))
    assert plan_max_probability(sc).probability == 0.0
    res = learn(sc, seed=0)
    assert res.probability == 0.0 and not res.certified and "probability 0" in res.reason
    assert res.stats.env_steps < 20_000


def test_estimator_recovers_the_slip_model_from_censored_samples() -> None:
    # samples from the true model in a corner cell (two walls) and a free cell, counted per consistent set
    rng = np.random.default_rng(0)
    theta = true_theta(0.2)
    seen = np.zeros((5, 32))
    corner = [0, 1, 0, 1, 0]  # up, left and stay keep the cell; down and right move
    for a in range(5):
        for d in rng.choice(5, size=4000, p=theta[a]):
            seen[a, 1 << int(d)] += 1  # a free cell: every displacement is seen
        for d in rng.choice(5, size=4000, p=theta[a]):
            same = [k for k in range(5) if corner[k] == corner[int(d)] and (corner[k] == 1 or k == d
                                                                             or corner[int(d)] == 0)]
            mask = sum(1 << k for k in (same if corner[int(d)] == 0 else [int(d)]))
            seen[a, mask] += 1
    assert np.max(np.abs(estimate_theta(seen) - theta)) < 0.02


def test_cli_learn_slip_reports_p_and_pmax(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "ledge.toml"
    src.write_text(LEDGE)
    assert main(["learn", str(src), "--out", str(tmp_path / "run"), "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert "probability of the task (exact, true model)" in out and "Pmax =" in out
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["objective"] == "probability" and info["certified_by_learner"]
    assert info["optimal_probability"] >= info["probability"] >= info["optimal_probability"] - 0.02
    # the command the summary suggests certifies
    suggested = out.split("next: ltlrl verify ")[1].split()
    assert suggested[1] == "--min-probability"
    assert main(["verify", str(tmp_path / "run"), "--min-probability", suggested[2]]) == 0
    capsys.readouterr()
    # asking for more than Pmax: exit 1 and "infeasible"
    assert main(["learn", str(src), "--out", str(tmp_path / "run2"), "--no-plots",
                 "--min-probability", "0.999"]) == 1
    assert "infeasible" in capsys.readouterr().out


@pytest.mark.parametrize(("args", "text"), [
    (["--min-probability", "1.5"], LEDGE),
    (["--min-probability", "x"], LEDGE),
    ([], LEDGE.replace("slip = 0.1", "slip = 1.0")),
    ([], LEDGE.replace("slip = 0.1", "slip = -0.1")),
])
def test_cli_bad_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str],
                               text: str) -> None:
    src = tmp_path / "s.toml"
    src.write_text(text)
    try:
        code = main(["learn", str(src), "--out", str(tmp_path / "run"), "--no-plots", *args])
    except SystemExit as exc:  # argparse
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and ("slip" in err or "probability" in err)


def test_shipped_slippery_example_within_target() -> None:
    sc = load_scenario(ROOT / "bench" / "scenarios" / "slippery_5x5.toml")
    res = learn(sc, seed=0)
    pmax = plan_max_probability(sc).probability
    assert res.certified and pmax - 0.02 <= res.probability <= pmax + 1e-9


def test_learner_imports_neither_the_planner_nor_the_verifier() -> None:
    # its exact check must be its own code (an independent opinion next to the planner and the verifier)
    import ltlrl

    bad = []
    for path in sorted((Path(ltlrl.__file__).resolve().parent / "learning").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else [])
            bad += [f"{path.name}: {n}" for n in names if n.startswith(("ltlrl.plan", "ltlrl.verify"))]
    assert not bad


def test_lcrl_converter_gives_a_complete_policy_the_verifier_reads() -> None:
    # bench/lcrl_policy.py maps LCRL's greedy (row, column, automaton state) table to a policy file
    import importlib.util

    spec = importlib.util.spec_from_file_location("lcrl_policy", ROOT / "bench" / "lcrl_policy.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    sc = mod.scenario_for(3, 0.1)
    # right along the top row, then down the last column (the 3x3 map's gap is there)
    greedy = {f"{r},{c},0": ("down" if c == 2 else "right") for r in range(3) for c in range(3)}
    cert = verify_policy(sc, mod.to_policy(sc, greedy), min_probability=0.0)
    assert 0.0 < cert.probability["both"] <= plan_max_probability(sc).probability + 1e-9
    # never visited by LCRL: stay (only slips move the robot, and a random walk finds the goal sometimes)
    idle = verify_policy(sc, mod.to_policy(sc, {}), min_probability=0.0).probability["both"]
    assert idle < cert.probability["both"]
