"""The shipped slippery examples and their planned policies (examples/policies/): they fit, what they show."""

from __future__ import annotations

from pathlib import Path

import pytest

from ltlrl.envs import load_scenario
from ltlrl.policy import read_policy
from ltlrl.verify import verify_policy

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SLIPPERY = ["slippery_reach_avoid", "slippery_patrol"]


@pytest.mark.parametrize("name", SLIPPERY)
def test_shipped_policy_fits_and_fails_on_some_path(name: str) -> None:
    sc = load_scenario(EXAMPLES / f"{name}.toml")
    assert sc.slip > 0
    policy = read_policy(EXAMPLES / "policies" / f"{name}.json")
    cert = verify_policy(sc, policy)  # the policy is for this very file (sha256, formula, agents)
    assert cert.complete and not cert.deterministic
    assert cert.accepts and not cert.negation_empty  # some runs satisfy the task, some do not
