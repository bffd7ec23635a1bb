"""Benchmark the executors of ``ltlrl bench`` / ``ltlrl sweep``: Ray's cost per task next to the local pool's,
and the speed-up of a sweep on this machine's cores.

Usage: ``python bench/sweep_bench.py [--tiny N] [--repeat R] [--seeds S]``

*Per task*: ``--tiny`` near-empty runs (the one-robot 3×3 grid, 1 learning step: a few milliseconds of
work each) go through each executor with 2 workers. What the executor adds per run is its CPU time per run
(of the whole process tree: driver, workers, Ray's raylet and GCS, read from /proc) minus the run's own
CPU time in this process; wall time per run is printed beside it. Ray's instance is started beforehand and
its start-up (``ray.init`` plus the first tasks, which start the worker processes) is reported apart.
*Sweep*: ``examples/sweeps/paper_protocol.toml`` with ``--seeds`` seeds (4 settings × seeds runs of about 0.5
CPU s each) in this process (1 worker), on the local pool (2 workers) and on Ray (2 CPUs); speed-up =
in-process wall ÷ executor wall, with the CPU seconds beside it. Every measurement runs in a fresh process
(Ray's threads never meet a fork), the three kinds in turn, ``--repeat`` times; medians, printed with the
load average: wall times mean little on a shared machine, CPU times stay fair.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ltlrl.bench import RunSpec, run_parallel, run_spec
from ltlrl.bench.ray_executor import ray_session
from ltlrl.bench.sweep import load_sweep, sweep_runs

ROOT = Path(__file__).resolve().parent.parent
SWEEP = ROOT / "examples" / "sweeps" / "paper_protocol.toml"
MODES = ("inproc", "local", "ray")


def _load() -> float:
    return round(os.getloadavg()[0], 2)


def _cpu() -> float:
    """CPU seconds of this process, its finished children, and every live descendant (Ray's raylet, GCS
    and workers are descendants of the driver that started them; local workers are children)."""
    tick = os.sysconf("SC_CLK_TCK")
    parent: dict[int, int] = {}
    times: dict[int, float] = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parent[int(d.name)] = int(fields[1])
        times[int(d.name)] = (int(fields[11]) + int(fields[12])) / tick
    me = os.getpid()
    total = 0.0
    for pid, t in times.items():
        p = pid
        while p not in (0, 1, me) and p in parent:
            p = parent[p]
        if p == me and pid != me:
            total += t
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return total + own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _timed(fn: Callable[[], Any]) -> tuple[float, float]:
    """Wall and CPU seconds (of the whole process tree) of ``fn()``."""
    t, c = time.perf_counter(), _cpu()
    fn()
    return time.perf_counter() - t, _cpu() - c


def _tiny(n: int) -> list[RunSpec]:
    return [
        RunSpec(
            "sweep",
            "learn",
            "examples/single_agent_3x3.toml",
            "options",
            seed=s,
            root=str(ROOT),
            settings=(("fixed_steps", 1), ("optimal_budget", 0)),
        )
        for s in range(n)
    ]


def measure(mode: str, n_tiny: int, seeds: int) -> dict[str, float]:
    """One measurement in this (fresh) process: per-run time of the tiny runs, wall time of the sweep."""
    tiny = _tiny(n_tiny)
    runs = sweep_runs(dataclasses.replace(load_sweep(SWEEP), seeds=tuple(range(seeds))))
    for s in tiny[:3] + runs[:2]:
        run_spec(s)  # imports and caches of this process (forked workers inherit them)
    if mode == "inproc":
        return _measured(lambda: [run_spec(s) for s in tiny], lambda: run_parallel(runs, jobs=1), len(tiny))
    if mode == "local":
        return _measured(lambda: run_parallel(tiny, jobs=2), lambda: run_parallel(runs, jobs=2), len(tiny))
    t = time.perf_counter()
    with ray_session(num_cpus=2):
        run_parallel(tiny[:2], executor="ray")  # starts both worker processes
        start = time.perf_counter() - t
        run_parallel(tiny[:2] + runs[:2], executor="ray")  # warm the workers like the local ones
        out = _measured(
            lambda: run_parallel(tiny, executor="ray"), lambda: run_parallel(runs, executor="ray"), len(tiny)
        )
    return out | {"start": start}


def _measured(tiny: Callable[[], Any], sweep: Callable[[], Any], n: int) -> dict[str, float]:
    tw, tc = _timed(tiny)
    sw, sc = _timed(sweep)
    return {"tiny_wall": tw / n, "tiny_cpu": tc / n, "sweep_wall": sw, "sweep_cpu": sc}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tiny", type=int, default=60, help="near-empty runs per executor (default 60)")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions, median taken (default 3)")
    ap.add_argument("--seeds", type=int, default=5, help="seeds of the sweep (default 5: 20 runs)")
    ap.add_argument("--measure", choices=MODES, help=argparse.SUPPRESS)  # one measurement, as JSON
    args = ap.parse_args()
    if args.measure:
        print(json.dumps(measure(args.measure, args.tiny, args.seeds)))
        return
    modes = MODES if importlib.util.find_spec("ray") else MODES[:2]
    got: dict[str, list[dict[str, float]]] = {m: [] for m in modes}
    load0 = _load()
    for rep in range(args.repeat):
        for m in modes[rep % len(modes) :] + modes[: rep % len(modes)]:  # rotate: each mode sees the load
            out = subprocess.run(
                [
                    sys.executable,
                    __file__,
                    "--measure",
                    m,
                    "--tiny",
                    str(args.tiny),
                    "--seeds",
                    str(args.seeds),
                ],
                check=True,
                capture_output=True,
                text=True,
                timeout=1800,
            )
            got[m].append(json.loads(out.stdout.strip().splitlines()[-1]))
    load1 = _load()

    def med(m: str, k: str) -> float:
        return statistics.median(x[k] for x in got[m])

    def ms(x: float) -> str:
        return f"{x * 1000:.1f}"

    n_runs = len(sweep_runs(dataclasses.replace(load_sweep(SWEEP), seeds=tuple(range(args.seeds)))))
    print(
        f"Measured on {os.cpu_count()} cores, load average {load0} → {load1}; each figure is the median of "
        f"{args.repeat} fresh processes (`python bench/sweep_bench.py --tiny {args.tiny} --repeat "
        f"{args.repeat} --seeds {args.seeds}`). *CPU*: of the whole process tree (driver, workers, Ray's "
        "raylet and GCS), robust to a busy machine; *wall*: what a user waits.\n"
    )
    if "ray" not in got:
        print("*Ray is not installed (pip install 'ltlrl[ray]'): only the local pool was measured.*\n")
    print(
        f"**Per run**, {args.tiny} near-empty runs (one learning step, 3×3 grid) on 2 workers: what each "
        "executor adds to a run's own cost (the run in this process).\n"
    )
    print("| executor | CPU ms per run | added CPU ms per run | wall ms per run |")
    print("|---|---|---|---|")
    base_cpu = med("inproc", "tiny_cpu")
    added = {m: med(m, "tiny_cpu") - base_cpu for m in got}
    names = {
        "inproc": "in this process",
        "local": "local pool (fork, 2 processes)",
        "ray": "Ray (local instance, 2 CPUs)",
    }
    for m in got:
        extra = "–" if m == "inproc" else ms(added[m])
        print(f"| {names[m]} | {ms(med(m, 'tiny_cpu'))} | {extra} | {ms(med(m, 'tiny_wall'))} |")
    if "ray" in got:
        ratio = f"{added['ray'] / added['local']:.1f}×" if added["local"] > 0 else "–"
        print(
            f"\nRay's overhead per run: **{ratio} the local pool's** in CPU "
            f"({ms(added['ray'])} vs {ms(added['local'])} ms). Ray's start-up (`ray.init`, local instance, "
            f"and the first two tasks, which start the worker processes): {med('ray', 'start'):.1f} s wall, "
            "once per command.\n"
        )
    print(
        f"**A sweep**: the {n_runs} runs of `examples/sweeps/{SWEEP.name}` with {args.seeds} seeds.\n"
    )
    print("| executor | wall s | speed-up | CPU s |")
    print("|---|---|---|---|")
    base = med("inproc", "sweep_wall")
    for m in got:
        label = names[m].replace("local pool (fork, 2 processes)", "local pool (2 workers)")
        label = label.replace("in this process", "in this process (1 worker)")
        label += " (start-up not included)" if m == "ray" else ""
        wall = med(m, "sweep_wall")
        print(f"| {label} | {wall:.2f} | {base / wall:.2f}× | {med(m, 'sweep_cpu'):.2f} |")


if __name__ == "__main__":
    main()
