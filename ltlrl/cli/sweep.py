"""``ltlrl sweep``: run a sweep file (scenarios × seeds × crossed settings) and write its report."""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

from ltlrl.cli._args import output_dir
from ltlrl.cli.bench import (
    add_executor_arguments,
    check_executor_arguments,
    execute,
    executor_command,
    read_own_json,
    report_of_read_files,
)
from ltlrl.errors import LtlrlError

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> None:
    """Register the ``sweep`` subcommand."""
    p = subparsers.add_parser(
        "sweep",
        help="run a sweep file (scenarios × seeds × [learning] settings) locally or on Ray; write a report",
        description=(
            "Learns every scenario of SWEEP.toml with every combination of its [cross] settings and "
            "every seed, verifies each policy and compares it with the exact optimum; one JSON line per "
            "run goes to DIR/results.jsonl as the runs finish, then DIR/report.md and DIR/img/sweep.png "
            "(certified fraction, cost ÷ optimum and time per setting). The format is in docs/sweeps.md. "
            "Exit 0 when every run ran, 1 when some run failed with an error, 2 on bad input, "
            "130 when interrupted (the finished runs are kept: --resume does the rest)."
        ),
    )
    p.add_argument("sweep", type=Path, metavar="SWEEP.toml", help="the sweep file (docs/sweeps.md)")
    p.add_argument("--out", type=lambda t: Path(output_dir(t)), required=True, metavar="DIR",
                   help="the results directory")
    p.add_argument(
        "--force",
        action="store_true",
        help="start again although DIR/results.jsonl holds results (they are replaced)",
    )
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="print the runs the sweep would make and exit (nothing is run or written)",
    )
    p.add_argument(
        "--report-only",
        action="store_true",
        help="run nothing: regenerate DIR/report.md from DIR/results.jsonl and DIR/meta.json",
    )
    add_executor_arguments(p)
    p.set_defaults(run=run)


def _meta_of(sweep: Any, sweep_file: Path, command: str) -> dict[str, Any]:
    return {
        "name": sweep.name,
        "description": sweep.description,
        "command": command,
        "sweep_file": str(sweep_file),
        "sweep_sha256": sweep.sha256,
        "scenarios": {path: sc.task for path, sc in sweep.scenarios},
        "scenario_sha256": {path: sc.sha256 for path, sc in sweep.scenarios},
        "seeds": list(sweep.seeds),
        "learning": [list(kv) for kv in sweep.learning],
        "cross": [[k, list(v)] for k, v in sweep.cross],
    }


def _write_report(rows: list[dict[str, Any]], meta: dict[str, Any], out: Path) -> tuple[Path, Path | None]:
    from ltlrl._io import atomic_write_text
    from ltlrl.bench.sweep_report import make_sweep_figure, render_sweep_report

    doc = out / "report.md"
    figure = make_sweep_figure(rows, meta, out / "img" / "sweep.png")
    atomic_write_text(doc, render_sweep_report(rows, meta=meta, doc_path=doc, figure=figure))
    return doc, figure


def run(args: argparse.Namespace) -> int:
    """Run the sweep (or regenerate its report) and print where the results went."""
    from ltlrl._io import atomic_write_json, atomic_write_text
    from ltlrl.bench import machine_info, read_rows, versions
    from ltlrl.bench.sweep import load_sweep, setting_label, sweep_runs
    from ltlrl.cli.bench import _load_average, print_summary

    out: Path = args.out if args.out.is_absolute() else Path.cwd() / args.out
    results = out / "results.jsonl"
    if args.report_only:
        if not results.exists() or not (out / "meta.json").exists():
            raise LtlrlError(f"--report-only: {out} holds no sweep results (results.jsonl and meta.json)")
        try:
            old_rows = read_rows(results, partial_last_line=True)
            old_meta = read_own_json(out / "meta.json", dict)
        except (json.JSONDecodeError, OSError) as exc:
            raise LtlrlError(f"--report-only: cannot read the results in {out}: {exc}") from None
        with report_of_read_files(out):
            doc, figure = _write_report(old_rows, old_meta, out)
        return print_summary(old_rows, results, doc, int(figure is not None), out / "img")

    sweep = load_sweep(args.sweep)
    specs = sweep_runs(sweep)
    if args.dry_run:
        print(f"{sweep.name}: {len(specs)} runs = {len(sweep.scenarios)} scenarios × {len(sweep.settings)} "
              f"settings × {len(sweep.seeds)} seeds")
        for path, sc in sweep.scenarios:
            print(f"  scenario {path}: {sc.task}")
        for setting in sweep.settings:
            print(f"  setting  {setting_label(dict(setting))}")
        print(f"  seeds    {', '.join(str(s) for s in sweep.seeds)}")
        if sweep.learning:
            print(f"  every run: {setting_label(dict(sweep.learning))}")
        return 0
    check_executor_arguments(args)
    if results.exists() and results.stat().st_size and not (args.resume or args.force):
        raise LtlrlError(f"{results} already holds results: --resume finishes that sweep, --force starts "
                         "again (replacing them), or pick another --out")
    command = f"ltlrl sweep {args.sweep} --out {args.out} {executor_command(args)}"
    meta: dict[str, Any] = _meta_of(sweep, args.sweep, command)
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    meta |= {"started": started, "finished": False, "n_runs": len(specs), "machine": machine_info(),
             "versions": versions(), "results": os.path.relpath(results, Path.cwd())
             if results.is_relative_to(Path.cwd()) else str(results)}

    def on_ready(info: dict[str, Any]) -> None:
        meta.update(info)
        atomic_write_text(out / "sweep.toml", sweep.text)
        atomic_write_json(out / "meta.json", meta)  # before the runs: an interrupted sweep can be reported

    load0, t0 = _load_average(), time.perf_counter()
    names = {path: Path(path).stem for path, _ in sweep.scenarios}
    crossed = tuple(k for k, _ in sweep.cross)

    def describe(row: dict[str, Any]) -> str:
        label = setting_label(row.get("settings") or {}, crossed)
        return f"{names.get(str(row.get('scenario_file')), row.get('scenario'))} [{label}] s{row.get('seed')}"

    rows, info = execute(args, specs, results, describe, on_ready)
    meta |= info
    meta |= {"wall_s": round(time.perf_counter() - t0, 1), "load": [load0, _load_average()]}
    if info["resumed"]:
        meta["notes"] = [f"resumed: {info['resumed']} of the {len(specs)} runs come from an earlier run"]
    if rows is None:
        atomic_write_json(out / "meta.json", meta)
        return 130
    meta["finished"] = True
    atomic_write_json(out / "meta.json", meta)
    doc, figure = _write_report(rows, meta, out)
    return print_summary(rows, results, doc, int(figure is not None), out / "img")
