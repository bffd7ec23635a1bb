"""Benchmark of the built-in LTL -> Büchi translator: sizes and times at the scale of real tasks.

1. Spot's own regression suite: genltl's dac, eh, sb, hkrss and p families and their negations (320
   formulas, ``ltlrl.automata.patterns``), sizes against Spot's pinned ``ltl2tgba -B`` sizes.
2. The targets of issue #18 (formulas whose cost used to grow with 2**propositions), before and after,
   with Debian's ``lbt`` (when installed) beside them, and a formula too large to translate, refused.
3. Family sweeps up to 20 propositions, time vs n, ltlrl vs ``lbt`` (picture: docs/img/translate_sweeps.png).
4. 100 random formulas (4 APs, depth <= 5, every operator), drawn with a fixed seed.
5. (``--sections dwyer``, not by default) the 55 Dwyer patterns cold, in fresh processes, head to head with
   other versions' source trees (``--against DIR``, e.g. ``git archive 6e250f6 ltlrl | tar -x -C DIR``).

Usage::

    python bench/translate_bench.py [--repeat 5] [--seed 2024] [--random 100] [--budget 10] [--no-plot]

Prints markdown and the command that reproduces it; exits 1 if a target row takes >= 1 s of CPU or has more
states than before. Times are CPU seconds of this process (``time.process_time``), which a busy machine does
not inflate; ``lbt`` runs as a subprocess and is timed by its own CPU time (``resource.getrusage``).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ltlrl.automata._builtin import translate_builtin
from ltlrl.automata.patterns import FAMILIES, spot_suite
from ltlrl.errors import AutomatonTooLarge
from ltlrl.ltl import parse, to_string
from ltlrl.ltl.formula import (
    FALSE,
    TRUE,
    And,
    Atom,
    Const,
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

TARGET_S = 1.0
ROOT = Path(__file__).resolve().parent.parent


# -- parameterized families ---------------------------------------------------------------------------------

def _conj(parts: list[str]) -> str:
    return " & ".join(parts)


def f_or_cover(n: int) -> str:
    """``F p1 & G(p1 | ... | pn)``: a tiny automaton over many propositions."""
    return f"F p1 & G({' | '.join(f'p{i}' for i in range(1, n + 1))})"


def and_gf(n: int) -> str:
    return _conj([f"G F p{i}" for i in range(1, n + 1)])


def and_response(pairs: int) -> str:
    """``G(p1 -> F q1) & ...``: ``2 * pairs`` propositions."""
    return _conj([f"G(p{i} -> F q{i})" for i in range(1, pairs + 1)])


def u_chain(n: int) -> str:
    """Right-nested ``p1 U (p2 U (... U pn))``."""
    text = f"p{n}"
    for i in range(n - 1, 0, -1):
        text = f"p{i} U ({text})"
    return text


def reach_avoid(n: int) -> str:
    """Visit three goals, never touch the other ``n - 3`` propositions (hazards, obstacles, collisions)."""
    goals = [f"F g{i}" for i in range(1, 4)]
    hazards = [f"h{i}" for i in range(1, n - 2)]
    return _conj(goals + ([f"G !({' | '.join(hazards)})"] if hazards else []))


def x_chain(n: int) -> str:
    return "X " * n + "a"


def and_f(n: int) -> str:
    return _conj([f"F p{i}" for i in range(1, n + 1)])


# (name, builder, parameter, states before, CPU s before) -- "before": issue #18's measurements of the
# translator with letter-set guards (60 s limit, loaded 2-core machine; None: did not finish).
TARGETS: list[tuple[str, Callable[[int], str], int, int | None, float | None]] = [
    ("F p1 & G(p1 | … | pn), n = 12", f_or_cover, 12, 2, 4.1),
    ("F p1 & G(p1 | … | pn), n = 14", f_or_cover, 14, 2, 53.0),
    ("F p1 & G(p1 | … | pn), n = 16", f_or_cover, 16, None, None),
    ("conjunction of G F pi, n = 12", and_gf, 12, 13, 12.7),
    ("conjunction of G(pi -> F qi), n = 6", and_response, 6, 224, 29.2),
    ("right-nested U chain, length 12", u_chain, 12, 12, 9.2),
    ("reach-avoid, 20 propositions", reach_avoid, 20, 8, 4.0),
    ("X X … X a (400 X)", x_chain, 400, 402, 6.4),
    ("conjunction of F pi, n = 10", and_f, 10, 1024, 50.0),
]

# (name, builder, propositions of parameter n)
SWEEPS: list[tuple[str, Callable[[int], str], Callable[[int], int]]] = [
    ("F p1 & G(p1 | … | pn)", f_or_cover, lambda n: n),
    ("∧ G F pi", and_gf, lambda n: n),
    ("∧ G(pi -> F qi)", and_response, lambda n: 2 * n),
    ("U chain", u_chain, lambda n: n),
    ("reach-avoid", reach_avoid, lambda n: n),
    ("∧ F pi", and_f, lambda n: n),
]


# -- lbt ---------------------------------------------------------------------------------------------------

def to_lbt(f: Formula, names: dict[str, int]) -> str:
    """The formula in LBT's prefix syntax with propositions ``p0, p1, ...`` (iterative)."""
    out: list[str] = []
    stack: list[Formula | str] = [f]
    ops = {And: "&", Or: "|", Implies: "i", Equiv: "e", Xor: "^", Until: "U", Release: "V"}
    while stack:
        g = stack.pop()
        if isinstance(g, str):
            out.append(g)
        elif isinstance(g, Const):
            out.append("t" if g.value else "f")
        elif isinstance(g, Atom):
            out.append(f"p{names.setdefault(g.name, len(names))}")
        elif isinstance(g, Not | Next | Finally | Globally):
            out.append({Not: "!", Next: "X", Finally: "F", Globally: "G"}[type(g)])
            stack.append(g.arg)
        elif isinstance(g, WeakUntil):  # a W b = (a U b) | G a
            stack.append(Or(Until(g.left, g.right), Globally(g.left)))
        elif isinstance(g, StrongRelease):  # a M b = b U (a & b)
            stack.append(Until(g.right, And(g.left, g.right)))
        else:
            out.append(ops[type(g)])
            stack.extend((g.right, g.left))
    return " ".join(out)


def run_lbt(f: Formula, timeout: float) -> tuple[int | None, float | None]:
    """(states of lbt's generalized Büchi automaton, CPU s); (None, None) on timeout / without lbt;
    (None, -1.0) when lbt crashes."""
    exe = shutil.which("lbt")
    if exe is None:
        return None, None
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    try:
        res = subprocess.run([exe], input=to_lbt(f, {}) + "\n", capture_output=True, text=True,
                             timeout=timeout, check=True)
    except subprocess.TimeoutExpired:
        return None, None
    except subprocess.CalledProcessError:
        return None, -1.0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return int(res.stdout.split()[0]), cpu


# -- measurement -------------------------------------------------------------------------------------------

def measure(f: Formula, repeat: int) -> tuple[float, int, int, bool]:
    """Median CPU seconds, states, edges, deterministic.

    The first run is cold; later ones may find printed guards in ltlrl's caches (``--repeat 1``: cold only).
    """
    cpu = []
    aut = None
    for _ in range(repeat):
        c0 = time.process_time()
        aut = translate_builtin(f)
        cpu.append(time.process_time() - c0)
    assert aut is not None
    return statistics.median(cpu), aut.n_states, len(aut.edges), aut.is_deterministic()


def _lbt_time(secs: float | None, timeout: float) -> str:
    if secs is None:
        return f"> {timeout:.0f}"
    return "crashed" if secs < 0 else f"{secs:.2f}"


def _ms(s: float) -> str:
    return f"{s * 1000:.1f}"


def _cell(text: str) -> str:
    return "`" + text.replace("|", "\\|") + "`"


def families_section(repeat: int) -> None:
    print("### Spot's benchmark families (genltl dac, eh, sb, hkrss, p; positive and negated)\n")
    print("Sizes against the `ltl2tgba -B` sizes Spot's own test suite pins (tests/core/ltl2tgba2.test), "
          "320 formulas.\n")
    print("| family | formulas | ltlrl states | Spot states | equal | smaller | larger | median CPU ms | "
          "max CPU ms |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    rows: dict[str, list[tuple[str, Formula, int, int, float]]] = {}
    for label, f, spot in spot_suite():
        fam = label.split("-")[0]
        secs, n, _e, _d = measure(f, repeat)
        rows.setdefault(fam, []).append((label, f, spot, n, secs))
    order = [*FAMILIES, *(f"!{k}" for k in FAMILIES)]
    everything = [r for k in order for r in rows[k]]
    for fam in [*order, "all"]:
        rs = everything if fam == "all" else rows[fam]
        ours, spot = sum(r[3] for r in rs), sum(r[2] for r in rs)
        eq = sum(r[3] == r[2] for r in rs)
        sm = sum(r[3] < r[2] for r in rs)
        lg = sum(r[3] > r[2] for r in rs)
        times = [r[4] for r in rs]
        name = "**all**" if fam == "all" else fam
        med = _ms(statistics.median(times))
        print(f"| {name} | {len(rs)} | {ours} | {spot} | {eq} | {sm} | {lg} | {med} | {_ms(max(times))} |")
    larger = [r for r in everything if r[3] > r[2]]
    if larger:
        print(f"\nStill larger than Spot ({len(larger)}): " + ", ".join(
            f"{r[0]} {r[3]} vs {r[2]}" for r in larger) + ".\n")
    dac = [r[4] for r in rows["dac"]]
    print(f"The 55 Dwyer et al. patterns (dac): median {_ms(statistics.median(dac))} ms, "
          f"max {_ms(max(dac))} ms of CPU time.\n")


def targets_section(repeat: int, lbt_timeout: float) -> bool:
    print("### Targets: formulas whose cost used to grow with 2^(propositions)\n")
    print("\"before\": the letter-set translator as measured in issue #18 (60 s limit, loaded machine; "
          "— did not finish). lbt: Debian's `lbt` (generalized Büchi automaton; its own state count), "
          f"{lbt_timeout:.0f} s limit.\n")
    print("| formula | APs | states before | CPU s before | states | CPU s | lbt states | lbt CPU s |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    ok = True
    for name, build, n, st_before, s_before in TARGETS:
        f = parse(build(n))
        secs, states, _e, _d = measure(f, repeat)
        lbt_states, lbt_s = run_lbt(f, lbt_timeout)
        aps = len({a for a in to_string(f).replace("(", " ").replace(")", " ").split()
                   if a[0].isalpha() and a not in ("U", "F", "G", "X", "R", "W", "M")})
        if secs >= TARGET_S or (st_before is not None and states > st_before):
            ok = False
        shown = name.replace("|", "\\|")
        print(f"| {shown} | {aps} | {st_before if st_before is not None else '—'} | "
              f"{s_before if s_before is not None else '> 60'} | {states} | {secs:.3f} | "
              f"{lbt_states if lbt_states is not None else '—'} | {_lbt_time(lbt_s, lbt_timeout)} |")
    f = parse(and_f(14))
    c0 = time.process_time()
    try:
        translate_builtin(f)
        refused = "translated (not refused!)"
        ok = False
    except AutomatonTooLarge as exc:
        refused = f"refused after {time.process_time() - c0:.2f} CPU s: \"{str(exc).split(';')[0]}\""
    print(f"\nConjunction of F pi, n = 14 (needs 2^14 = 16384 states): {refused} "
          f"(`ltlrl translate` exits 2).\n")
    return ok


def sweeps_section(budget: float, lbt_timeout: float, plot: Path | None) -> None:
    print(f"### Family sweeps up to 20 propositions (CPU s; a curve stops past {budget:.0f} s)\n")
    results: dict[str, dict[str, list[tuple[int, float, int]]]] = {}
    print("| family | n | APs | ltlrl states | ltlrl CPU s | lbt states | lbt CPU s |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, build, props in SWEEPS:
        res: dict[str, list[tuple[int, float, int]]] = {"ltlrl": [], "lbt": []}
        stop_ours = stop_lbt = False
        n = 1 if name != "reach-avoid" else 3
        while props(n) <= 20 and not (stop_ours and stop_lbt):
            f = parse(build(n))
            line = [name.replace("|", "\\|"), str(n), str(props(n))]
            if not stop_ours:
                c0 = time.process_time()
                try:
                    states = translate_builtin(f).n_states
                    secs = time.process_time() - c0
                    res["ltlrl"].append((props(n), secs, states))
                    line += [str(states), f"{secs:.3f}"]
                    stop_ours = secs > budget
                except AutomatonTooLarge:
                    line += ["refused", f"{time.process_time() - c0:.3f}"]
                    stop_ours = True
            else:
                line += ["", ""]
            if not stop_lbt and shutil.which("lbt"):
                lbt_states, lbt_s = run_lbt(f, lbt_timeout)
                if lbt_s is None or lbt_s < 0:
                    line += ["—", _lbt_time(lbt_s, lbt_timeout)]
                    stop_lbt = True
                else:
                    res["lbt"].append((props(n), lbt_s, lbt_states or 0))
                    line += [str(lbt_states), f"{lbt_s:.3f}"]
                    stop_lbt = lbt_s > budget
            else:
                line += ["", ""]
                stop_lbt = True
            print("| " + " | ".join(line) + " |")
            n += 1
        results[name] = res
    if plot is not None:
        _plot(results, plot)
        print(f"\n![time vs propositions](img/{plot.name})\n")


def _plot(results: dict[str, dict[str, list[tuple[int, float, int]]]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharey=True)
    for ax, (name, res) in zip(axes.flat, results.items(), strict=False):
        for tool, style in (("ltlrl", "o-"), ("lbt", "s--")):
            pts = res[tool]
            if pts:
                ax.plot([p[0] for p in pts], [max(p[1], 1e-4) for p in pts], style, label=tool, markersize=4)
        ax.set_yscale("log")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("propositions")
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("CPU seconds")
    axes.flat[0].legend()
    fig.suptitle("LTL → Büchi: translation time vs number of propositions (ltlrl built-in vs lbt)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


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


def random_section(n: int, seed: int, repeat: int) -> None:
    rng = np.random.default_rng(seed)
    rand = [measure(random_formula(rng, ("a", "b", "c", "d"), 5), repeat) for _ in range(n)]
    print(f"### {n} random formulas (4 APs, depth <= 5, seed {seed})\n")
    print("| statistic | median | mean | p90 | max |")
    print("|---|---:|---:|---:|---:|")
    for label, idx, scale in (("CPU time (ms)", 0, 1000.0), ("states", 1, 1.0), ("edges", 2, 1.0)):
        vals = sorted(r[idx] * scale for r in rand)
        p90 = vals[min(len(vals) - 1, int(0.9 * len(vals)))]
        print(f"| {label} | {statistics.median(vals):.1f} | {statistics.mean(vals):.1f} | {p90:.1f} | "
              f"{max(vals):.1f} |")
    print(f"\nDeterministic: {sum(r[3] for r in rand)}/{len(rand)}.\n")


_DWYER_COLD = """
import statistics, sys, time
from ltlrl.automata._builtin import translate_builtin
from ltlrl.ltl import parse
translate_builtin(parse("F a & G(b -> X c)"))
times = []
for text in sys.argv[1:]:
    f = parse(text)
    c0 = time.process_time()
    translate_builtin(f)
    times.append(time.process_time() - c0)
print(statistics.median(times), translate_builtin.__code__.co_filename)
"""


def dwyer_section(rounds: int, against: list[str]) -> None:
    """Cold head-to-head on the 55 dac patterns: per round, one fresh process per version (this checkout and
    each ``--against`` source tree, put first on PYTHONPATH), each translating every pattern once."""
    from ltlrl.automata.patterns import pattern

    texts = [to_string(pattern("dac", n)) for n in range(1, 56)]
    versions = [("this checkout", None), *((path, path) for path in against)]
    results: dict[str, list[float]] = {name: [] for name, _ in versions}
    for _ in range(rounds):
        for name, path in versions:
            env = dict(os.environ)
            if path is not None:
                env["PYTHONPATH"] = path + os.pathsep + env.get("PYTHONPATH", "")
            # ``python -c`` puts the working directory first on sys.path: run in the version's own tree
            res = subprocess.run([sys.executable, "-c", _DWYER_COLD, *texts], capture_output=True, text=True,
                                 env=env, cwd=path or ROOT, timeout=600, check=True)
            value, source = res.stdout.split()[-2:]
            if path is not None and not source.startswith(os.path.abspath(path)):
                raise SystemExit(f"--against {path}: the subprocess imported ltlrl from {source}")
            results[name].append(float(value))
    print(f"### The 55 Dwyer patterns, cold, {rounds} interleaved rounds\n")
    print("| version | median of the rounds' median CPU ms | ratio to this checkout (median per round) |")
    print("|---|---:|---:|")
    mine = results["this checkout"]
    for name, _ in versions:
        ratio = statistics.median(a / b for a, b in zip(results[name], mine, strict=True))
        print(f"| {name} | {statistics.median(results[name]) * 1000:.2f} | {ratio:.2f} |")
    print()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1,
                        help="repeats per formula (median is reported; 1 = cold runs only)")
    parser.add_argument("--seed", type=int, default=2024, help="seed of the random formulas")
    parser.add_argument("--random", type=int, default=100, help="number of random formulas")
    parser.add_argument("--budget", type=float, default=10.0, help="a sweep curve stops past this many s")
    parser.add_argument("--lbt-timeout", type=float, default=60.0, help="lbt's time limit per formula (s)")
    parser.add_argument("--no-plot", action="store_true", help="do not write docs/img/translate_sweeps.png")
    parser.add_argument("--sections", default="families,targets,sweeps,random",
                        help="comma-separated subset of: families, targets, sweeps, random, dwyer")
    parser.add_argument("--rounds", type=int, default=12, help="rounds of the dwyer section")
    parser.add_argument("--against", action="append", default=[],
                        help="dwyer section: a source tree of another version (the folder holding ltlrl/)")
    args = parser.parse_args(argv)
    sections = set(args.sections.split(","))
    print(f"Command: `python bench/translate_bench.py --repeat {args.repeat} --seed {args.seed} "
          f"--random {args.random} --budget {args.budget:g}`; BDD backend "
          f"{os.environ.get('LTLRL_BDD', 'auto')}; load average {os.getloadavg()[0]:.1f}.\n")
    ok = True
    if "families" in sections:
        families_section(args.repeat)
    if "targets" in sections:
        ok = targets_section(args.repeat, args.lbt_timeout)
    if "sweeps" in sections:
        plot = None if args.no_plot else ROOT / "docs" / "img" / "translate_sweeps.png"
        sweeps_section(args.budget, min(args.lbt_timeout, args.budget * 2), plot)
    if "random" in sections:
        random_section(args.random, args.seed, args.repeat)
    if "dwyer" in sections:
        dwyer_section(args.rounds, args.against)
    if not ok:
        print(f"FAIL: a target took >= {TARGET_S:.0f} s of CPU, grew, or the huge formula was not refused")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
