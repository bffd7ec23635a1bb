"""Benchmark the verifier's probabilities of slippery policies, next to the Storm route on the same chain.

Usage: ``python bench/verify_prob_bench.py [--sizes 1e3 1e5 1e6] [--no-storm] [--storm-max N]``

Rows:

* *planned* chains: a slippery example with the slippery planner's complete policy (``ltlrl plan``),
  verified by ``verify_policy`` (the timings it reports: ``induced`` = exploring the chain, today a
  Python loop; ``probability`` = the three numbers P(task), P(safe), P(both) from the explored chain);
* *generated* chains of about 10³, 10⁵ and 10⁶ states: one robot on an open N × N map with scattered
  obstacles, walking down a shortest-path field towards G with slip 0.1, built directly as arrays
  (``Chain``) — the probability engine's own speed, ``P(!obs U goal)``.

The Storm route is timed as export (DRN text) + ``build_model_from_drn`` + ``P=? [φ]``; it is skipped above
``--storm-max`` states (its text file alone is hundreds of MB there). Wall times in seconds, one run each
(the chains are large enough for the noise of a shared machine to matter little); the process CPU time is
in parentheses. The numbers of the two routes are printed side by side, and must agree within 1e-6.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ltlrl.automata import translate
from ltlrl.envs import load_scenario
from ltlrl.ltl import parse
from ltlrl.verify import verify_policy
from ltlrl.verify.probability import Chain, formula_probability

ROOT = Path(__file__).resolve().parent.parent

PLANNED = [
    ("slippery_reach_avoid (1 robot, 6x6)", "examples/slippery_reach_avoid.toml"),
    ("slippery_5x5 (2 robots)", "bench/scenarios/slippery_5x5.toml"),
    ("slippery_12x12 (2 robots)", "bench/scenarios/slippery_12x12.toml"),
]


def generated_chain(n_side: int, *, slip: float = 0.1, seed: int = 0) -> tuple[Chain, int]:
    """One robot on an ``n_side`` x ``n_side`` map, 2 % obstacles, goal in the far corner, going down the
    BFS distance field (around obstacles); returns the chain and its number of transitions."""
    rng = np.random.default_rng(seed)
    n = n_side * n_side
    obstacle = rng.random(n) < 0.02
    goal = n - 1
    obstacle[[0, goal]] = False
    r, c = np.divmod(np.arange(n), n_side)
    moves = np.stack([np.where(r > 0, np.arange(n) - n_side, np.arange(n)),  # up
                      np.where(r < n_side - 1, np.arange(n) + n_side, np.arange(n)),  # down
                      np.where(c > 0, np.arange(n) - 1, np.arange(n)),  # left
                      np.where(c < n_side - 1, np.arange(n) + 1, np.arange(n))], axis=1)  # right
    dist = np.full(n, np.iinfo(np.int64).max, dtype=np.int64)  # BFS from the goal over free cells
    dist[goal] = 0
    frontier = np.array([goal])
    d = 0
    while len(frontier):
        d += 1
        nb = moves[frontier].ravel()
        nb = np.unique(nb[(~obstacle[nb]) & (dist[nb] > d)])
        dist[nb] = d
        frontier = nb
    action = np.argmin(np.where(obstacle[moves], np.iinfo(np.int64).max, dist[moves]), axis=1)
    # outcomes: the intended move (1 - slip + slip/4) and the three other moves (slip/4 each); the run is
    # decided on arriving at G or at an obstacle, so what happens after does not matter
    probs = np.full((n, 4), slip / 4)
    probs[np.arange(n), action] += 1 - slip
    dst = moves.ravel()
    bits = np.where(dst == goal, 1, 0) | np.where(obstacle[dst], 2, 0)  # aps: goal, obs
    ptr = np.arange(0, 4 * n + 1, 4, dtype=np.int64)
    chain = Chain(np.append(ptr, 4 * n + 1), np.append(dst, 0), np.append(bits, 0),
                  np.append(probs.ravel(), 1.0), ("goal", "obs"))
    return chain, 4 * n


def generated_drn(chain: Chain) -> str:
    """The generated chain as DRN (labels on states: a cell's label is that of arriving there)."""
    n = chain.n
    label = np.zeros(n, dtype=np.int64)
    label[chain.dst[:-1]] = chain.bits[:-1]
    names = {0: "", 1: " goal", 2: " obs", 3: " goal obs"}
    out = ["@type: DTMC", "@parameters", "", "@reward_models", "", "@nr_states", str(n), "@nr_choices",
           str(n), "@model"]
    lab = label.tolist()
    dst = chain.dst.tolist()
    prob = chain.prob.tolist()
    ptr = chain.ptr.tolist()
    for v in range(n):
        out.append(f"state {v}{' init' if v == 0 else ''}{names[lab[v]]}")
        out.append("\taction 0")
        merged: dict[int, float] = {}
        for e in range(ptr[v], ptr[v + 1]):
            merged[dst[e]] = merged.get(dst[e], 0.0) + prob[e]
        out.extend(f"\t\t{w} : {p!r}" for w, p in sorted(merged.items()))
    return "\n".join(out) + "\n"


def _storm(text: str, formula: str) -> tuple[float, float]:
    import stormpy

    t = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="ltlrl-bench-") as tmp:
        path = Path(tmp) / "chain.drn"
        path.write_text(text, encoding="utf-8")
        model = stormpy.build_model_from_drn(str(path))
    props = stormpy.parse_properties(f"P=? [ {formula} ]")
    res = stormpy.model_checking(model, props[0])
    return float(res.get_value(0) if hasattr(res, "get_value") else res.at(0)), time.perf_counter() - t


def _clock() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def bench_planned(label: str, path: str, *, storm: bool, storm_max: int) -> str:
    from ltlrl.plan import plan_max_probability
    from ltlrl.verify.storm import induced_to_drn, to_prism

    sc = load_scenario(ROOT / path)
    res = plan_max_probability(sc)
    policy = res.policy() if callable(res.policy) else res.policy
    verify_policy(sc, policy)  # warm up: imports, translations
    t, tc = _clock()
    cert = verify_policy(sc, policy)
    wall, cpu = time.perf_counter() - t, time.process_time() - tc
    pr = cert.probability
    assert pr is not None
    storm_cell = "skipped"
    if storm and cert.induced_states <= storm_max:
        t0 = time.perf_counter()
        text = induced_to_drn(cert.induced_system)
        export = time.perf_counter() - t0
        value, rest = _storm(text, to_prism(parse(pr["formulas"]["both"])))
        assert abs(value - pr["both"]) <= 1e-6, (value, pr["both"])
        storm_cell = f"{export + rest:.2f} (P = {value:.6f})"
    tm = cert.timings
    return (f"| {label}, planned | {cert.induced_states:,} | {cert.induced_transitions:,} | "
            f"{tm['induced']:.2f} | {tm['probability']:.2f} | {wall:.2f} ({cpu:.2f}) | {pr['both']:.6f} | "
            f"{storm_cell} |")


def bench_generated(target: int, *, storm: bool, storm_max: int) -> str:
    side = max(3, round(target ** 0.5))
    chain, m = generated_chain(side)
    aut = translate(parse("!obs U goal"), backend="builtin")
    formula_probability(chain, aut)  # warm up
    t, tc = _clock()
    solved = formula_probability(chain, aut)
    wall, cpu = time.perf_counter() - t, time.process_time() - tc
    storm_cell = "skipped"
    if storm and chain.n <= storm_max:
        t0 = time.perf_counter()
        text = generated_drn(chain)
        export = time.perf_counter() - t0
        value, rest = _storm(text, '(!"obs") U "goal"')
        assert abs(value - solved.value) <= 1e-6, (value, solved.value)
        storm_cell = f"{export + rest:.2f} (P = {value:.6f})"
    return (f"| generated {side}x{side}, 1 robot | {chain.n:,} | {m:,} | – | {wall:.2f} ({cpu:.2f}) | "
            f"{wall:.2f} ({cpu:.2f}) | {solved.value:.6f} | {storm_cell} |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="*", type=float, default=[1e3, 1e5, 1e6])
    parser.add_argument("--no-planned", action="store_true", help="only the generated chains")
    parser.add_argument("--no-storm", action="store_true")
    parser.add_argument("--storm-max", type=int, default=200_000,
                        help="skip the Storm route above this many states (default 200,000)")
    args = parser.parse_args(argv)
    storm = not args.no_storm
    if storm:
        try:
            import stormpy  # noqa: F401
        except ImportError:
            print("stormpy missing: the Storm route is skipped", file=sys.stderr)
            storm = False
    print(f"verifier probabilities, {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; seconds (CPU in parentheses)\n")
    print("| chain | states | transitions | explore (s) | P(task), P(safe), P(both) (s) | total (s) | "
          "P(task and safe) | Storm route: export + build + check (s) |")
    print("|---|---|---|---|---|---|---|---|")
    if not args.no_planned:
        for label, path in PLANNED:
            print(bench_planned(label, path, storm=storm, storm_max=args.storm_max), flush=True)
    for size in args.sizes:
        print(bench_generated(int(size), storm=storm, storm_max=args.storm_max), flush=True)
    print(f"\ncommand: python bench/verify_prob_bench.py{' ' + ' '.join(argv) if argv else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
