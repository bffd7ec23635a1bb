"""Convert LCRL's greedy table (``bench/peer_lcrl.py --policy-out``) into an ltlrl policy file, and the
side-by-side benchmark of LCRL and ``ltlrl learn`` on slippery single-robot grids, both verified by ltlrl.

LCRL's state is ``(row, column, automaton state)`` with automaton state 0 (goal not yet seen) or 1 (goal
seen; accepting); its action names are ltlrl's primitive actions. The converter decides every cell in every
state of ltlrl's own limit-deterministic automaton of ``!obs U goal`` (completed with a rejecting sink):
LCRL's action for state 1 where that automaton is accepting (the goal was seen), for state 0 elsewhere,
``stay`` where LCRL never visited the state or in the sink. The memory is ltlrl's automaton, so the file
is complete by construction and ``ltlrl verify`` computes its exact probability.

    python bench/lcrl_policy.py --seeds 5                # the table of docs/benchmarks.md (minutes)
    python bench/lcrl_policy.py --seeds 2 --sizes 3 5    # quicker

LCRL runs in a subprocess with ``--lcrl-python`` (default: this Python, if it has lcrl).
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

TASK = "!obs U goal"


def scenario_for(size: int, slip: float) -> Any:
    """``examples/single_agent_NxN.toml`` with ``task = "!obs U goal"``, ``forbidden = []`` and ``slip``."""
    from ltlrl.envs import parse_scenario

    path = f"examples/single_agent_{size}x{size}.toml"
    text = (ROOT / path).read_text(encoding="utf-8")
    text = re.sub(r'(?m)^task = ".*"$', f'task = "{TASK}"\nslip = {slip}\nforbidden = []', text)
    return parse_scenario(text, source=path)


def to_policy(scenario: Any, greedy: dict[str, str | None]) -> Any:
    """The ltlrl :class:`~ltlrl.policy.Policy` of LCRL's greedy table (module docstring)."""
    from ltlrl.envs import GridWorld
    from ltlrl.learning._slip import objective_automaton
    from ltlrl.policy import Policy

    world = GridWorld.from_scenario(scenario, use_options=False)
    ldba = objective_automaton(scenario.formula, tuple(scenario.forbidden))
    aut, sink = ldba.with_rejecting_sink()
    decisions = {}
    for c in range(world.n_cells):
        r, col = world.cells[c]
        for q in range(aut.n_states):
            lq = 1 if (q in aut.accepting and q != sink) else 0
            act = greedy.get(f"{r},{col},{lq}") if q != sink else None
            decisions[(((r, col),), q, (None,))] = (act or "stay",)
    return Policy(scenario.sha256, scenario.task, world.agent_names, (world.option_names(0),), aut, decisions,
                  {}, {"source": "LCRL (bench/lcrl_policy.py)"})


def _lcrl(python: str, grid: dict[str, Any], seed: int, slip: float, model: str, out: Path) -> dict[str, Any]:
    cmd = [python, str(ROOT / "bench" / "peer_lcrl.py"), "--grid", json.dumps(grid), "--seeds", str(seed),
           "--slip", str(slip), "--slip-model", model, "--until", "--policy-out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1800, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--sizes", type=int, nargs="+", default=[3, 5, 8])
    ap.add_argument("--lcrl-python", default=sys.executable)
    args = ap.parse_args(argv)

    probe = subprocess.run([args.lcrl_python, "-c", "import lcrl.core.lcrl_core"], capture_output=True,
                           text=True, timeout=120, check=False)
    if probe.returncode != 0:
        print(f"LCRL is not importable with {args.lcrl_python} (pip install lcrl): skipped")
        return 0

    from ltlrl.bench.harness import peer_grid
    from ltlrl.learning import learn
    from ltlrl.plan import plan_max_probability
    from ltlrl.verify import verify_policy

    settings = [(0.1, "ltlrl"), (0.15, "lcrl")]  # slip 0.1; LCRL's own SlipperyGrid default and model
    print("| grid | slip (LCRL's model) | seed | Pmax | ltlrl P | ltlrl CPU s | ltlrl env steps | LCRL P | "
          "LCRL CPU s | LCRL env steps | LCRL's own test | CPU ltlrl/LCRL |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for size in args.sizes:
        for slip, model in settings:
            sc = scenario_for(size, slip)
            pmax = plan_max_probability(sc).probability
            grid = peer_grid(sc)
            for seed in range(args.seeds):
                c0 = time.process_time()
                res = learn(sc, seed=seed)
                cpu = time.process_time() - c0
                p_ltlrl = verify_policy(sc, res.policy, min_probability=0.0).probability["both"]
                with tempfile.TemporaryDirectory(prefix="ltlrl-lcrl-") as tmp:
                    row = _lcrl(args.lcrl_python, grid, seed, slip, model, Path(tmp))
                    greedy = json.loads((Path(tmp) / f"{grid['name']}_seed{seed}.json").read_text())["greedy"]
                p_lcrl = verify_policy(sc, to_policy(sc, greedy), min_probability=0.0).probability["both"]
                rows.append({"grid": size, "slip": slip, "p": p_ltlrl, "pl": p_lcrl, "cpu": cpu,
                             "cpul": row["cpu_s"], "steps": res.stats.env_steps, "stepsl": row["env_steps"]})
                print(f"| {size}×{size} | {slip} ({model}) | {seed} | {pmax:.4f} | {p_ltlrl:.4f} | "
                      f"{cpu:.3f} | {res.stats.env_steps:,} | {p_lcrl:.4f} | {row['cpu_s']:.3f} | "
                      f"{row['env_steps']:,} | {row['success_rate']:.2f} | {cpu / row['cpu_s']:.3f} |",
                      flush=True)
    print()
    for size in args.sizes:
        for slip, _model in settings:
            rs = [r for r in rows if r["grid"] == size and r["slip"] == slip]
            ge = sum(r["p"] >= r["pl"] - 1e-9 for r in rs)
            ratio = statistics.median(r["cpu"] / r["cpul"] for r in rs)
            tenth = sum(r["cpu"] <= r["cpul"] / 10 for r in rs)
            steps = statistics.median(r["steps"] for r in rs)
            print(f"- {size}×{size}, slip {slip}: ltlrl P ≥ LCRL P on {ge}/{len(rs)} seeds; median CPU ratio "
                  f"ltlrl/LCRL {ratio:.3f}, ≤ 1/10 on {tenth}/{len(rs)}; median env steps {steps:,.0f} "
                  f"vs {statistics.median(r['stepsl'] for r in rs):,.0f}")
    sizes = " ".join(map(str, args.sizes))
    print(f"\ncommand: python bench/lcrl_policy.py --seeds {args.seeds} --sizes {sizes}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
