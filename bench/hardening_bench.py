"""Hardening measurements (issue 13): the cost of every refusal, and kill -9 / Ctrl-C trials of ``learn``.

Usage: ``python bench/hardening_bench.py [--trials N] [--seed S] [--cases PATTERN]``

1. Every case of the bad-input corpus (tests/hardening/corpus.py) runs as its own ``python -m ltlrl``
   process; ``os.wait4`` gives that process's peak memory (``ru_maxrss``) and CPU time (user + system),
   interpreter start and imports included. Cases needing a read-only or a full file system mount a small
   tmpfs (root only; skipped otherwise). Each refused case (exit 2) is classified: it passes when its
   peak memory stays below 1 GB and its CPU time below 2 s (issue 13's "Must show"; the wall time, also
   shown, includes waiting for a core on a busy machine). The tables
   give, per class of the issue, the cases, how many pass, the median and largest cost, then every case
   with its verdict; the script exits 1 when a refusal fails or a case gives an unexpected exit code.
2. ``--trials N`` seeded trials of ``ltlrl learn`` on examples/reach_avoid_3x3.toml (a fresh ``--out`` or
   ``--force`` over a complete run), each sent ``kill -9``, one to three Ctrl-Cs, a SIGTERM or a SIGHUP at
   a uniformly drawn moment of the run (after the Python interpreter's own start-up, which ltlrl cannot
   handle: docs/reference.md); afterwards the run directory must be absent, the previous run, or
   a complete new one that ``ltlrl verify`` judges cleanly (exit 0 or 1), every interrupt must end with
   exit code 130 (143 for SIGTERM, 129 for SIGHUP; or 0/1 when the run had already finished), one line
   and no traceback, and the next run into the same place must leave no temporary folder. The table
   counts the outcomes; any violation is listed and makes the script exit 1.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import os
import random
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "hardening"))

from corpus import CASES, Env, mount_full, mount_tmpfs, prepare, umount  # noqa: E402

SCENARIO = ROOT / "examples" / "reach_avoid_3x3.toml"
ENV = {**os.environ, "MPLBACKEND": "Agg", "PYTHONWARNINGS": "ignore"}


_MAX_ARG = 100_000  # Linux refuses a single argument above 128 KiB
_FROM_FILE = "import json, sys; from ltlrl.cli import main; sys.exit(main(json.load(open(sys.argv[1]))))"


def _measure(argv: list[str], cwd: Path) -> tuple[int, float, float, float]:
    """Run ``python -m ltlrl ARGV``; return (exit code, peak MiB, CPU s, wall s) of that process."""
    cmd = [sys.executable, "-m", "ltlrl", *argv]
    sizes = [len(a.encode()) for a in argv]
    if max(sizes) > _MAX_ARG or sum(sizes) > 8 * _MAX_ARG or any("\0" in a for a in argv):
        # beyond what the kernel passes to a program (E2BIG, a NUL byte): a fresh process calls main()
        (cwd / "argv.json").write_text(json.dumps(argv), encoding="utf-8")
        cmd = [sys.executable, "-c", _FROM_FILE, str(cwd / "argv.json")]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, usage.ru_maxrss / 1024, usage.ru_utime + usage.ru_stime, wall


def refusals(pattern: str) -> tuple[list[dict[str, Any]], list[str]]:
    rows: list[dict[str, Any]] = []
    skipped: list[str] = []
    for case in CASES:
        if not fnmatch.fnmatch(case.id, pattern):
            continue
        with tempfile.TemporaryDirectory(prefix="ltlrl-hardening-") as tmp:
            base = Path(tmp)
            ro = full = None
            if case.needs == "ro":
                ro = base / "readonly"
                if not mount_tmpfs(ro, "ro,size=64k"):
                    skipped.append(case.id)
                    continue
            if case.needs == "full":
                full = base / "full"
                if not mount_full(full):
                    skipped.append(case.id)
                    continue
            try:
                env = Env(base / "case", ro, full)
                env.tmp.mkdir()
                argv = prepare(case, env)
                code, mib, cpu, wall = _measure(argv, env.tmp)
            finally:
                for mnt in (ro, full):
                    if mnt is not None:
                        umount(mnt)
        rows.append({"case": case.id, "group": case.group, "expected": case.code, "code": code, "mib": mib,
                     "cpu": cpu, "wall": wall})
    return rows, skipped


MEMORY_LIMIT_MIB = 1024  # issue 13, "Must show": every refused case below 1 GB of peak memory ...
TIME_LIMIT_S = 2.0  # ... and below 2 s


def verdict(row: dict[str, Any]) -> str:
    """``pass`` / ``OVER: ...`` for a refused case (exit 2), ``not refused`` for the others."""
    if row["code"] != 2:
        return "not refused" if row["expected"] != 2 else f"WRONG EXIT {row['code']}"
    over = [f"{row['mib']:.0f} MiB"] if row["mib"] >= MEMORY_LIMIT_MIB else []
    over += [f"{row['cpu']:.2f} CPU s"] if row["cpu"] >= TIME_LIMIT_S else []
    if over:
        return "OVER: " + ", ".join(over)
    return "pass" if row["wall"] < TIME_LIMIT_S else "pass (CPU; wall over 2 s: waiting for a core)"


def _run_state(out: Path) -> str:
    if not out.exists():
        return "absent"
    run = json.loads((out / "run.json").read_text())
    for name in run["files"]:
        if not (out / name).is_file():
            return f"BROKEN: {name} listed but missing"
    code = subprocess.run([sys.executable, "-m", "ltlrl", "verify", str(out)], capture_output=True,
                          env=ENV, timeout=300).returncode
    return "complete" if code in (0, 1) else f"BROKEN: verify exit {code}"


def trials(n: int, seed: int) -> tuple[dict[str, int], list[str]]:
    rng = random.Random(seed)
    counts: dict[str, int] = {}
    problems: list[str] = []
    with tempfile.TemporaryDirectory(prefix="ltlrl-signals-") as tmp:
        base = Path(tmp)
        done = base / "done"
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "ltlrl", "learn", str(SCENARIO), "--out", str(done), "--quiet"],
                       check=True, capture_output=True, env=ENV, timeout=600)
        whole = time.perf_counter() - t0
        starts = []
        for _ in range(3):  # the interpreter's own start-up, before any ltlrl code: Python's to handle
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", "pass"], check=True, env=ENV, timeout=60)
            starts.append(time.perf_counter() - t0)
        python_start = statistics.median(starts)
        previous = (done / "run.json").read_bytes()
        for k in range(n):
            force = rng.random() < 0.5
            sig = rng.choice((signal.SIGKILL, signal.SIGKILL, signal.SIGINT, signal.SIGINT, signal.SIGTERM,
                              signal.SIGHUP))
            repeat = rng.choice((1, 1, 2, 3)) if sig == signal.SIGINT else 1
            delay = rng.uniform(python_start, whole * 1.1)
            out = base / f"t{k}" / "run"
            out.parent.mkdir()
            if force:
                shutil.copytree(done, out)
            base_cmd = [sys.executable, "-m", "ltlrl", "learn", str(SCENARIO), "--out", str(out), "--quiet"]
            cmd = [*base_cmd, "--force"] if force else base_cmd
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                    env=ENV)
            time.sleep(delay)
            sent = 0
            for r in range(repeat):
                if proc.poll() is not None:
                    break
                if r:
                    time.sleep(0.05)
                proc.send_signal(sig)
                sent += 1
            _, err = proc.communicate(timeout=600)
            code = proc.returncode
            state = _run_state(out)
            if state == "complete" and force and (out / "run.json").read_bytes() == previous:
                state = "previous"
            what = f"trial {k}: {sig.name} x{sent} at {delay:.2f} s{' --force' if force else ''}"
            if "Traceback" in err:
                problems.append(f"{what}: a traceback")
            expected = 130 if sig == signal.SIGINT else 128 + sig
            if sent and sig != signal.SIGKILL and code not in (expected, 0, 1):
                problems.append(f"{what}: exit {code}, expected {expected} ({err.strip()[-200:]})")
            if sent and sig != signal.SIGKILL and code == expected and len(err.strip().splitlines()) != 1:
                problems.append(f"{what}: not one line: {err.strip()[-300:]!r}")
            if state.startswith("BROKEN") or (force and state == "absent"):
                problems.append(f"{what}: run directory {state}")
            again = subprocess.run([*base_cmd, "--force", "--no-plots"], capture_output=True, env=ENV,
                                   timeout=600)
            left = [p.name for p in out.parent.iterdir() if ".ltlrl-" in p.name]
            if again.returncode != 0 or left:
                problems.append(f"{what}: the next run left {left} (exit {again.returncode})")
            name = {signal.SIGKILL: "kill -9", signal.SIGINT: "Ctrl-C"}.get(sig, sig.name)
            key = (f"{name}"
                   f"{'' if sent else ' (after the end)'}{' --force' if force else ''} → {state}")
            counts[key] = counts.get(key, 0) + 1
    return counts, problems


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=30, help="kill/interrupt trials (default 30)")
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--cases", default="*", help="only corpus cases matching this pattern")
    args = ap.parse_args(argv)
    try:
        load = f"{os.getloadavg()[0]:.1f}"
    except OSError:  # pragma: no cover
        load = "?"
    rows, skipped = refusals(args.cases)
    refused = [r for r in rows if r["code"] == 2]
    wrong = [r for r in rows if r["code"] != r["expected"]]
    for r in rows:
        r["verdict"] = verdict(r)
    print(f"Every case of the bad-input corpus in its own process (`python bench/hardening_bench.py`; "
          f"load average {load} on {os.cpu_count()} cores). Peak memory is the process's `ru_maxrss`; CPU "
          f"is user + system time, wall the time to exit; both include the interpreter's start and the "
          f"imports. A refusal *passes* when it stays below {MEMORY_LIMIT_MIB // 1024} GB of peak memory and "
          f"{TIME_LIMIT_S:.0f} s of CPU time (issue 13, \"Must show\"); wall time is reported too, but on a "
          f"busy machine it also counts the wait for a free core.\n")
    print("| class | cases | refused (exit 2) | pass | peak memory, median / max | CPU s, median / max | "
          "wall s, max |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(r["group"], []).append(r)
    for label, group in [*groups.items(), ("**all**", rows)] if rows else []:
        ref = [r for r in group if r["code"] == 2]
        mib = [r["mib"] for r in group]
        cpu = [r["cpu"] for r in group]
        passed = sum(r["verdict"].startswith("pass") for r in ref)
        print(f"| {label} | {len(group)} | {len(ref)} | {passed} / {len(ref)} | "
              f"{statistics.median(mib):.0f} / {max(mib):.0f} MiB | "
              f"{statistics.median(cpu):.2f} / {max(cpu):.2f} | {max(r['wall'] for r in group):.2f} |")
    top = sorted(refused, key=lambda r: -r["cpu"])[:5]
    print("\nThe costliest refusals: " + "; ".join(f"`{r['case']}` {r['cpu']:.2f} CPU s, {r['mib']:.0f} MiB"
                                                  for r in top) + ".")
    over = [r["case"] for r in refused if not r["verdict"].startswith("pass")]
    print(f"Refusals at or above 1 GB or 2 CPU s: {', '.join(over) or 'none'}." +
          (f" Skipped (no tmpfs): {', '.join(skipped)}." if skipped else ""))
    if wrong:
        print("Unexpected exit codes: " + ", ".join(f"{r['case']} {r['code']}" for r in wrong) + ".")
    print("\n<details><summary>Every case</summary>\n")
    print("| case | class | exit (expected) | peak MiB | CPU s | wall s | verdict |")
    print("|---|---|---:|---:|---:|---:|---|")
    for r in rows:
        print(f"| `{r['case']}` | {r['group']} | {r['code']} ({r['expected']}) | {r['mib']:.0f} | "
              f"{r['cpu']:.2f} | {r['wall']:.2f} | {r['verdict']} |")
    print("\n</details>")
    status = 1 if over or wrong else 0
    if args.trials > 0:
        t0 = time.perf_counter()
        counts, problems = trials(args.trials, args.seed)
        print(f"\n`kill -9`, Ctrl-C, SIGTERM and SIGHUP during `ltlrl learn` ({args.trials} trials, seed "
              f"{args.seed}, {time.perf_counter() - t0:.0f} s): outcomes.\n")
        print("| signal → run directory afterwards | trials |")
        print("|---|---:|")
        for key in sorted(counts):
            print(f"| {key} | {counts[key]} |")
        print(f"\nViolations: {len(problems)}" + ("".join(f"\n- {p}" for p in problems) if problems else "."))
        status = status or (1 if problems else 0)
    return status


if __name__ == "__main__":
    sys.exit(main())
