"""Benchmark the verifier: median time of ``verify_policy`` on shipped examples, next to the Storm route.

Usage: ``python bench/verify_bench.py [--repeat N] [--examples NAME ...] [--run-dir RUN_DIR]``

For each example a policy is made by the exact planner (``ltlrl.plan``; when it is missing, by the
brute-force BFS of verify/bfs_policy.py), or read from ``--run-dir`` (e.g. a learned run). Times exclude
interpreter start and imports: *warm* = repeated calls in one process (the verifier's translations of φ and
¬φ are cached per formula), *cold* = the translation cache cleared before each call (everything rebuilt:
scenario → gridworld, both automata, induced system, products). The Storm route exports the induced chain
as an explicit DTMC (DRN) and asks stormpy for ``P=? [φ]`` (export, model build and check timed together);
its row is skipped, with the reason, when stormpy is absent or fails. Medians; wall time and, in
parentheses, process CPU time (less sensitive to a busy machine).
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from ltlrl.envs import GridWorld, Scenario, load_scenario
from ltlrl.policy import Policy, read_policy
from ltlrl.verify import build_induced, verify_policy
from ltlrl.verify.check import clear_translation_cache

ROOT = Path(__file__).resolve().parent.parent
DEFAULT = ("reach_avoid_12x12", "reach_avoid_5x5", "warehouse", "patrol")


def _policy(scenario: Scenario) -> tuple[Policy, str]:
    try:
        from ltlrl.plan import plan

        return plan(scenario).policy(), "planner"
    except ImportError:
        spec = importlib.util.spec_from_file_location("bfs_policy", ROOT / "verify" / "bfs_policy.py")
        assert spec is not None and spec.loader is not None
        mod = importlib.util.module_from_spec(spec)
        sys.modules["bfs_policy"] = mod
        spec.loader.exec_module(mod)
        return mod.shortest_lasso_policy(scenario)[0], "bfs"


def _median_ms(xs: list[float]) -> float:
    return statistics.median(xs) * 1000


def bench_one(name: str, scenario: Scenario, policy: Policy, source: str, repeat: int) -> dict[str, Any]:
    cert = verify_policy(scenario, policy)  # warm up (imports, caches)
    warm, warm_cpu, phases = [], [], {k: [] for k in cert.timings}
    for _ in range(repeat):
        t, tc = time.perf_counter(), time.process_time()
        c = verify_policy(scenario, policy)
        warm.append(time.perf_counter() - t)
        warm_cpu.append(time.process_time() - tc)
        for k, v in c.timings.items():
            phases[k].append(v)
    cold, cold_cpu = [], []
    for _ in range(max(3, repeat // 3)):
        clear_translation_cache()
        t, tc = time.perf_counter(), time.process_time()
        verify_policy(scenario, policy)
        cold.append(time.perf_counter() - t)
        cold_cpu.append(time.process_time() - tc)
    row: dict[str, Any] = {
        "example": name,
        "policy": source,
        "verdict": cert.verdict,
        "induced": cert.induced_states,
        "product": cert.product_states + cert.negation_product_states,
        "backend": cert.backend,
        "warm_ms": _median_ms(warm),
        "cold_ms": _median_ms(cold),
        "warm_cpu_ms": _median_ms(warm_cpu),
        "cold_cpu_ms": _median_ms(cold_cpu),
        "phases": {k: _median_ms(v) for k, v in phases.items()},
    }
    try:
        from ltlrl.verify.storm import storm_probability

        system = build_induced(GridWorld.from_scenario(scenario), policy)
        storm_probability(system, scenario.formula)  # warm up stormpy
        times, prob = [], None
        for _ in range(max(3, repeat // 3)):
            t = time.perf_counter()
            prob = storm_probability(system, scenario.formula)
            times.append(time.perf_counter() - t)
        row["storm_ms"], row["storm_p"] = _median_ms(times), prob
    except Exception as exc:  # any failure of the optional route: report it, never crash the benchmark
        row["storm_skip"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:100]
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30)
    parser.add_argument("--examples", nargs="*", default=list(DEFAULT))
    parser.add_argument("--run-dir", type=Path, help="also bench the policy of this run directory")
    args = parser.parse_args(argv)
    rows = []
    for name in args.examples:
        sc = load_scenario(ROOT / "examples" / f"{name}.toml")
        pol, src = _policy(sc)
        rows.append(bench_one(name, sc, pol, src, args.repeat))
    if args.run_dir is not None:
        sc = load_scenario(args.run_dir / "scenario.toml")
        rows.append(
            bench_one(
                f"{sc.name} ({args.run_dir})",
                sc,
                read_policy(args.run_dir / "policy.json"),
                "run dir",
                args.repeat,
            )
        )
    print(
        "| example | policy | verdict | induced states | product states | verify warm: wall (CPU) | "
        "verify cold: wall (CPU) | phases warm: model / translate / induced / check | Storm route |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ph = r["phases"]
        phases = " / ".join(f"{ph[k]:.1f}" for k in ("model", "translate", "induced", "check"))
        storm = (
            f"{r['storm_ms']:.1f} ms (P = {r['storm_p']:.6g})"
            if "storm_ms" in r
            else f"skipped: {r['storm_skip']}"
        )
        print(
            f"| {r['example']} | {r['policy']} | {r['verdict']} | {r['induced']} | {r['product']} | "
            f"{r['warm_ms']:.1f} ms ({r['warm_cpu_ms']:.1f}) | {r['cold_ms']:.1f} ms "
            f"({r['cold_cpu_ms']:.1f}) | {phases} ms | {storm} |"
        )
    print(
        f"\nbackend {rows[0]['backend'] if rows else '-'}; {args.repeat} repeats; machine: {sys.platform}, "
        f"Python {sys.version.split()[0]}"
    )
    print("command: python bench/verify_bench.py" + (f" --repeat {args.repeat}" if args.repeat != 30 else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
