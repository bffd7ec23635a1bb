"""Re-check every golden case of the verification suite with every available backend (and Storm if installed).

Usage: ``python verify/run_suite.py [--cases DIR] [--no-storm]``. Prints a markdown table; exit 0 when every
case gives its expected verdict (and counterexample kind, step, reason, plan cost) with every backend, and
every witness / counterexample re-checks without automata; exit 1 otherwise.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ltlrl.automata import available_backends
from ltlrl.envs import load_scenario
from ltlrl.ltl import evaluate
from ltlrl.verify import Certificate, verify_run

HERE = Path(__file__).resolve().parent
CASES = HERE / "cases"


@dataclass(frozen=True)
class Result:
    """One case checked with one backend."""

    case: str
    backend: str
    verdict: str
    expected: str
    problems: tuple[str, ...]
    seconds: float
    storm: float | None = None

    @property
    def ok(self) -> bool:
        return not self.problems


def recheck(cert: Certificate, case_dir: Path) -> list[str]:
    """Automaton-free re-checks of a certificate: witness and counterexample words, grid moves."""
    problems = []
    sc = load_scenario(case_dir / "scenario.toml")
    starts = [a.start for a in sc.agents]
    for name, lasso in (("witness", cert.witness), ("counterexample", cert.counterexample)):
        if lasso is None:
            continue
        steps = lasso.steps
        if [tuple(p) for p in steps[0].positions] != starts:
            problems.append(f"{name} does not start at the agents' start cells")
        seq = list(steps) + ([lasso.cycle[0]] if lasso.cycle else [])
        for s0, s1 in itertools.pairwise(seq):
            for p0, p1 in zip(s0.positions, s1.positions, strict=True):
                if abs(p0[0] - p1[0]) + abs(p0[1] - p1[1]) > 1:
                    problems.append(f"{name}: an agent jumps from {p0} to {p1} at t={s0.t}")
        if [s.t for s in steps] != list(range(len(steps))):
            problems.append(f"{name}: steps are not numbered 0, 1, 2, ...")
        if lasso.cycle:
            prefix, cycle = lasso.word()
            holds = evaluate(sc.formula, prefix, cycle)
            if name == "witness" and not holds:
                problems.append("witness labels do not satisfy the formula (evaluate)")
            if (
                name == "counterexample"
                and cert.counterexample is not None
                and cert.counterexample.kind == "task"
                and holds
            ):
                problems.append("task counterexample labels satisfy the formula (evaluate)")
    return problems


def check_case(case_dir: Path, backend: str, *, storm: bool = False) -> Result:
    """Verify one case with one backend and compare with its expected.json."""
    expected = json.loads((case_dir / "expected.json").read_text(encoding="utf-8"))
    t0 = time.perf_counter()
    cert = verify_run(case_dir, backend=backend, notion=expected.get("notion"),
                      min_probability=expected.get("min_probability"))
    seconds = time.perf_counter() - t0
    problems = []
    if "notion" in expected and cert.notion != expected["notion"]:
        problems.append(f"notion {cert.notion}, expected {expected['notion']}")
    both = None if cert.probability is None else cert.probability["both"]
    if "both" in expected and (both is None or abs(both - expected["both"]) > 1e-9):
        problems.append(f"P(task and safe) = {both}, expected {expected['both']}")
    if cert.verdict != expected["verdict"]:
        problems.append(f"verdict {cert.verdict}, expected {expected['verdict']}")
    cex = cert.counterexample
    if "kind" in expected and (cex is None or cex.kind != expected["kind"]):
        problems.append(f"counterexample kind {cex.kind if cex else None}, expected {expected['kind']}")
    if "at" in expected and (cex is None or cex.at != expected["at"]):
        problems.append(f"counterexample at t={cex.at if cex else None}, expected t={expected['at']}")
    if "reason" in expected and (cex is None or expected["reason"] not in cex.reason):
        problems.append(f"reason {cex.reason if cex else None!r} lacks {expected['reason']!r}")
    if "plan_cost" in expected and (cert.plan_cost is None or list(cert.plan_cost) != expected["plan_cost"]):
        problems.append(f"plan cost {cert.plan_cost}, expected {tuple(expected['plan_cost'])}")
    problems += recheck(cert, case_dir)
    prob = None
    if storm and cert.complete:
        from ltlrl.ltl import parse
        from ltlrl.verify.storm import storm_probability

        prob = storm_probability(cert.induced_system, load_scenario(case_dir / "scenario.toml").formula)
        if cert.negation_empty and abs(prob - 1.0) > 1e-9:
            problems.append(f"Storm: P(φ) = {prob}, but every path satisfies φ")
        if cert.deterministic and not cert.accepts and prob > 1e-9:
            problems.append(f"Storm: P(φ) = {prob}, but the single run violates φ")
        if cert.probability is not None:
            if abs(prob - cert.probability["task"]) > 1e-6:
                problems.append(f"Storm: P(φ) = {prob}, ltlrl: {cert.probability['task']}")
            both_storm = storm_probability(cert.induced_system, parse(cert.probability["formulas"]["both"]))
            if abs(both_storm - cert.probability["both"]) > 1e-6:
                problems.append(f"Storm: P(task and safe) = {both_storm}, ltlrl: {cert.probability['both']}")
    return Result(case_dir.name, backend, cert.verdict, expected["verdict"], tuple(problems), seconds, prob)


def run_suite(cases: Path = CASES, *, storm: bool | None = None) -> list[Result]:
    """Check every case folder under ``cases`` with every available backend."""
    from ltlrl.verify.storm import storm_available

    use_storm = storm_available() if storm is None else storm
    results = []
    for d in sorted(p for p in cases.iterdir() if (p / "expected.json").is_file()):
        for b in available_backends():
            results.append(check_case(d, b, storm=use_storm))
    return results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=Path, default=CASES)
    parser.add_argument("--no-storm", action="store_true", help="skip the Storm cross-check")
    args = parser.parse_args(argv)
    results = run_suite(args.cases, storm=False if args.no_storm else None)
    print("| case | backend | verdict | expected | Storm P(φ) | ms | ok |")
    print("|---|---|---|---|---|---|---|")
    for r in results:
        storm = "-" if r.storm is None else f"{r.storm:.4g}"
        mark = "yes" if r.ok else "NO: " + "; ".join(r.problems)
        print(
            f"| {r.case} | {r.backend} | {r.verdict} | {r.expected} | {storm} | "
            f"{r.seconds * 1000:.1f} | {mark} |"
        )
    bad = [r for r in results if not r.ok]
    print(
        f"\n{len(results) - len(bad)}/{len(results)} checks passed "
        f"(backends: {', '.join(available_backends())}); command: python verify/run_suite.py"
    )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
