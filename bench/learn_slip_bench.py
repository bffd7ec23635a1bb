"""Benchmark of ``ltlrl learn`` with slip (the probability objective): per scenario, slip and seed, the
learned policy's exact probability P (the learner's check), the same number from ``ltlrl verify
--min-probability`` on the written run directory, the planner's Pmax, CPU seconds and environment steps.

    python bench/learn_slip_bench.py                 # the default set, 5 seeds (several minutes on 2 cores)
    python bench/learn_slip_bench.py --seeds 2 --quick

Prints a markdown table (one row per run) and a summary per case; nothing is asserted (docs/benchmarks.md).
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

ROOT = Path(__file__).resolve().parent.parent

#: (scenario path, slip or None for the file's own)
CASES = [
    ("examples/reach_avoid_5x5.toml", 0.05), ("examples/reach_avoid_5x5.toml", 0.1),
    ("examples/reach_avoid_8x8.toml", 0.05), ("examples/reach_avoid_8x8.toml", 0.1),
    ("examples/reach_avoid_12x12.toml", 0.05), ("examples/reach_avoid_12x12.toml", 0.1),
    ("examples/slippery_reach_avoid.toml", 0.05), ("examples/slippery_reach_avoid.toml", 0.1),
    ("examples/slippery_patrol.toml", 0.05), ("examples/slippery_patrol.toml", 0.1),
    ("bench/scenarios/slippery_5x5.toml", 0.05), ("bench/scenarios/slippery_5x5.toml", 0.1),
    ("bench/scenarios/slippery_12x12.toml", 0.05), ("bench/scenarios/slippery_12x12.toml", 0.1),
]

QUICK = [c for c in CASES if "12x12" not in c[0]]


def _scenario(path: str, slip: float):  # type: ignore[no-untyped-def]
    from ltlrl.envs import parse_scenario

    text = (ROOT / path).read_text(encoding="utf-8")
    text = re.sub(r"(?m)^slip = .*$", f"slip = {slip}", text)
    return parse_scenario(text, source=path)


def _verify(run_dir: Path, p: float, timeout: float) -> tuple[float | None, str]:
    """``ltlrl verify RUN --min-probability p --json`` in a fresh process: (its P(task and safe), verdict)."""
    cmd = [sys.executable, "-m", "ltlrl", "verify", str(run_dir), "--min-probability", f"{p:.12f}", "--json"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return None, f"verify: over {timeout:g} s"
    try:
        cert = json.loads(proc.stdout)
    except ValueError:
        return None, f"verify: exit {proc.returncode}: {proc.stderr.strip()[:80]}"
    prob = (cert.get("probability") or {}).get("both")
    return prob, cert.get("verdict", "?")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="skip the 12x12 grids")
    ap.add_argument("--verify-timeout", type=float, default=60.0)
    ap.add_argument("--only", default=None, metavar="TEXT", help="only the cases whose path contains TEXT")
    args = ap.parse_args(argv)

    from ltlrl.learning import learn
    from ltlrl.plan import plan_max_probability
    from ltlrl.runs import write_run

    rows = []
    print("| scenario | slip | seed | P (learner, exact) | P (ltlrl verify) | verdict at P | Pmax | "
          "P − Pmax | "
          "CPU s | env steps |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for path, slip in (QUICK if args.quick else CASES):
        if args.only is not None and args.only not in path:
            continue
        sc = _scenario(path, slip)
        pmax = plan_max_probability(sc).probability
        for seed in range(args.seeds):
            c0 = time.process_time()
            res = learn(sc, seed=seed)
            cpu = time.process_time() - c0
            p = float(res.probability or 0.0)
            with tempfile.TemporaryDirectory(prefix="ltlrl-slipbench-") as tmp:
                run = write_run(Path(tmp) / "run", sc, res, optimal=False, plots=False)
                threshold = max(0.0, p - 1e-9) if not res.slip_info.get("exact") else p
                pv, verdict = _verify(run, threshold, args.verify_timeout) if res.certified else (None, "-")
            rows.append({"case": f"{sc.name} {slip}", "p": p, "pmax": pmax, "cpu": cpu,
                         "steps": res.stats.env_steps, "certified": res.certified, "verdict": verdict})
            pv_s = "—" if pv is None else f"{pv:.6f}"
            print(f"| {sc.name} | {slip} | {seed} | {p:.6f} | {pv_s} | {verdict} | {pmax:.6f} | "
                  f"{p - pmax:+.4f} | {cpu:.2f} | {res.stats.env_steps:,} |", flush=True)
    print()
    print("| case | worst P − Pmax | median CPU s | median env steps | check passed ⇒ verifier certified |")
    print("|---|---|---|---|---|")
    for case in dict.fromkeys(r["case"] for r in rows):
        rs = [r for r in rows if r["case"] == case]
        passed = sum(r["certified"] for r in rs)
        checked = sum(r["verdict"] == "certified" for r in rs)
        late = sum(r["verdict"].startswith("verify:") for r in rs)
        wrong = passed - checked - late
        verdict = ("— (the check failed: P = 0, nothing to certify)" if passed == 0 else
                   f"{'yes' if wrong == 0 else 'NO'}: {checked}/{passed} certified"
                   + (f", {late} not finished in {args.verify_timeout:g} s" if late else ""))
        print(f"| {case} | {min(r['p'] - r['pmax'] for r in rs):+.4f} | "
              f"{statistics.median(r['cpu'] for r in rs):.2f} | "
              f"{statistics.median(r['steps'] for r in rs):,.0f} | {verdict} |")
    print()
    print(f"command: python bench/learn_slip_bench.py --seeds {args.seeds}{' --quick' if args.quick else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
