"""``ltlrl verify``: certify a policy by model checking (exit 0 certified, 1 violated, 2 bad input)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from ltlrl.cli._args import bounded_int, output_file, probability
from ltlrl.cli._recheck import RECHECK_HELP
from ltlrl.errors import LtlrlError

__all__ = ["add_parser", "run"]

#: The largest --max-states (induced states are kept in memory: about a kilobyte each at most).
MAX_STATES_FLAG = 1_000_000_000

_EPILOG = """\
examples:
  ltlrl verify runs/reach_avoid_5x5            # the run directory written by 'ltlrl learn'
  ltlrl verify runs/x --json > certificate.json
  ltlrl verify --scenario examples/patrol.toml --policy my_policy.json
  ltlrl verify runs/x -o product.svg --plan-png plan.png
  ltlrl verify runs/x --scenario edited.toml --recheck  # the old plan in a changed world
  ltlrl verify runs/slippery --min-probability 0.85   # with slip: P(task and safe) >= 0.85?
  ltlrl verify runs/slippery --surely            # every path, even with slip

With slip > 0 the induced system is a Markov chain: the verifier prints P(task), P(safe)
(no forbidden proposition ever holds) and P(task and safe), and certifies when P(task and
safe) >= --min-probability (default 1: almost surely, decided by graph analysis alone);
--surely asks for every path instead.

exit codes: 0 certified, 1 violated (a counterexample is printed), 2 bad input,
3 internal inconsistency.
"""


def add_parser(subparsers: Any) -> None:
    """Register the ``verify`` subcommand."""
    p = subparsers.add_parser(
        "verify",
        help="certify a policy by model checking (or print a counterexample)",
        description="Certify a policy by model checking, independently of the learner:\n"
        "  - rebuild the gridworld from the scenario file and translate the task afresh;\n"
        "  - explore every state the policy's decisions can reach (the induced system);\n"
        "  - check the task two ways (an accepting cycle in the product with the automaton of φ,\n"
        "    none in the product with the automaton of ¬φ) and the invariants on every state.\n"
        "Prints 'certified' or the counterexample, step by step.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "run_dir", nargs="?", metavar="RUN_DIR", help="a run directory holding scenario.toml and policy.json"
    )
    p.add_argument(
        "--scenario", metavar="S.toml", help="the scenario file (with --policy, instead of RUN_DIR)"
    )
    p.add_argument("--policy", metavar="P.json", help="the policy file (with --scenario, instead of RUN_DIR)")
    p.add_argument("--json", action="store_true", help="print the certificate as JSON instead of the summary")
    p.add_argument(
        "--certificate", metavar="FILE", type=output_file,
        help="also write the certificate JSON to FILE (atomically)"
    )
    p.add_argument(
        "--backend",
        choices=("auto", "builtin", "spot"),
        default="auto",
        help="LTL-to-Büchi translator for φ and ¬φ (default: auto = Spot if installed)",
    )
    p.add_argument(
        "--invariant",
        action="append",
        default=[],
        metavar="PROP",
        help="another proposition forbidden on every reachable state (repeatable)",
    )
    p.add_argument("--dot", metavar="FILE", type=output_file,
                   help="write the product (system ⊗ automaton of φ) as DOT text")
    p.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        type=output_file,
        help="draw the product with the automaton of φ (of ¬φ for a task violation) to FILE: the run "
        "highlighted, ✗ where it fails; with slip > 0 (unless --surely) the induced Markov chain, edge "
        "probabilities, bottom components coloured (.svg, .png, .pdf or .dot; needs Graphviz for images)",
    )
    p.add_argument(
        "--plan-png",
        metavar="FILE",
        type=output_file,
        help="draw the certified run (or the counterexample, ✗ where it fails) on the grid to FILE "
        "(.png, .svg or .pdf; needs matplotlib)",
    )
    p.add_argument(
        "--max-states",
        type=int,
        default=None,
        metavar="N",
        help="cap on the explored induced states (default 5,000,000)",
    )
    p.add_argument(
        "--optimality",
        action="store_true",
        help="also compute the exact optimum (ltlrl plan) and report the gap: plan cost minus optimal cost",
    )
    p.add_argument("--recheck", action="store_true", help=RECHECK_HELP)
    notion = p.add_mutually_exclusive_group()
    notion.add_argument(
        "--min-probability",
        type=probability,
        default=None,
        metavar="P",
        help="certify when P(task and safe) >= P, P in [0, 1] (default with slip > 0: 1, almost surely)",
    )
    notion.add_argument("--surely", action="store_true",
                        help="certify only when every path satisfies the task (the default for slip 0)")
    notion.add_argument("--almost-surely", action="store_true",
                        help="certify when P(task and safe) = 1, decided by graph analysis alone "
                        "(the default for slip > 0)")
    p.add_argument("--max-automaton-states", type=bounded_int(1, 10_000_000), default=None, metavar="N",
                   help="cap on the limit-deterministic automata behind the probabilities (default 20,000)")
    p.set_defaults(run=run)


def _optimality(scenario: Any, cert: Any) -> dict[str, Any]:
    """The optimality report: the planner's optimum and the certified plan's gap to it (in steps); where
    the product is too large to plan, a proven lower bound and the plan's cost over it instead."""
    from ltlrl.plan import DEFAULT_MAX_PRODUCT_STATES, lower_bound, optimum

    best = optimum(scenario, budget_states=DEFAULT_MAX_PRODUCT_STATES)
    out: dict[str, Any] = {"optimal_cost": None, "gap": None, "reason": best.reason}
    total = sum(cert.plan_cost) if cert.certified and cert.plan_cost is not None else None
    if best.cost is not None:
        opt = {"prefix": best.cost[0], "cycle": best.cost[1]}
        out["optimal_cost"] = opt
        if total is not None:
            out["gap"] = total - (opt["prefix"] + opt["cycle"])
    elif best.status == "too large":
        lb = lower_bound(scenario)
        out["lower_bound"] = {"cost": lb.cost if lb.feasible else None, "method": lb.method}
        ok = total is not None and lb.feasible
        out["cost_over_lower_bound"] = round(total / lb.cost, 4) if ok and total is not None else None
    return out


def run(args: argparse.Namespace) -> int:
    """Run ``ltlrl verify``; returns the exit code."""
    from ltlrl.envs import load_scenario
    from ltlrl.policy import read_policy
    from ltlrl.verify import MAX_INDUCED_STATES, verify_policy, verify_run

    for flag, value, known in (("-o", args.output, (".svg", ".png", ".pdf", ".dot", ".gv")),
                               ("--plan-png", args.plan_png, (".png", ".svg", ".pdf"))):
        if value is not None and Path(value).suffix.lower() not in known:  # before anything is written
            raise LtlrlError(f"{flag} {value}: expected a file ending in {', '.join(known)}")
    max_states = MAX_INDUCED_STATES if args.max_states is None else args.max_states
    from ltlrl.automata.ldba import MAX_LDBA_STATES

    quant = {
        "min_probability": args.min_probability,
        "notion": "surely" if args.surely else "almost-surely" if args.almost_surely else None,
        "max_automaton_states": args.max_automaton_states or MAX_LDBA_STATES,
    }
    if not 1 <= max_states <= MAX_STATES_FLAG:
        raise LtlrlError(f"--max-states must be a positive integer of at most {MAX_STATES_FLAG:,}, "
                         f"got {args.max_states}")
    recheck = None
    if args.recheck:
        from ltlrl.cli._recheck import recheck_from_args

        recheck = recheck_from_args(args.run_dir, args.scenario, args.policy, backend=args.backend,
                                    invariants=args.invariant, max_states=max_states, quant=quant)
        cert = recheck.certificate
        scenario_path = Path(args.scenario)
    elif args.run_dir is not None and (args.scenario or args.policy):
        raise LtlrlError("give either RUN_DIR or --scenario and --policy, not both (to re-check RUN_DIR's "
                         "policy on an edited scenario, add --recheck)")
    elif args.run_dir is None:
        if not (args.scenario and args.policy):
            missing = "--policy" if args.scenario else "--scenario" if args.policy else "RUN_DIR"
            raise LtlrlError(
                f"missing {missing}: give a RUN_DIR (with scenario.toml and policy.json), or "
                f"both --scenario S.toml and --policy P.json"
            )
        scenario = load_scenario(args.scenario)
        policy = read_policy(args.policy)
        scenario_path = Path(args.scenario)
        cert = verify_policy(
            scenario,
            policy,
            backend=args.backend,
            invariants=args.invariant,
            max_states=max_states,
            source=str(args.policy),
            **quant,
        )
    else:
        cert = verify_run(
            args.run_dir, backend=args.backend, invariants=args.invariant, max_states=max_states, **quant
        )
        scenario_path = Path(args.run_dir) / "scenario.toml"

    if args.dot or args.output:
        from ltlrl.render.graphviz import render_dot
        from ltlrl.render.pictures import product_dot

        if cert.deterministic or cert.notion == "surely":
            dot = product_dot(cert)  # the picture the docs show (ltlrl.render.pictures)
        else:  # a Markov chain judged by its probability: the chain, its bottom components coloured
            from ltlrl.verify.dot import chain_to_dot

            dot = chain_to_dot(cert)
        if args.dot:
            from ltlrl._io import atomic_write_text

            atomic_write_text(args.dot, dot)
        if args.output:
            render_dot(dot, args.output)
    if args.plan_png:
        from ltlrl.render.pictures import draw_run

        draw_run(cert, args.plan_png)
    obj = cert.to_json()
    if recheck is not None:
        from ltlrl.cli._recheck import recheck_json

        obj["recheck"] = recheck_json(recheck)
    report = None
    if args.optimality:
        report = _optimality(load_scenario(scenario_path), cert)
        obj["optimality"] = report
    if args.certificate:
        from ltlrl._io import atomic_write_json

        atomic_write_json(args.certificate, obj)
    if args.json:
        json.dump(obj, sys.stdout, indent=2, ensure_ascii=False)
        sys.stdout.write("\n")
    else:
        print(cert.explain() if recheck is None else recheck.explain())
        if report is not None:
            opt = report["optimal_cost"]
            bound = (report.get("lower_bound") or {}).get("cost")
            if opt is None and bound is not None:
                ratio = report["cost_over_lower_bound"]
                print(f"  optimum: not computed ({report['reason']}); lower bound {bound} steps "
                      f"({report['lower_bound']['method']})"
                      + (f": the plan costs {ratio:.2f} x the bound" if ratio is not None else ""))
            elif opt is None:
                print(f"  optimum: none ({report['reason']})")
            else:
                total = opt["prefix"] + opt["cycle"]
                line = f"  optimum: prefix {opt['prefix']} + cycle {opt['cycle']} = {total} steps"
                if report["gap"] is not None:
                    line += f"; gap {report['gap']} step{'s' if report['gap'] != 1 else ''}"
                print(line)
    return cert.exit_code
