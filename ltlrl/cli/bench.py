"""``ltlrl bench``: run the benchmarks in parallel and regenerate docs/benchmarks.md and its figures."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from ltlrl.bench.experiments import RunSpec

from ltlrl.cli._args import bounded_int, output_dir, output_file
from ltlrl.errors import LtlrlError

__all__ = [
    "EXECUTORS",
    "EXPERIMENTS",
    "ProgressBar",
    "add_executor_arguments",
    "add_parser",
    "check_executor_arguments",
    "execute",
    "executor_command",
    "find_root",
    "print_summary",
    "run",
]

Row = dict[str, Any]

#: ``--executor`` choices: ltlrl.bench.harness.EXECUTORS (not imported: it would slow every command's start).
EXECUTORS = ("local", "ray")

#: The experiments ``--experiments`` may name.
EXPERIMENTS = ("paper", "shaping", "scale", "peer")

_MARKER = Path("examples") / "reach_avoid_3x3.toml"


def _experiments(text: str) -> frozenset[str]:
    from ltlrl.errors import did_you_mean

    names = [t.strip() for t in text.split(",") if t.strip()]
    for n in names:
        if n not in EXPERIMENTS:
            raise argparse.ArgumentTypeError(
                f"unknown experiment {n!r}{did_you_mean(n, EXPERIMENTS)}; "
                f"expected a comma-separated list of {', '.join(EXPERIMENTS)}"
            )
    if not names:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of {', '.join(EXPERIMENTS)}")
    return frozenset(names)


def add_parser(subparsers: Any) -> None:
    """Register the ``bench`` subcommand."""
    p = subparsers.add_parser(
        "bench",
        help="run the benchmarks (paper's Table 2.1, shaping, scale, LCRL peer) and write the report",
        description=(
            "Runs independent learning/planning runs in parallel worker processes (or as Ray tasks: "
            "--executor ray), writes one JSON line per run to OUT/results.jsonl as they finish and "
            "regenerates the report (docs/benchmarks.md and docs/img/bench_*.png; with --quick "
            "OUT/benchmarks.md). Must run inside the ltlrl repository (it reads examples/ and bench/). "
            "Exit 0 when every run ran, 1 when some run failed with an error, 2 on bad input, 130 when "
            "interrupted (the finished runs are kept: --resume does the rest)."
        ),
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="the smoke set: small grids, 1 seed, shorter budgets, no component scripts (< 2 min)",
    )
    p.add_argument(
        "--seeds", type=bounded_int(1, 1000), default=5, metavar="N", help="seeds per setting (default 5)"
    )
    p.add_argument(
        "--out",
        type=lambda t: Path(output_dir(t)),
        default=Path("bench-results"),
        metavar="DIR",
        help="raw results directory (default bench-results/)",
    )
    p.add_argument(
        "--doc",
        type=lambda t: Path(output_file(t)),
        default=None,
        metavar="FILE.md",
        help="the report to write (default docs/benchmarks.md; with --quick DIR/benchmarks.md); "
        "figures go to its folder's img/",
    )
    p.add_argument(
        "--experiments",
        type=_experiments,
        default=frozenset(EXPERIMENTS),
        metavar="LIST",
        help=f"comma-separated subset of {','.join(EXPERIMENTS)} (default: all)",
    )
    p.add_argument(
        "--lcrl-python",
        default=None,
        metavar="PATH",
        help="Python of a virtual environment with LCRL installed (or set LTLRL_LCRL_PYTHON); "
        "without it the peer is skipped",
    )
    p.add_argument(
        "--no-components",
        action="store_true",
        help="do not run the component scripts (bench/*_bench.py, bench/gamma_effect.py)",
    )
    p.add_argument(
        "--report-only",
        action="store_true",
        help="do not run anything: regenerate the report from DIR/results.jsonl",
    )
    p.add_argument(
        "--root",
        type=Path,
        default=None,
        metavar="DIR",
        help="the ltlrl repository (default: found from the current directory)",
    )
    add_executor_arguments(p)
    p.set_defaults(run=run)


def add_executor_arguments(p: argparse.ArgumentParser) -> None:
    """The options of where the runs run and of resuming (shared by ``bench`` and ``sweep``)."""
    g = p.add_argument_group("where the runs run (docs/sweeps.md)")
    g.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="local",
        help="local: worker processes on this machine (default); ray: one Ray task per run, on a local "
        "Ray instance or a cluster (pip install 'ltlrl[ray]')",
    )
    g.add_argument(
        "--ray-address",
        default=None,
        metavar="ADDR",
        help="with --executor ray: the cluster to join, 'auto' (the one 'ray start' runs on this machine) "
        "or HOST:PORT (default: $RAY_ADDRESS, else start a local Ray instance)",
    )
    g.add_argument(
        "--jobs",
        type=bounded_int(1, 4096),
        default=None,
        metavar="N",
        help="local: worker processes (default 2; 1 runs everything in this process); "
        "ray: at most N runs at once (default: every CPU of the cluster)",
    )
    g.add_argument(
        "--resume",
        action="store_true",
        help="skip the runs whose rows are already in DIR/results.jsonl (after an interrupted run)",
    )
    g.add_argument(
        "--retry-failed",
        action="store_true",
        help="with --resume: run again the runs whose row says error (a worker that died, ...)",
    )


def find_root(explicit: Path | None) -> Path:
    """The repository root: ``explicit``, else the current directory or a parent holding examples/."""
    if explicit is not None:
        if not (explicit / _MARKER).exists():
            raise LtlrlError(f"--root {explicit}: not an ltlrl repository (expected {_MARKER} in it)")
        return explicit.resolve()
    here = Path.cwd().resolve()
    for d in (here, *here.parents):
        if (d / _MARKER).exists():
            return d
    pkg_root = Path(__file__).resolve().parents[2]
    if (pkg_root / _MARKER).exists():
        return pkg_root
    raise LtlrlError(
        f"run 'ltlrl bench' inside the ltlrl repository (no {_MARKER} found in {here} or its "
        f"parents), or pass --root DIR"
    )


class ProgressBar:
    """A small one-line progress bar on a terminal stream (silent when the stream is not a TTY)."""

    def __init__(self, total: int, stream: TextIO | None = None, width: int = 28) -> None:
        self.total = max(total, 1)
        self.stream = stream if stream is not None else sys.stderr  # today's stderr, not import time's
        self.width = width
        self.t0 = time.perf_counter()
        try:
            self.active = bool(getattr(self.stream, "isatty", lambda: False)())
        except (ValueError, OSError):  # a closed or broken stream: no bar
            self.active = False

    def update(self, done: int, text: str = "") -> None:
        """Redraw with ``done`` runs finished."""
        if not self.active:
            return
        frac = done / self.total
        fill = round(frac * self.width)
        elapsed = time.perf_counter() - self.t0
        eta = elapsed / done * (self.total - done) if done else 0.0
        line = (
            f"\r[{'#' * fill}{'.' * (self.width - fill)}] {done}/{self.total} "
            f"{_clock(elapsed)} elapsed, ~{_clock(eta)} left  {text}"
        )
        self.stream.write(line[:150].ljust(150))
        self.stream.flush()

    def close(self) -> None:
        """End the line."""
        if self.active:
            self.stream.write("\n")
            self.stream.flush()


def _load_average() -> float:
    try:
        return round(os.getloadavg()[0], 2)
    except OSError:  # pragma: no cover - not on Linux/macOS
        return float("nan")


def _clock(s: float) -> str:
    m, sec = divmod(int(s), 60)
    return f"{m:02d}:{sec:02d}"


def _command(args: argparse.Namespace, lcrl: str | None) -> str:
    parts = ["ltlrl bench"]
    if args.quick:
        parts.append("--quick")
    else:
        parts.append(f"--seeds {args.seeds}")
    parts.append(f"--out {args.out}")
    if args.doc is not None:
        parts.append(f"--doc {args.doc}")
    if set(args.experiments) != set(EXPERIMENTS):
        parts.append("--experiments " + ",".join(e for e in EXPERIMENTS if e in args.experiments))
    if lcrl:
        parts.append(f"--lcrl-python {lcrl}")
    if args.no_components:
        parts.append("--no-components")
    return " ".join([*parts, executor_command(args)])


def executor_command(args: argparse.Namespace) -> str:
    """The executor options as they would be typed again (``--jobs 2``, ``--executor ray ...``).

    Examples
    --------
    >>> ns = argparse.Namespace(executor="ray", ray_address="auto", jobs=None)
    >>> executor_command(ns), executor_command(argparse.Namespace(executor="local", jobs=None))
    ('--executor ray --ray-address auto', '--jobs 2')
    """
    if args.executor == "ray":
        parts = ["--executor ray"]
        if args.ray_address:
            parts.append(f"--ray-address {args.ray_address}")
        if args.jobs:
            parts.append(f"--jobs {args.jobs}")
        return " ".join(parts)
    return f"--jobs {args.jobs or 2}"


def check_executor_arguments(args: argparse.Namespace) -> None:
    """Bad combinations of the executor options, and Ray missing for ``--executor ray``: LtlrlError."""
    if args.ray_address and args.executor != "ray":
        raise LtlrlError(f"--ray-address {args.ray_address} needs --executor ray")
    if args.retry_failed and not args.resume:
        raise LtlrlError("--retry-failed goes with --resume (it runs the failed rows of results.jsonl again)")
    if args.executor == "ray":
        from ltlrl.bench.ray_executor import import_ray

        import_ray()


@contextlib.contextmanager
def report_of_read_files(out: Path, *, active: bool = True) -> Iterator[None]:
    """``--report-only`` renders files read back from ``out``: a value of the wrong shape in them (an
    edited meta.json or results.jsonl) is bad input (exit 2), not an internal error."""
    try:
        yield
    except (TypeError, ValueError, KeyError, AttributeError, IndexError) as exc:
        if not active or isinstance(exc, LtlrlError):
            raise
        raise LtlrlError(f"--report-only: the results in {out} do not have the shape ltlrl writes "
                         f"({exc} [{type(exc).__name__}]); were meta.json or results.jsonl edited? (if not, "
                         "please report this)") from None


def read_own_json(path: Path, kind: type) -> Any:
    """A JSON file ltlrl wrote (meta.json, components.json), read strictly and checked to be ``kind``."""
    from ltlrl._io import read_json

    def error(message: str, line: int | None = None, column: int | None = None) -> LtlrlError:
        return LtlrlError(f"--report-only: {path}{'' if line is None else f':{line}:{column}'}: {message}")

    obj = read_json(path, what=f"the {path.name} written by ltlrl", max_bytes=256 * 2**20, error=error)
    if not isinstance(obj, kind):
        raise error(f"expected a JSON {'object' if kind is dict else 'array'}, got {type(obj).__name__}")
    if isinstance(obj, list) and not all(isinstance(x, dict) for x in obj):
        raise error("expected a JSON array of objects")
    return obj


@contextlib.contextmanager
def exclusive_writer(folder: Path) -> Iterator[None]:
    """One ``ltlrl bench``/``sweep`` at a time writes into ``folder``: a lock file next to it
    (``.NAME.ltlrl-lock``, created exclusively, holding the process id; a stale one, whose process is gone,
    is taken over). Two sweeps into one ``--out`` interleaved their rows and both exited 0."""
    from ltlrl._io import _pid_alive, ensure_dir, output_errors

    folder = folder.absolute()
    ensure_dir(folder.parent)
    lock = folder.parent / f".{folder.name}.ltlrl-lock"
    for _ in range(3):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                pid = int(lock.read_text().strip() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid and _pid_alive(pid) and pid != os.getpid():
                raise LtlrlError(f"--out {folder}: another ltlrl process (pid {pid}) is writing into it; "
                                 "wait for it to finish, or pick another --out") from None
            with contextlib.suppress(OSError):
                os.unlink(lock)  # stale: its process is gone
            continue
        try:
            with output_errors(lock), os.fdopen(fd, "w") as fh:
                fh.write(f"{os.getpid()}\n")
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(lock)
            raise
        break
    else:  # pragma: no cover - three processes racing for a stale lock
        raise LtlrlError(f"--out {folder}: cannot take the lock {lock}")
    existed = folder.exists()
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock)
        with contextlib.suppress(OSError):  # a folder this run created and left empty (a full disk)
            if not existed and folder.is_dir() and not any(folder.iterdir()):
                folder.rmdir()


def execute(
    args: argparse.Namespace,
    specs: Sequence[RunSpec],
    results: Path,
    describe: Callable[[Row], str],
    on_ready: Callable[[dict[str, Any]], None] | None = None,
) -> tuple[list[Row] | None, dict[str, Any]]:
    """Run ``specs`` into ``results`` (one writer at a time: :func:`exclusive_writer`)."""
    with exclusive_writer(results.parent):
        return _execute(args, specs, results, describe, on_ready)


def _execute(
    args: argparse.Namespace,
    specs: Sequence[RunSpec],
    results: Path,
    describe: Callable[[Row], str],
    on_ready: Callable[[dict[str, Any]], None] | None = None,
) -> tuple[list[Row] | None, dict[str, Any]]:
    """Run ``specs`` into ``results`` (streamed, resumable) with the progress bar.

    ``on_ready(info)`` is called once the executor is ready (Ray connected), before anything is written:
    a cluster that cannot be reached leaves no files behind. Returns the rows in spec order (None when
    interrupted: the message is printed here, the finished rows are kept in ``results``) and the executor's
    part of meta.json (``info``).
    """
    from ltlrl.bench import plan_resume, read_rows, run_to_file

    plan = plan_resume(results, specs, resume=args.resume, retry_failed=args.retry_failed)
    jobs = args.jobs or 2 if args.executor == "local" else args.jobs  # ray: None = every CPU
    info: dict[str, Any] = {"executor": args.executor, "jobs": jobs, "resumed": len(plan.kept)}
    if plan.kept:
        print(f"resuming: {len(plan.kept)} of {len(specs)} runs are already in {results}", file=sys.stderr)
    session: Any = contextlib.nullcontext({})
    if args.executor == "ray":
        from ltlrl.bench.ray_executor import ray_address, ray_session

        info["ray_address"] = ray_address(args.ray_address)
        session = ray_session(args.ray_address, num_cpus=args.jobs)
    bar = ProgressBar(len(specs))

    def on_result(done: int, total: int, row: Row) -> None:
        bar.update(done, f"{describe(row)} {row.get('verdict')}")

    try:
        with session as cluster:
            if cluster:
                info |= {"ray_cpus": cluster["cpus"], "ray_nodes": cluster["nodes"]}
            results.parent.mkdir(parents=True, exist_ok=True)
            if on_ready is not None:
                on_ready(info)
            bar.update(len(plan.kept), "starting")
            rows = run_to_file(results, specs, plan, jobs=jobs, executor=args.executor,
                               ray_address=args.ray_address, on_result=on_result)
    except KeyboardInterrupt:
        bar.close()
        kept = len(read_rows(results, partial_last_line=True)) if results.exists() else 0
        from ltlrl import _interrupts

        cmd = getattr(args, "command", None) or "bench"
        print(f"ltlrl {cmd}: {_interrupts.what()}: {kept} of {len(specs)} runs finished and are kept in "
              f"{results}; run the same command with --resume to do the rest", file=sys.stderr)
        return None, info
    bar.close()
    return rows, info


def print_summary(rows: Sequence[Row], results: Path, report: Path, n_figures: int, img_dir: Path) -> int:
    """Print where the rows and the report went and the first errors; 1 when some run failed, else 0."""
    errors = [r for r in rows if r.get("verdict") == "error"]
    certified = sum(1 for r in rows if r.get("verdict") in ("certified", "success"))
    print(f"{len(rows)} runs ({certified} certified/successful, {len(errors)} errors): {results}")
    print(f"report: {report}" + (f" (+ {n_figures} figures in {img_dir})" if n_figures else ""))
    for r in errors[:5]:
        print(
            f"  error in {r.get('scenario')}/{r.get('variant')}/seed {r.get('seed')}: {r.get('error')}",
            file=sys.stderr,
        )
    return 1 if errors else 0


def run(args: argparse.Namespace) -> int:
    """Run the benchmark (or only regenerate its report) and print where the results went."""
    from ltlrl._io import atomic_write_json, atomic_write_text
    from ltlrl.bench import (
        find_lcrl_python,
        machine_info,
        make_figures,
        peer_grid,
        plan_runs,
        read_rows,
        render_report,
        run_components,
        versions,
    )
    from ltlrl.bench.report import extract_reading
    from ltlrl.envs import load_scenario

    root = find_root(args.root)
    out: Path = args.out if args.out.is_absolute() else Path.cwd() / args.out
    if args.doc is not None:
        doc = args.doc if args.doc.is_absolute() else Path.cwd() / args.doc
    else:
        doc = out / "benchmarks.md" if args.quick else root / "docs" / "benchmarks.md"
    img_dir = doc.parent / "img"
    results = out / "results.jsonl"

    if args.report_only:
        if not results.exists():
            raise LtlrlError(
                f"--report-only: {results} does not exist (run 'ltlrl bench --out {args.out}' first)"
            )
        try:
            rows = read_rows(results)
            meta = read_own_json(out / "meta.json", dict) if (out / "meta.json").exists() else {}
            comps = read_own_json(out / "components.json", list) if (out / "components.json").exists() else []
        except (json.JSONDecodeError, OSError) as exc:
            raise LtlrlError(f"--report-only: cannot read the results in {out}: {exc}") from None
    else:
        check_executor_arguments(args)
        notes: list[str] = []
        lcrl_python: str | None = None
        peer_grids: dict[str, dict[str, Any]] = {}
        if "peer" in args.experiments:
            lcrl_python, note = find_lcrl_python(args.lcrl_python)
            if note:
                notes.append(note)
            for n in (3,) if args.quick else (3, 5, 8, 12):
                rel = f"examples/single_agent_{n}x{n}.toml"
                peer_grids[rel] = peer_grid(load_scenario(root / rel))
        specs = plan_runs(
            quick=args.quick,
            seeds=args.seeds,
            experiments=args.experiments,
            lcrl_python=lcrl_python,
            peer_grids=peer_grids,
            root=str(root),
        )
        started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
        load0 = _load_average()
        t0 = time.perf_counter()
        got, info = execute(
            args, specs, results, lambda r: f"{r.get('scenario')}:{r.get('variant')}:s{r.get('seed')}"
        )
        if got is None:
            return 130
        rows = got
        runs_wall, load1 = time.perf_counter() - t0, _load_average()
        comps = []
        if not args.quick and not args.no_components:

            def on_start(script: str) -> None:
                if sys.stderr.isatty():
                    print(f"running {script} ...", file=sys.stderr)

            comps = [c.to_dict() for c in run_components(root, img_dir=img_dir, on_start=on_start)]
        elif args.quick:
            notes.append(
                "--quick: the component scripts (bench/*_bench.py, bench/gamma_effect.py) were not run"
            )
        if info["resumed"]:
            notes.append(f"resumed: {info['resumed']} of the {len(rows)} runs come from an earlier, "
                         "interrupted run (their times are from then)")
        lcrl_cmd = lcrl_python if lcrl_python else None
        meta = {
            "command": _command(args, lcrl_cmd),
            "quick": args.quick,
            "seeds": 1 if args.quick else args.seeds,
            **info,
            "started": started,
            "wall_s": round(runs_wall, 1),
            "components_s": round(time.perf_counter() - t0 - runs_wall, 1),
            "n_runs": len(rows),
            "load": [load0, load1],
            "machine": machine_info(),
            "versions": versions(),
            "notes": notes,
            "results": os.path.relpath(results, root) if results.is_relative_to(root) else str(results),
            "peer_setup": "python3 -m venv /tmp/lcrl-venv && /tmp/lcrl-venv/bin/pip install lcrl dill",
        }
        atomic_write_json(out / "meta.json", meta)
        atomic_write_json(out / "components.json", comps)

    with report_of_read_files(out, active=args.report_only):
        figures = make_figures(rows, img_dir)
        try:
            previous = doc.read_text(encoding="utf-8") if doc.exists() else ""
        except UnicodeDecodeError:
            raise LtlrlError(f"--doc {doc}: the existing file is not UTF-8 text (its 'Reading' section is "
                             "kept when the report is rewritten)") from None
        text = render_report(
            rows,
            meta=meta,
            doc_path=doc,
            img_dir=img_dir,
            components=comps,
            reading=extract_reading(previous),
            figures=figures,
        )
    doc.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(doc, text)
    return print_summary(rows, results, doc, len(figures), img_dir)
