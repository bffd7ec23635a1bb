"""Compile time and stepping speed of the compiled gridworld: python bench/env_bench.py [--quick].

First table: compile time, median of 20 runs (``time.perf_counter``) of ``load_scenario`` (TOML parse and
validation, including the reachability checks), of ``GridWorld.from_scenario`` on a grid whose derived
tables are not cached yet ("cold"), and of both together on a freshly read file (what ``ltlrl verify``
pays). Second table: (a) the Python ``GridEnv.step`` (one joint-option time step with validation and labels),
(b) ``GridWorld.step`` on cell tuples (the learner's inner loop), and (c) vectorized table lookups over a
batch (``step_batch`` + ``labels`` + ``encode_batch``: next cells, label bitmasks and joint indices for B
transitions at once). Prints a markdown table and the command that reproduces it.
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ltlrl.envs import GridEnv, GridWorld, load_scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ["reach_avoid_5x5", "reach_avoid_12x12", "three_agents"]


def best_rate(fn: Callable[[], object], n: int, repeats: int) -> float:
    """Best of ``repeats`` runs of ``fn()`` doing ``n`` steps: steps per second."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return n / best


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    """Median over ``repeats`` runs of ``fn()``, in milliseconds."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


def bench_compile(name: str, repeats: int) -> dict[str, float | int | str]:
    path = ROOT / "examples" / f"{name}.toml"
    sc = load_scenario(path)
    colds = [dataclasses.replace(sc, grid=dataclasses.replace(sc.grid)) for _ in range(repeats)]  # no cache
    it = iter(colds)
    return {
        "scenario": name,
        "C": sc.grid.height * sc.grid.width - len(sc.grid.walls),
        "n": len(sc.agents),
        "load_scenario ms": round(median_ms(lambda: load_scenario(path), repeats), 2),
        "from_scenario ms (cold)": round(median_ms(lambda: GridWorld.from_scenario(next(it)), repeats), 2),
        "load + compile ms": round(median_ms(lambda: GridWorld.from_scenario(load_scenario(path)), repeats),
                                   2),
    }


def bench(name: str, n_python: int, batch: int, repeats: int) -> dict[str, float | int | str]:
    sc = load_scenario(ROOT / "examples" / f"{name}.toml")
    t0 = time.perf_counter()
    w = GridWorld.from_scenario(sc)
    build = time.perf_counter() - t0
    rng = np.random.default_rng(0)

    env = GridEnv(w, seed=0)
    choices = [rng.integers(0, 4, size=n_python) for _ in range(w.n_agents)]  # primitive moves

    def run_env() -> None:
        env.reset(seed=0)
        for t in range(n_python):
            env.step(tuple(int(c[t]) for c in choices))

    def run_world() -> None:
        cells = w.start
        for t in range(n_python):
            nxt = w.step(cells, tuple(int(c[t]) for c in choices))
            w.label(cells, nxt)
            cells = nxt

    cells = rng.integers(0, w.n_cells, size=(batch, w.n_agents))
    actions = rng.integers(0, 5, size=(batch, w.n_agents))

    def run_batch() -> None:
        nxt = w.step_batch(cells, actions)
        w.labels(cells, nxt)
        w.encode_batch(nxt)

    t0 = time.perf_counter()
    table = w.state_labels()
    table_time = time.perf_counter() - t0
    idx = rng.integers(0, w.n_joint, size=batch)

    def run_lookup() -> None:
        table[idx]

    return {
        "scenario": name,
        "C": w.n_cells,
        "n": w.n_agents,
        "joint states": w.n_joint,
        "build ms (1 run)": round(build * 1e3, 2),
        "label table MB (8·C^n)": round(table.nbytes / 1e6, 2),
        "label table ms": round(table_time * 1e3, 1),
        "GridEnv.step /s": best_rate(run_env, n_python, repeats),
        "GridWorld.step+label /s": best_rate(run_world, n_python, repeats),
        "batched step+labels /s": best_rate(run_batch, batch, repeats),
        "state-label lookup /s": best_rate(run_lookup, batch, repeats),
    }


def fmt(v: float | int | str) -> str:
    if isinstance(v, float) and v > 1000:
        return f"{v:,.0f}"
    return str(v)


def print_table(rows: list[dict[str, float | int | str]]) -> None:
    cols = list(rows[0])
    print("| " + " | ".join(cols) + " |")
    print("|" + "|".join("---" for _ in cols) + "|")
    for r in rows:
        print("| " + " | ".join(fmt(r[c]) for c in cols) + " |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer steps (a smoke run)")
    args = parser.parse_args(argv)
    n_python, batch, repeats = (2_000, 10_000, 1) if args.quick else (20_000, 200_000, 5)
    compile_repeats = 5 if args.quick else 20
    print_table([bench_compile(name, compile_repeats) for name in SCENARIOS])
    print()
    print(f"Compile: median of {compile_repeats} runs.")
    print()
    print_table([bench(name, n_python, batch, repeats) for name in SCENARIOS])
    print()
    print(f"Python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}; "
          f"batch size {batch}, best of {repeats}.")
    print(f"Reproduce: python bench/env_bench.py{' --quick' if args.quick else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
