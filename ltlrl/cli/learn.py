"""``ltlrl learn SCENARIO.toml --out RUN_DIR``: learn a plan with LCgMQL and write a run directory."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any, TextIO

from ltlrl import _interrupts
from ltlrl.cli._args import bounded_int, default_max_memory, memory_size, probability
from ltlrl.config import HEURISTICS, MAX_STEPS, OBJECTIVES, SHAPINGS

__all__ = ["ProgressBar", "add_parser", "run"]

EXIT_INTERRUPTED = 130


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer seed, got {text[:40]!r}") from None
    if not 0 <= value < 2**64:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer seed below 2**64, "
                                         f"got {text[:40]!r}")
    return value


def add_parser(subparsers: Any) -> None:
    """Register the ``learn`` subcommand."""
    p = subparsers.add_parser(
        "learn",
        help="learn a plan for the scenario's LTL task (LCgMQL) and write a run directory",
        description=("Q-learning over the product of the joint gridworld and the task's Büchi automaton, "
                     "with joint options, replay and shaping. By default (slip 0) it learns the plan cost "
                     "from an optimistic lower bound and stops when the checked plan's cost equals the "
                     "learned bound (proven optimal), when no better plan was found for a while, or when "
                     "the budget runs out; it returns the best checked plan. With slip > 0 it maximises "
                     "the probability that the task holds and no forbidden proposition ever does (a "
                     "model-based learner on the product with a limit-deterministic automaton) and checks "
                     "the learned policy's exact probability on the true model. "
                     "Writes RUN_DIR/{scenario.toml, policy.json, run.json, curve.png, plan.png}. Exit 0 "
                     "with a checked plan, 1 when the budget ran out without one, 2 on bad input, 130 when "
                     "interrupted (Ctrl-C stops learning and still saves the current policy; pictures "
                     "and the optimal cost are then skipped). Next: 'ltlrl verify RUN_DIR'."),
    )
    p.add_argument("scenario", metavar="SCENARIO.toml", help="the scenario file")
    p.add_argument("--out", required=True, metavar="RUN_DIR", help="the run directory to create")
    p.add_argument("--seed", type=_seed, default=0, metavar="S", help="random seed (default: 0)")
    p.add_argument("--steps", type=bounded_int(1, MAX_STEPS), default=None, metavar="N",
                   help="run exactly N environment steps (the paper's fixed protocol; no early stop)")
    p.add_argument("--max-steps", type=bounded_int(1, MAX_STEPS), default=None, metavar="N",
                   help="budget of environment steps when stopping early (default: the scenario's "
                        "[learning] max_steps)")
    p.add_argument("--objective", choices=OBJECTIVES, default=None,
                   help="what is learned: the plan cost (cost, needs slip 0), the probability of the task "
                        "(probability), the paper's discounted return (discounted), or auto (default: the "
                        "scenario's, else auto = cost when slip is 0, probability otherwise)")
    p.add_argument("--min-probability", type=probability, default=None, metavar="P",
                   help="probability objective: the check passes (exit 0) only when the learned policy's "
                        "exact probability is at least P in [0, 1] (default: when it is positive)")
    p.add_argument("--heuristic", choices=HEURISTICS, default=None,
                   help="the cost objective's optimistic start (default: the scenario's, else distance)")
    p.add_argument("--shaping", choices=SHAPINGS, default=None,
                   help="reward shaping of the discounted objective (default: the scenario's, else "
                        "potential)")
    p.add_argument("--no-options", dest="use_options", action="store_false", default=None,
                   help="primitive actions only")
    p.add_argument("--force", action="store_true", help="replace a non-empty RUN_DIR")
    p.add_argument("--no-plots", dest="plots", action="store_false",
                   help="skip curve.png and plan.png (faster; the run dir is complete without them)")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    p.add_argument("--max-memory", type=memory_size, default=None, metavar="SIZE",
                   help="refuse scenarios whose tables would need more memory than SIZE, e.g. 8G (default: "
                        "LTLRL_MAX_MEMORY, else half of the physical memory)")
    p.set_defaults(run=run)


class ProgressBar:
    """A one-line progress bar on a terminal stream (``\\r`` updates), fed by ``learn``'s callback."""

    def __init__(self, stream: TextIO, *, width: int = 24) -> None:
        self.stream = stream
        self.width = width
        self.shown = False

    def __call__(self, p: Any) -> None:
        frac = min(1.0, p.step / p.budget) if p.budget else 0.0
        fill = round(frac * self.width)
        rate = p.step / p.elapsed if p.elapsed > 0 else 0.0
        eta = (p.budget - p.step) / rate if rate > 0 else 0.0
        mark = "  plan ok" if p.certified else ""
        if getattr(p, "best_cost", None) is not None:
            mark += f"  cost {p.best_cost}"
            if getattr(p, "lower_bound", None) is not None:
                mark += f" >= {p.lower_bound}"
        line = (f"\r[{'#' * fill}{'.' * (self.width - fill)}] {p.step:,}/{p.budget:,} steps "
                f"{rate:,.0f}/s  ep {p.episodes:,}  progress {p.best_level}/{p.max_level}  "
                f"ETA {eta:,.0f}s{mark}  ")
        self.stream.write(line)
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        """End the line."""
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False


def run(args: argparse.Namespace) -> int:
    """Run ``ltlrl learn``."""
    from ltlrl.envs import load_scenario
    from ltlrl.errors import LtlrlError
    from ltlrl.learning import learn
    from ltlrl.runs import check_run_dir, write_run

    scenario = load_scenario(args.scenario)
    out = Path(args.out)
    check_run_dir(out, force=args.force)
    changes: dict[str, Any] = {}
    if args.steps is not None:
        changes["fixed_steps"] = args.steps
    if args.max_steps is not None:
        changes["max_steps"] = args.max_steps
    if args.shaping is not None:
        changes["shaping"] = args.shaping
    for name in ("objective", "heuristic"):
        if getattr(args, name) is not None:
            changes[name] = getattr(args, name)
    if args.use_options is not None:
        changes["use_options"] = args.use_options
    if args.min_probability is not None:
        changes["min_probability"] = args.min_probability
    try:
        config = scenario.learning.replace(**changes)
    except ValueError as exc:
        raise LtlrlError(f"invalid learning settings: {exc}") from None
    _check_cost(scenario, config, args)
    bar = ProgressBar(sys.stderr) if (not args.quiet and sys.stderr.isatty()) else None
    t0 = time.perf_counter()
    result = None
    try:
        try:
            result = learn(scenario, config=config, seed=args.seed, callback=bar)
        finally:
            if bar is not None:
                bar.close()
    except KeyboardInterrupt:
        if result is None:  # interrupted before the learner had a policy: nothing to save
            raise
        # else: Ctrl-C just after learning ended; write_run sees it and skips the optional parts
    run_dir = write_run(out, scenario, result, force=args.force, plots=args.plots)
    interrupted = result.interrupted or _interrupts.count() > 0
    if not args.quiet:
        _summary(scenario, result, run_dir, time.perf_counter() - t0, interrupted=interrupted)
    if interrupted:
        print(f"ltlrl learn: {_interrupts.what()}; the policy learned so far is saved in {run_dir}",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0 if result.certified else 1


#: Bytes the learner allocates per joint option before it has seen any state: its first Q rows and masks
#: (1024 + 256 rows of float64); and per replay slot (an int64 record of 3 fields and two float64s).
_BYTES_PER_JOINT_OPTION = (1024 + 256) * 8
_BYTES_PER_REPLAY_SLOT = 3 * 8 + 2 * 8


def _check_cost(scenario: Any, config: Any, args: argparse.Namespace) -> None:
    """Say what the scenario will cost, and refuse it up front when that exceeds ``--max-memory``."""
    from ltlrl.envs import scenario_cost
    from ltlrl.errors import LtlrlError

    cost = scenario_cost(scenario, use_options=config.use_options)
    need = (cost.table_bytes + cost.joint_options * _BYTES_PER_JOINT_OPTION
            + config.replay_size * _BYTES_PER_REPLAY_SLOT)
    limit = args.max_memory if args.max_memory is not None else default_max_memory()
    if need > limit:
        raise LtlrlError(f"{scenario.name}: {cost}; learning would need about {need / 2**30:.1f} GiB, more "
                         f"than --max-memory {limit / 2**30:.1f} GiB (see the limits in docs/reference.md)")
    if not args.quiet and need > 256 * 2**20:
        print(f"ltlrl learn: {scenario.name}: {cost}; learning needs about {need / 2**30:.1f} GiB",
              file=sys.stderr)


def _summary(scenario: Any, result: Any, run_dir: Path, seconds: float, *, interrupted: bool = False) -> None:
    import json

    st = result.stats
    status = ("interrupted" if interrupted else
              "plan passes the learner's check" if result.certified else
              "the learned policy does not pass the learner's check" if result.probability is not None else
              "no checked plan within the budget")
    print(f"{scenario.name}: {status}")
    print(f"  {st.env_steps:,} env steps, {st.updates:,} replayed updates, {st.episodes:,} episodes, "
          f"{st.wall_seconds:.2f} s ({st.steps_per_second:,.0f} steps/s)")
    if result.first_certified_step is not None:
        print(f"  first checked plan after {result.first_certified_step:,} steps")
    if result.plan_cost is not None:
        pre, cyc = result.plan_cost
        print(f"  plan cost: prefix {pre} + cycle {cyc} = {pre + cyc} steps")
        if result.lower_bound is not None:
            if result.proven_optimal:
                print(f"  learned lower bound: {result.lower_bound} = the plan's cost: proven optimal")
            else:
                gap = (pre + cyc) / result.lower_bound - 1 if result.lower_bound > 0 else float("inf")
                print(f"  learned lower bound: {result.lower_bound} (the plan is at most {gap:.0%} above the "
                      f"optimum)")
    if result.probability is not None:
        info = result.slip_info
        print(f"  probability of the task (exact, true model): {result.probability:.6g}; the learner's "
              f"estimated model says {info.get('model_probability', 0.0):.6g}")
    if result.stop_reason:
        print(f"  stopped: {result.stop_reason}")
    try:
        info = json.loads((run_dir / "run.json").read_text())
    except (OSError, ValueError):
        info = {}
    opt = info.get("optimal_cost")
    why = info.get("optimum") or {}
    if result.probability is not None and info.get("optimal_probability") is not None:
        pmax = info["optimal_probability"]
        print(f"  maximal probability (exact planner): Pmax = {pmax:.6g}; learned / Pmax = "
              f"{result.probability / pmax:.4f}" if pmax > 0 else "  maximal probability (exact planner): "
              "Pmax = 0: no policy satisfies the task with positive probability")
        threshold = result.config.min_probability
        if threshold is not None and pmax < threshold:
            print(f"  infeasible: --min-probability {threshold:g} is above Pmax = {pmax:.6g}: no policy "
                  f"reaches it")
    if opt is not None:
        print(f"  optimal cost (exact planner): prefix {opt['prefix']} + cycle {opt['cycle']} = "
              f"{opt['prefix'] + opt['cycle']} steps")
    elif why.get("status") in ("too large", "out of time", "error"):
        lb = info.get("lower_bound") or {}
        ratio = info.get("cost_over_lower_bound")
        bound = (f"; lower bound {lb['cost']} steps ({lb['method']})" if lb.get("cost") else "") + (
            f", plan cost / bound = {ratio:.2f}" if ratio is not None else "")
        print(f"  optimum not computed: {why.get('reason', '')}{bound}")
    if not result.certified and result.reason:
        print(f"  check: {result.reason}")
    print(f"  run directory: {run_dir}")
    if result.probability is not None and result.certified:
        import math

        exact = result.slip_info.get("exact", False)
        p = result.probability if exact else result.probability - 1e-9
        shown = math.floor(p * 1e6) / 1e6 if p < 1.0 else 1.0
        threshold = result.config.min_probability
        print(f"  next: ltlrl verify {run_dir} --min-probability "
              f"{threshold if threshold is not None else shown:g}")
    else:
        print(f"  next: ltlrl verify {run_dir}")
