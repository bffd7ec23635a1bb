"""Running the benchmark: independent runs on local worker processes or Ray, streamed JSON-lines results."""

from __future__ import annotations

import collections
import contextlib
import json
import logging
import multiprocessing
import os
import signal
import subprocess
import sys
from collections.abc import Callable, Generator, Iterable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from ltlrl._io import atomic_write_text
from ltlrl.bench.experiments import RunSpec
from ltlrl.bench.worker import failed_row, run_id, run_spec

__all__ = [
    "COMPONENT_SCRIPTS",
    "EXECUTORS",
    "ComponentResult",
    "RunPlan",
    "death_reason",
    "find_lcrl_python",
    "iter_results",
    "peer_grid",
    "plan_resume",
    "read_rows",
    "row_id",
    "run_components",
    "run_parallel",
    "run_to_file",
    "write_rows",
]

log = logging.getLogger(__name__)

#: The other benchmark scripts whose markdown tables docs/benchmarks.md includes: (script, title).
COMPONENT_SCRIPTS: tuple[tuple[str, str], ...] = (
    ("bench/translate_bench.py", "LTL → Büchi translation"),
    ("bench/env_bench.py", "Gridworld stepping speed"),
    ("bench/learn_bench.py", "Learner (component benchmark)"),
    ("bench/learn_corpus.py", "Learner on random scenarios"),
    ("bench/plan_bench.py", "Exact planner"),
    ("bench/plan_slip_bench.py", "Exact planner with slip (maximal probability)"),
    ("bench/learn_slip_bench.py", "Learner with slip (maximal probability)"),
    ("bench/lcrl_policy.py", "LCRL on slippery grids"),
    ("bench/verify_bench.py", "Verifier"),
    ("bench/hardening_bench.py", "Hardening: refusals and interrupts"),
    ("bench/gamma_effect.py", "The γ effect (paper, Figures 2.5a/b)"),
    ("bench/sweep_bench.py", "Executors: the local pool and Ray"),
)


#: The executors ``run_parallel`` knows: worker processes on this machine, or tasks on a Ray cluster.
EXECUTORS = ("local", "ray")

Row = dict[str, Any]


def run_parallel(
    specs: Sequence[RunSpec],
    *,
    jobs: int | None = 2,
    executor: str = "local",
    ray_address: str | None = None,
    on_result: Callable[[int, int, Row], None] | None = None,
) -> list[Row]:
    """Run every spec and return the rows in spec order.

    Parameters
    ----------
    specs : sequence of RunSpec
    jobs : int or None
        ``"local"``: worker processes (default 2; 1 runs everything in this process). ``"ray"``: at most
        this many runs at once (None: as many as the cluster has CPUs).
    executor : str
        ``"local"`` (worker processes forked from this one) or ``"ray"`` (one Ray task per spec; see
        :func:`ltlrl.bench.ray_executor.iter_ray`).
    ray_address : str or None
        Which Ray cluster to join (``"auto"``, ``"HOST:PORT"``); None or ``"local"`` starts a local one.
    on_result : callable
        ``on_result(done, total, row)``, called as each run finishes, in finishing order (progress bars
        live in the CLI). An exception it raises (a ``KeyboardInterrupt``) stops the runs still going.

    Notes
    -----
    A worker that dies (killed, out of memory) gives its run a row with verdict ``"error"`` and the
    reason (:func:`ltlrl.bench.worker.failed_row`); the other runs go on. A run's row does not depend on
    the executor, apart from :data:`ltlrl.bench.worker.TIMING_FIELDS`.
    """
    rows: list[Row | None] = [None] * len(specs)
    with contextlib.closing(iter_results(specs, jobs=jobs, executor=executor,
                                         ray_address=ray_address)) as results:
        for done, (i, row) in enumerate(results, start=1):
            rows[i] = row
            if on_result is not None:
                on_result(done, len(specs), row)
    return [r for r in rows if r is not None]


def iter_results(
    specs: Sequence[RunSpec], *, jobs: int | None = 2, executor: str = "local", ray_address: str | None = None
) -> Generator[tuple[int, Row], None, None]:
    """``(index in specs, row)`` for every spec, as the runs finish (the arguments of :func:`run_parallel`).

    Closing the iterator early (or an exception while waiting) stops the workers and the runs in flight.
    """
    if executor == "ray":
        from ltlrl.bench.ray_executor import iter_ray

        return iter_ray(specs, address=ray_address, max_in_flight=jobs)
    if executor != "local":
        raise ValueError(f"unknown executor {executor!r}; expected one of {', '.join(EXECUTORS)}")
    if (jobs or 2) <= 1:
        return ((i, run_spec(s)) for i, s in enumerate(specs))
    return _iter_local(specs, jobs or 2)


def _worker_loop(conn: Connection) -> None:
    """A local worker process: run the specs the driver sends until it sends None."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's to handle: it stops us
    for sig in (signal.SIGTERM, signal.SIGHUP):  # the driver's terminate(): end at once, quietly (the
        signal.signal(sig, signal.SIG_DFL)  # forked copy of the command line's handler would raise)
    try:
        while (msg := conn.recv()) is not None:
            i, spec = msg
            conn.send((i, run_spec(spec)))
    except (EOFError, BrokenPipeError):  # the driver is gone (killed): nobody wants the rest
        return


def death_reason(exitcode: int | None) -> str:
    """Why a worker process ended, in words (``exitcode`` as multiprocessing reports it).

    Examples
    --------
    >>> death_reason(-9)
    'the worker process died while running it: killed by SIGKILL (the kernel sends it when out of memory)'
    >>> death_reason(3)
    'the worker process died while running it: exit status 3'
    """
    what = "the worker process died while running it"
    if exitcode is None:
        return f"{what} (no exit status)"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        oom = " (the kernel sends it when out of memory)" if -exitcode == signal.SIGKILL else ""
        return f"{what}: killed by {name}{oom}"
    return f"{what}: exit status {exitcode}"


#: Runs handed to a local worker ahead of time (one running, the next waiting in its pipe), so a worker never
#: waits for the driver between two runs.
_PREFETCH = 2


class _Slot:
    """One local worker process, its end of the pipe and the runs sent to it, oldest (running) first."""

    def __init__(self, ctx: Any) -> None:
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_loop, args=(child,), daemon=True)
        self.proc.start()
        child.close()
        self.tasks: collections.deque[int] = collections.deque()

    def stop(self, *, grace: float = 0.0) -> None:
        """End the process: wait ``grace`` seconds for it to exit by itself, then terminate it."""
        self.proc.join(timeout=grace)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(timeout=5)
        self.conn.close()


def _iter_local(specs: Sequence[RunSpec], jobs: int) -> Generator[tuple[int, Row], None, None]:
    """Worker processes (the platform's default start method: fork on Linux), one pipe each.

    Unlike a ProcessPoolExecutor, whose pool breaks for every pending run when one worker dies, a dead
    worker here costs only the run it was running (a failed row saying why); the run queued behind it goes
    back to the queue and a new worker takes its place.
    """
    ctx = multiprocessing.get_context()
    todo = collections.deque(range(len(specs)))
    slots: list[_Slot] = []
    try:
        slots = [_Slot(ctx) for _ in range(min(jobs, len(specs)))]
        while todo or any(s.tasks for s in slots):
            for k, slot in enumerate(slots):
                while todo and len(slot.tasks) < _PREFETCH:
                    i = todo.popleft()
                    try:
                        slot.conn.send((i, specs[i]))
                    except OSError:  # the worker is gone: its death is handled below (or it was idle)
                        todo.appendleft(i)
                        if slot.tasks:
                            break
                        slot.stop()
                        slot = slots[k] = _Slot(ctx)
                        continue
                    slot.tasks.append(i)
            busy = [s for s in slots if s.tasks]
            ready = set(wait([s.conn for s in busy] + [s.proc.sentinel for s in busy]))
            for k, slot in enumerate(slots):
                if not slot.tasks or not (slot.conn in ready or slot.proc.sentinel in ready):
                    continue
                gone = False
                while slot.tasks and slot.conn.poll():
                    try:
                        i, row = slot.conn.recv()
                    except (EOFError, OSError):
                        gone = True
                        break
                    slot.tasks.popleft()
                    yield i, row
                if not gone and slot.proc.is_alive():
                    continue
                slot.proc.join(timeout=5)
                slot.stop()
                slots[k] = _Slot(ctx)
                if not slot.tasks:  # it died after its last run: nothing lost
                    continue
                dead, *queued = slot.tasks
                todo.extendleft(reversed(queued))
                reason = death_reason(slot.proc.exitcode)
                log.warning("run %s failed: %s", specs[dead].label(), reason)
                yield dead, failed_row(specs[dead], reason)
        for slot in slots:
            with contextlib.suppress(OSError):
                slot.conn.send(None)
        for slot in slots:
            slot.stop(grace=5.0)
        slots = []
    finally:
        for slot in slots:
            slot.stop()


def write_rows(path: str | os.PathLike[str], rows: Iterable[Row]) -> None:
    """Write rows as JSON lines, atomically."""
    atomic_write_text(Path(path), "".join(json.dumps(r, sort_keys=True) + "\n" for r in rows))


def read_rows(path: str | os.PathLike[str], *, partial_last_line: bool = False) -> list[Row]:
    """Read JSON-lines rows (blank lines ignored).

    With ``partial_last_line``, a last line that does not parse (a run cut short while writing it) is
    dropped; any other bad line raises :class:`~ltlrl.errors.LtlrlError` naming the file and line.
    """
    from ltlrl.errors import LtlrlError

    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError as exc:
        raise LtlrlError(f"{path}: not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start}); "
                         "expected the results.jsonl rows ltlrl writes") from None
    rows: list[Row] = []
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            if partial_last_line and n == len(lines):
                log.warning("%s:%d: dropping a partly written last row", path, n)
                break
            raise LtlrlError(f"{path}:{n}: not a JSON row ({exc.msg} at column {exc.colno})") from None
        except RecursionError:
            raise LtlrlError(f"{path}:{n}: not a JSON row (arrays or objects nested too deeply)") from None
        if not isinstance(row, dict):
            raise LtlrlError(f"{path}:{n}: expected a JSON object per line, got {type(row).__name__}")
        rows.append(row)
    return rows


def row_id(row: Row) -> str:
    """The :func:`~ltlrl.bench.worker.run_id` of the run a row came from (rebuilt from its fields)."""
    fields = ("experiment", "kind", "scenario_file", "variant", "shaping", "seed", "protocol")
    return json.dumps([*(row.get(k) for k in fields), row.get("settings") or {}], sort_keys=True)


@dataclass(frozen=True)
class RunPlan:
    """What :func:`run_to_file` will do: the rows kept from an earlier run and the specs still to run."""

    kept: tuple[Row, ...]
    todo: tuple[int, ...]


def plan_resume(
    results: str | os.PathLike[str], specs: Sequence[RunSpec], *, resume: bool, retry_failed: bool = False
) -> RunPlan:
    """Which runs of ``specs`` still have to run, given the rows already in ``results``.

    Without ``resume`` everything runs (the file is started again). With it, every run whose row is in
    the file is skipped, except failed ones (verdict ``"error"``) when ``retry_failed``.

    Raises
    ------
    LtlrlError
        When the file holds rows of runs that are not in ``specs`` (another sweep or other settings:
        resuming would mix them), or a line that is not a row.
    """
    from ltlrl.errors import LtlrlError

    path = Path(results)
    if not resume or not path.exists():
        return RunPlan((), tuple(range(len(specs))))
    ids = {run_id(s): i for i, s in enumerate(specs)}
    found: dict[int, Row] = {}
    for row in read_rows(path, partial_last_line=True):
        i = ids.get(row_id(row))
        if i is None:
            raise LtlrlError(
                f"--resume: {path} holds a row of a run that is not part of this plan "
                f"({row.get('scenario_file')}, seed {row.get('seed')}, "
                f"settings {json.dumps(row.get('settings') or {})}); "
                "resume with the same options and sweep file, or pick another --out"
            )
        found[i] = row
    if retry_failed:
        found = {i: r for i, r in found.items() if r.get("verdict") != "error"}
    todo = tuple(i for i in range(len(specs)) if i not in found)
    return RunPlan(tuple(found[i] for i in sorted(found)), todo)


def run_to_file(
    results: str | os.PathLike[str],
    specs: Sequence[RunSpec],
    plan: RunPlan,
    *,
    jobs: int | None = 2,
    executor: str = "local",
    ray_address: str | None = None,
    on_result: Callable[[int, int, Row], None] | None = None,
) -> list[Row]:
    """Run ``plan.todo`` and stream each row into ``results`` (JSON lines) as it finishes.

    The file starts with ``plan.kept``; when every run has finished it is rewritten in spec order. When the
    runs are interrupted (``KeyboardInterrupt``, from the terminal or from ``on_result``), the file keeps
    every finished row and the exception propagates: ``plan_resume(..., resume=True)`` then skips them.
    ``on_result(done, total, row)`` counts the kept rows as done. Returns all rows in spec order.
    """
    path = Path(results)
    write_rows(path, plan.kept)  # drops a partly written last line; a fresh start empties the file
    index = {run_id(s): i for i, s in enumerate(specs)}
    rows: dict[int, Row] = {index[row_id(r)]: r for r in plan.kept}
    todo = [specs[i] for i in plan.todo]
    with path.open("a", encoding="utf-8") as fh, contextlib.closing(
        iter_results(todo, jobs=jobs, executor=executor, ray_address=ray_address)
    ) as results_iter:
        for k, row in results_iter:
            fh.write(json.dumps(row, sort_keys=True) + "\n")
            fh.flush()
            rows[plan.todo[k]] = row
            if on_result is not None:
                on_result(len(rows), len(specs), row)
    ordered = [rows[i] for i in sorted(rows)]
    write_rows(path, ordered)
    return ordered


def peer_grid(scenario: Any) -> dict[str, Any]:
    """The single-agent reach-avoid grid of ``scenario`` as JSON for ``bench/peer_lcrl.py``.

    Its ``goal`` cells are the region of the proposition named ``goal``.

    Examples
    --------
    >>> from ltlrl.envs import parse_scenario
    >>> sc = parse_scenario('name = "t"\\ntask = "F goal & G !obs"\\nmap = ["1.o", "#.G"]\\n'
    ...                     '[[agents]]\\nname = "r"\\n[propositions]\\ngoal = { region = "G" }\\n')
    >>> g = peer_grid(sc)
    >>> g["shape"], g["start"], g["goal"], g["obstacles"], g["walls"]
    ([2, 3], [0, 0], [[1, 2]], [[0, 2]], [[1, 0]])
    """
    from ltlrl.errors import ScenarioError

    grid = scenario.grid
    if len(scenario.agents) != 1:
        raise ScenarioError(
            f"the peer comparison needs a single-agent scenario, {scenario.name} has "
            f"{len(scenario.agents)} agents"
        )
    goal = next((p for p in scenario.propositions if p.name == "goal"), None)
    if goal is None or goal.region is None:
        raise ScenarioError(
            f"the peer comparison needs a proposition 'goal' bound to a region in {scenario.name}"
        )
    return {
        "name": scenario.name,
        "shape": [grid.height, grid.width],
        "start": list(scenario.agents[0].start),
        "goal": [list(c) for c in sorted(grid.regions[goal.region])],
        "obstacles": [list(c) for c in sorted(grid.obstacles)],
        "walls": [list(c) for c in sorted(grid.walls)],
    }


def find_lcrl_python(explicit: str | None) -> tuple[str | None, str]:
    """The Python with LCRL (``--lcrl-python`` or ``$LTLRL_LCRL_PYTHON``), and a note when there is none."""
    cand = explicit or os.environ.get("LTLRL_LCRL_PYTHON") or None
    if not cand:
        return None, (
            "the LCRL peer was skipped: pass --lcrl-python PATH or set LTLRL_LCRL_PYTHON "
            "(setup: python3 -m venv /tmp/lcrl-venv && /tmp/lcrl-venv/bin/pip install lcrl dill)"
        )
    if not Path(cand).exists():
        return None, f"the LCRL peer was skipped: {cand} does not exist"
    try:
        proc = subprocess.run(
            [cand, "-c", "import lcrl.core.lcrl_core"],
            check=False,
            timeout=120,
            capture_output=True,
            text=True,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return None, f"the LCRL peer was skipped: {cand} could not run ({exc})"
    if proc.returncode != 0:
        return None, f"the LCRL peer was skipped: {cand} cannot import lcrl"
    return cand, ""


@dataclass(frozen=True)
class ComponentResult:
    """The output of one component benchmark script."""

    script: str
    title: str
    returncode: int | None
    stdout: str
    note: str
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return {
            "script": self.script,
            "title": self.title,
            "returncode": self.returncode,
            "stdout": self.stdout,
            "note": self.note,
            "seconds": round(self.seconds, 2),
        }


def run_components(
    root: Path, *, img_dir: Path, timeout: float = 1800.0, on_start: Callable[[str], None] | None = None
) -> list[ComponentResult]:
    """Run the other bench scripts (those present) and capture their markdown output."""
    import time

    out: list[ComponentResult] = []
    for script, title in COMPONENT_SCRIPTS:
        path = root / script
        if not path.exists():
            out.append(ComponentResult(script, title, None, "", f"{script} is not present", 0.0))
            continue
        img = os.path.relpath(img_dir, root) if img_dir.is_relative_to(root) else str(img_dir)
        args: list[str] = ["--out", img] if path.name == "gamma_effect.py" else []
        if on_start is not None:
            on_start(script)
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(
                [sys.executable, str(path), *args],
                check=False,
                timeout=timeout,
                cwd=root,
                capture_output=True,
                text=True,
            )
        except subprocess.TimeoutExpired:
            out.append(
                ComponentResult(
                    script, title, None, "", f"timed out after {timeout:.0f} s", time.perf_counter() - t0
                )
            )
            continue
        note = ""
        if proc.returncode != 0:
            tail = (proc.stderr.strip().splitlines() or [""])[-1]
            note = f"exited with status {proc.returncode}" + (f": {tail}" if tail else "")
        out.append(
            ComponentResult(script, title, proc.returncode, proc.stdout, note, time.perf_counter() - t0)
        )
    return out
