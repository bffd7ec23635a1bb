"""Quickstart: load a scenario, learn a plan, verify it independently, plan exactly, print the gap.

Run from the repository root:  python3 examples/quickstart.py [SCENARIO.toml] [--seed S]

Sections 4 to 7 of docs/tutorial.md in a few lines. Exit code 0 when the learned plan is certified, 1
when it is not, 2 for a scenario file that does not load.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ltlrl.envs import load_scenario
from ltlrl.errors import LtlrlError
from ltlrl.learning import learn
from ltlrl.plan import plan
from ltlrl.verify import verify_policy

HERE = Path(__file__).resolve().parent


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(HERE / "reach_avoid_5x5.toml"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    try:
        scenario = load_scenario(args.scenario)                # validated; errors say file:line:column
    except LtlrlError as exc:
        print(f"quickstart: error: {exc}", file=sys.stderr)
        return 2
    print(f"{scenario.name}: {scenario.task}")

    result = learn(scenario, seed=args.seed)                   # LCgMQL on the product world x automaton
    print(f"learned in {result.stats.env_steps:,} environment steps; the learner's own check: "
          f"{'passes' if result.certified else 'fails'}")

    certificate = verify_policy(scenario, result.policy)      # the independent model checker
    print(certificate.explain().splitlines()[0])

    optimum = plan(scenario)                                   # the exact optimum over the whole product
    if certificate.plan_cost is None or optimum.cost is None:
        print("no gap to report: the learned plan is not certified or the task is infeasible")
        return 1
    learned = sum(certificate.plan_cost)
    best = sum(optimum.cost)
    print(f"plan cost: learned {certificate.plan_cost[0]} + {certificate.plan_cost[1]} = {learned} steps, "
          f"optimal {optimum.cost[0]} + {optimum.cost[1]} = {best} steps")
    print(f"optimality gap: {learned - best} steps ({(learned - best) / best:.0%})")
    return certificate.exit_code


if __name__ == "__main__":
    sys.exit(main())
