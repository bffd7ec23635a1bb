"""``ltlrl show``: write a self-contained HTML page that steps through a run (open it in any browser)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ltlrl.cli._args import output_file, probability
from ltlrl.cli._recheck import RECHECK_HELP
from ltlrl.errors import LtlrlError, PlanTooLarge

__all__ = ["add_parser", "run"]

_EPILOG = """\
what it shows:
  RUN_DIR                  the run of a learned or planned policy (ltlrl learn, ltlrl plan --out),
                           checked by the verifier: the certified run, or the counterexample (✗)
  SCENARIO.toml            the exact planner's optimal plan for the scenario
  --scenario S --policy P  a policy file checked on a scenario file (as ltlrl verify)
  --formula F              ltlrl explain's accepted and rejected words on the automaton of F
  RUN_DIR --scenario E --recheck
                           RUN_DIR's policy on an edited scenario (as ltlrl verify --recheck)

examples:
  ltlrl show runs/reach_avoid_5x5 -o runs/run.html
  ltlrl show verify/cases/tiny_enters_obstacle -o runs/counterexample.html
  ltlrl show examples/warehouse.toml -o runs/warehouse_optimal.html
  ltlrl show --formula 'a U b' -o runs/a_U_b.html
  ltlrl show runs/x --scenario edited.toml --recheck -o runs/what_if.html
  ltlrl show runs/slippery --min-probability 0.9 -o runs/slippery.html   # with slip, as in verify

The page is one file: no server, no network (it works offline in a classroom). Keys: ← → step,
space play/pause, Home/End first/last. Exit 0 when the page is written (whatever the verdict;
ltlrl verify's exit code says certified or violated), 2 on bad input.
"""


def add_parser(subparsers: Any) -> None:
    """Register the ``show`` subcommand."""
    p = subparsers.add_parser(
        "show",
        help="write an HTML page that steps through a run in the browser (robots, automaton, ✗)",
        description="Write one self-contained HTML page that steps through a run:\n"
        "  - the grid with the robots at step t;\n"
        "  - the automaton of the task, its current state highlighted, the letter just read;\n"
        "  - the progress level, the invariants, and the ✗ step of a failing run.\n"
        "Play/pause, next/previous, a slider and the arrow keys; large type and colour-blind-safe\n"
        "colours for a projector. Needs Graphviz's dot and matplotlib (pip install 'ltlrl[plot]').",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("source", nargs="?", metavar="RUN_DIR|SCENARIO.toml",
                   help="a run directory (scenario.toml and policy.json), or a scenario file to plan")
    p.add_argument("-o", "--output", metavar="FILE.html", required=True, type=output_file,
                   help="the page to write")
    p.add_argument("--scenario", metavar="S.toml", help="the scenario file (with --policy)")
    p.add_argument("--policy", metavar="P.json", help="the policy file (with --scenario)")
    p.add_argument("--formula", metavar="F", help="step through ltlrl explain's example words of F")
    p.add_argument("--backend", choices=("auto", "builtin", "spot"), default="auto",
                   help="LTL-to-Büchi translator (default: auto = Spot if installed)")
    p.add_argument("--invariant", action="append", default=[], metavar="PROP",
                   help="another proposition forbidden on every reachable state (repeatable, as in verify)")
    p.add_argument("--recheck", action="store_true", help=RECHECK_HELP)
    notion = p.add_mutually_exclusive_group()
    notion.add_argument("--min-probability", type=probability, default=None, metavar="P",
                        help="with slip: show the run as certified when P(task and safe) >= P (as in verify)")
    notion.add_argument("--surely", action="store_true",
                        help="certified only when every path satisfies the task (as in verify)")
    notion.add_argument("--almost-surely", action="store_true",
                        help="with slip: certified when P(task and safe) = 1 (the default, as in verify)")
    p.add_argument("--title", help="the page's title (default: the scenario and what is shown)")
    p.set_defaults(run=run)


def _certificate(args: argparse.Namespace) -> Any:
    """The certificate whose run the page shows, from whichever source was given."""
    from ltlrl.envs import load_scenario
    from ltlrl.policy import read_policy
    from ltlrl.verify import MAX_INDUCED_STATES, verify_policy, verify_run

    quant = {"min_probability": args.min_probability,
             "notion": "surely" if args.surely else "almost-surely" if args.almost_surely else None}
    if args.recheck:
        from ltlrl.cli._recheck import recheck_from_args

        return recheck_from_args(args.source, args.scenario, args.policy, backend=args.backend,
                                 invariants=args.invariant, max_states=MAX_INDUCED_STATES).certificate
    if args.scenario or args.policy:
        if args.source is not None:
            raise LtlrlError("give either RUN_DIR|SCENARIO.toml or --scenario and --policy, not both")
        if not (args.scenario and args.policy):
            missing = "--policy" if args.scenario else "--scenario"
            raise LtlrlError(f"missing {missing}: --scenario S.toml and --policy P.json go together")
        return verify_policy(load_scenario(args.scenario), read_policy(args.policy), backend=args.backend,
                             invariants=args.invariant, source=str(args.policy), **quant)
    if args.source is None:
        raise LtlrlError("missing what to show: give a RUN_DIR, a SCENARIO.toml, --scenario and --policy, "
                         "or --formula F")
    source = Path(args.source)
    if source.suffix == ".toml" and not source.is_dir():  # also a missing file, a FIFO, a symlink loop:
        # the scenario reader says which
        from ltlrl.plan import plan

        scenario = load_scenario(source)
        try:
            best = plan(scenario, backend=args.backend)
        except PlanTooLarge as exc:
            raise PlanTooLarge(f"{source}: showing a scenario plans it exactly, and {exc}; learn a plan "
                               f"instead (ltlrl learn {source} --out RUN_DIR) and show RUN_DIR") from None
        if not best.feasible:
            raise LtlrlError(f"{source}: nothing to show: the task is infeasible ({best.reason})")
        return verify_policy(scenario, best.policy(), backend=args.backend, invariants=args.invariant,
                             source=f"the optimal plan of {source}", **quant)
    return verify_run(source, backend=args.backend, invariants=args.invariant, **quant)


def run(args: argparse.Namespace) -> int:
    """Run ``ltlrl show``; returns the exit code."""
    from ltlrl.render.page import certificate_page, formula_page, write_page

    out = Path(args.output)
    if out.suffix.lower() not in (".html", ".htm"):
        raise LtlrlError(f"-o {args.output}: expected a file ending in .html")
    if args.formula is not None:
        if args.source or args.scenario or args.policy:
            raise LtlrlError("--formula shows a formula's example words: give it alone (no run or scenario)")
        page = formula_page(args.formula, backend=args.backend)
        what = f"the accepted and the rejected word of {args.formula}"
    else:
        cert = _certificate(args)
        page = certificate_page(cert, title=args.title)
        lasso = cert.witness if cert.certified else cert.counterexample
        n = len(lasso.steps) if lasso is not None else 0
        steps = f"{n} step{'s' if n != 1 else ''}"
        what = (f"the certified run of {cert.scenario_name} ({steps})" if cert.certified else
                f"the counterexample of {cert.scenario_name} ({steps}): {cert.counterexample.reason}")
    out.parent.mkdir(parents=True, exist_ok=True)
    write_page(page, out)
    print(f"wrote {out}: {what}")
    print(f"  open it in a browser: {out.resolve().as_uri()}")
    return 0
