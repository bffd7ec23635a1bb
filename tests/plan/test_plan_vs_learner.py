"""The learner's certified plans never cost less than the exact optimum, nor less than the lower bound where
the optimum is out of reach (else one of them has a bug)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from ltlrl.envs import load_scenario
from ltlrl.plan import lower_bound, plan

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: learning the 3-agent example takes a while: run it with the slow tests
SLOW = {"three_agents"}
#: beyond the exact planner: compared with the lower bound (five robots learn too slowly for the tests)
BEYOND = {"four_agents_12x12", "five_agents_8x8"}
NAMES = [pytest.param(p.stem, marks=pytest.mark.slow) if p.stem in SLOW else p.stem
         for p in sorted(EXAMPLES.glob("*.toml"))
         if p.stem not in BEYOND and load_scenario(p).slip == 0.0]  # plan costs are for slip 0


@pytest.mark.parametrize("name", NAMES)
def test_learned_cost_is_never_below_the_optimum(name):
    learning = pytest.importorskip("ltlrl.learning")
    verify = pytest.importorskip("ltlrl.verify")
    path = EXAMPLES / f"{name}.toml"
    if not path.is_file():
        pytest.skip(f"{path.name} is not shipped")
    sc = load_scenario(path)
    opt = plan(sc)
    assert opt.feasible
    config = dataclasses.replace(sc.learning, max_steps=min(sc.learning.max_steps, 20_000))
    res = learning.learn(sc, config=config, seed=0)
    cert = verify.verify_policy(sc, res.policy)
    if cert.verdict != "certified" or cert.plan_cost is None:
        pytest.skip(f"the learner found no certified plan for {name} within {config.max_steps} steps")
    assert sum(cert.plan_cost) >= opt.total, (cert.plan_cost, opt.cost)
    if res.plan_cost is not None:
        assert sum(res.plan_cost) >= opt.total


def test_learned_cost_is_never_below_the_lower_bound():
    learning = pytest.importorskip("ltlrl.learning")
    verify = pytest.importorskip("ltlrl.verify")
    sc = load_scenario(EXAMPLES / "four_agents_12x12.toml")
    lb = lower_bound(sc)
    assert lb.feasible and lb.cost == 23
    config = dataclasses.replace(sc.learning, max_steps=min(sc.learning.max_steps, 20_000))
    res = learning.learn(sc, config=config, seed=0)
    cert = verify.verify_policy(sc, res.policy)
    if cert.verdict != "certified" or cert.plan_cost is None:
        pytest.skip(f"the learner found no certified plan within {config.max_steps} steps")
    assert sum(cert.plan_cost) >= lb.cost
