"""Benchmark of the built-in LTL -> Büchi translator: time and automaton size on a published suite.

The suite is the 55 formulas of Dwyer, Avrunin & Corbett's property specification patterns (11 patterns x 5
scopes, as in Spot's ``genltl --dac-patterns``; written here in Spot syntax, APs p q r s t z), plus 100 random
formulas (4 APs, depth <= 5, every operator) drawn with a fixed seed.

Usage::

    python bench/translate_bench.py [--repeat 7] [--seed 2024] [--random 100]

Prints a markdown table and the command that reproduces it; exits 1 if any suite formula takes >= 100 ms
(median CPU time, which a busy machine does not inflate; the wall time is printed as well).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from ltlrl.automata._builtin import translate_builtin
from ltlrl.ltl import parse
from ltlrl.ltl.formula import (
    FALSE,
    TRUE,
    And,
    Atom,
    Equiv,
    Finally,
    Formula,
    Globally,
    Implies,
    Next,
    Not,
    Or,
    Release,
    StrongRelease,
    Until,
    WeakUntil,
    Xor,
)

LIMIT_MS = 100.0

# Dwyer et al., "Patterns in property specifications for finite-state verification", ICSE 1999.
# Scopes in order: globally, before r, after q, between q and r, after q until r.
DAC_PATTERNS = [
    # absence: p is false
    "G !p",
    "F r -> (!p U r)",
    "G (q -> G !p)",
    "G ((q & !r & F r) -> (!p U r))",
    "G (q & !r -> (!p W r))",
    # existence: p becomes true
    "F p",
    "!r W (p & !r)",
    "G !q | F (q & F p)",
    "G (q & !r -> (!r W (p & !r)))",
    "G (q & !r -> (!r U (p & !r)))",
    # bounded existence: p becomes true at most twice
    "!p W (p W (!p W (p W G !p)))",
    "F r -> ((!p & !r) U (r | ((p & !r) U (r | ((!p & !r) U (r | ((p & !r) U (r | (!p U r)))))))))",
    "F q -> (!q U (q & (!p W (p W (!p W (p W G !p))))))",
    "G ((q & F r) -> ((!p & !r) U (r | ((p & !r) U (r | ((!p & !r) U (r | ((p & !r) U (r | (!p U r))))))))))",
    "G (q -> ((!p & !r) U (r | ((p & !r) U (r | ((!p & !r) U (r | ((p & !r) U (r | (!p W r) | G p)))))))))",
    # universality: p is true
    "G p",
    "F r -> (p U r)",
    "G (q -> G p)",
    "G ((q & !r & F r) -> (p U r))",
    "G (q & !r -> (p W r))",
    # precedence: s precedes p
    "!p W s",
    "F r -> (!p U (s | r))",
    "G !q | F (q & (!p W s))",
    "G ((q & !r & F r) -> (!p U (s | r)))",
    "G (q & !r -> (!p W (s | r)))",
    # response: s responds to p
    "G (p -> F s)",
    "F r -> ((p -> (!r U (s & !r))) U r)",
    "G (q -> G (p -> F s))",
    "G ((q & !r & F r) -> ((p -> (!r U (s & !r))) U r))",
    "G (q & !r -> ((p -> (!r U (s & !r))) W r))",
    # precedence chain: s, t precedes p
    "F p -> (!p U (s & !p & X (!p U t)))",
    "F r -> (!p U (r | (s & !p & X (!p U t))))",
    "G !q | (!q U (q & (F p -> (!p U (s & !p & X (!p U t))))))",
    "G ((q & F r) -> (!p U (r | (s & !p & X (!p U t)))))",
    "G (q -> (F p -> (!p U (r | (s & !p & X (!p U t))))))",
    # precedence chain: p precedes s, t
    "F (s & X F t) -> (!s U p)",
    "F r -> (!(s & !r & X (!r U (t & !r))) U (r | p))",
    "G !q | (!q U (q & (F (s & X F t) -> (!s U p))))",
    "G ((q & F r) -> (!(s & !r & X (!r U (t & !r))) U (r | p)))",
    "G (q -> (!(s & !r & X (!r U (t & !r))) U (r | p) | G !(s & X F t)))",
    # response chain: p responds to s, t
    "G (s & X F t -> X F (t & F p))",
    "F r -> ((s & X (!r U t) -> X (!r U (t & F p))) U r)",
    "G (q -> G (s & X F t -> X (!t U (t & F p))))",
    "G ((q & F r) -> ((s & X (!r U t) -> X (!r U (t & F p))) U r))",
    "G (q -> ((s & X (!r U t) -> X (!r U (t & F p))) U (r | G (s & X (!r U t) -> X (!r U (t & F p))))))",
    # response chain: s, t responds to p
    "G (p -> F (s & X F t))",
    "F r -> ((p -> (!r U (s & !r & X (!r U t)))) U r)",
    "G (q -> G (p -> F (s & X F t)))",
    "G ((q & F r) -> ((p -> (!r U (s & !r & X (!r U t)))) U r))",
    "G (q -> ((p -> (!r U (s & !r & X (!r U t)))) U (r | G (p -> (s & X F t)))))",
    # constrained chain: s, t without z responds to p
    "G (p -> F (s & !z & X (!z U t)))",
    "F r -> ((p -> (!r U (s & !r & !z & X ((!r & !z) U t)))) U r)",
    "G (q -> G (p -> F (s & !z & X (!z U t))))",
    "G ((q & F r) -> ((p -> (!r U (s & !r & !z & X ((!r & !z) U t)))) U r))",
    "G (q -> ((p -> (!r U (s & !r & !z & X ((!r & !z) U t)))) U (r | G (p -> (s & !z & X (!z U t))))))",
]

_UNARY = (Not, Next, Finally, Globally)
_BINARY = (And, Or, Implies, Equiv, Xor, Until, Release, WeakUntil, StrongRelease)


def random_formula(rng: np.random.Generator, aps: tuple[str, ...], depth: int) -> Formula:
    """A random formula of depth <= ``depth``: leaf 1/4, unary 1/4, binary 1/2 at each level."""
    leaves: list[Formula] = [Atom(a) for a in aps] + [TRUE, FALSE]
    if depth == 0:
        return leaves[int(rng.integers(len(leaves)))]
    roll = rng.random()
    if roll < 0.25:
        return leaves[int(rng.integers(len(leaves)))]
    if roll < 0.5:
        return _UNARY[int(rng.integers(len(_UNARY)))](random_formula(rng, aps, depth - 1))
    cls = _BINARY[int(rng.integers(len(_BINARY)))]
    return cls(random_formula(rng, aps, depth - 1), random_formula(rng, aps, depth - 1))


def measure(f: Formula, repeat: int) -> tuple[float, int, int, bool, float]:
    """Median CPU time (ms), states, edges, deterministic, median wall time (ms).

    CPU time (``time.process_time``) is the robust figure on a shared machine; wall time is also reported.
    """
    cpu, wall = [], []
    aut = None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        aut = translate_builtin(f)
        cpu.append((time.process_time() - c0) * 1000)
        wall.append((time.perf_counter() - t0) * 1000)
    assert aut is not None
    det = aut.is_deterministic()
    return statistics.median(cpu), aut.n_states, len(aut.edges), det, statistics.median(wall)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="repeats per formula (median is reported)")
    parser.add_argument("--seed", type=int, default=2024, help="seed of the random formulas")
    parser.add_argument("--random", type=int, default=100, help="number of random formulas")
    args = parser.parse_args(argv)

    print(f"Command: `python bench/translate_bench.py --repeat {args.repeat} --seed {args.seed} "
          f"--random {args.random}`\n")
    print("## Dwyer et al. specification patterns (built-in translator)\n")
    print("| # | formula | states | edges | det | CPU ms | wall ms |")
    print("|---:|---|---:|---:|:---:|---:|---:|")
    slow = []
    suite = []
    for k, text in enumerate(DAC_PATTERNS, 1):
        ms, n, e, det, wall = measure(parse(text), args.repeat)
        suite.append((ms, n, e, det, wall))
        if ms >= LIMIT_MS:
            slow.append(text)
        cell = text.replace("|", "\\|")  # a bare | would split the markdown cell
        print(f"| {k} | `{cell}` | {n} | {e} | {'yes' if det else 'no'} | {ms:.1f} | {wall:.1f} |")
    times = [s[0] for s in suite]
    print(f"\nSuite: {len(suite)} formulas, total states {sum(s[1] for s in suite)}, "
          f"deterministic {sum(s[3] for s in suite)}/{len(suite)}, "
          f"CPU time median {statistics.median(times):.1f} ms, max {max(times):.1f} ms, "
          f"total {sum(times):.0f} ms (wall total {sum(s[4] for s in suite):.0f} ms).\n")

    rng = np.random.default_rng(args.seed)
    rand = [measure(random_formula(rng, ("a", "b", "c", "d"), 5), args.repeat) for _ in range(args.random)]
    print(f"## {args.random} random formulas (4 APs, depth <= 5, seed {args.seed})\n")
    print("| statistic | median | mean | p90 | max |")
    print("|---|---:|---:|---:|---:|")
    for label, idx in (("CPU time (ms)", 0), ("wall time (ms)", 4), ("states", 1), ("edges", 2)):
        vals = sorted(r[idx] for r in rand)
        p90 = vals[min(len(vals) - 1, int(0.9 * len(vals)))]
        print(f"| {label} | {statistics.median(vals):.1f} | {statistics.mean(vals):.1f} | {p90:.1f} | "
              f"{max(vals):.1f} |")
    print(f"\nDeterministic: {sum(r[3] for r in rand)}/{len(rand)}.")
    if slow:
        print(f"\nFAIL: {len(slow)} suite formula(s) took >= {LIMIT_MS:.0f} ms: {slow}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
