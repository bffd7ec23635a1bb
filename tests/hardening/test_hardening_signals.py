"""``kill -9``, Ctrl-C, SIGTERM and SIGHUP at sampled moments of ``ltlrl learn`` (issue 13, items 5, 6).

After every trial the run directory is absent, the previous complete run, or a complete new one;
``ltlrl verify`` gives a clean verdict on it; an interrupt always ends with exit code 130 and one line
(no traceback), SIGTERM with 143 and SIGHUP with 129 the same way; and the next run into the same place
leaves no temporary folder behind. Each test run samples a few moments over the whole command (start-up,
learning, the write phase with its pictures and the planner); ``bench/hardening_bench.py --trials 120``
runs the long seeded version of the same trial.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from _fs import leftovers

from ltlrl.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "reach_avoid_3x3.toml"


def _cmd(out: Path, *more: str) -> list[str]:
    return [sys.executable, "-m", "ltlrl", "learn", str(SCENARIO), "--out", str(out), "--quiet", *more]


def _env() -> dict[str, str]:
    return {**os.environ, "MPLBACKEND": "Agg", "PYTHONWARNINGS": "ignore"}


def run_state(out: Path) -> str:
    """``"absent"`` or ``"complete"``; anything else (a half-written run directory) fails the test."""
    if not out.exists():
        return "absent"
    run = json.loads((out / "run.json").read_text())
    for name in run["files"]:
        assert (out / name).is_file(), f"{name} is listed in run.json but missing"
    assert (out / "scenario.toml").read_text() == SCENARIO.read_text()
    assert main(["verify", str(out)]) in (0, 1)  # a clean verdict, never bad input or an inconsistency
    return "complete"


def trial(out: Path, delay: float, sig: int, *, force: bool, repeat: int = 1) -> tuple[int, str]:
    """Start ``ltlrl learn``, send ``sig`` after ``delay`` s (``repeat`` times, 50 ms apart); return
    (exit code, stderr)."""
    proc = subprocess.Popen(_cmd(out, *(["--force"] if force else [])), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, env=_env())
    time.sleep(delay)
    for k in range(repeat):
        if proc.poll() is not None:
            break
        if k:
            time.sleep(0.05)
        proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


def check_trial(out: Path, code: int, err: str, sig: int, previous: bytes | None) -> str:
    assert "Traceback" not in err, err
    if code == -signal.SIGKILL:
        assert sig == signal.SIGKILL
    elif code in (130, 143, 129):  # Ctrl-C, SIGTERM, SIGHUP: the same clean stop, one line
        assert code == (130 if sig == signal.SIGINT else 128 + sig), (code, sig)
        assert [line for line in err.splitlines() if line.strip()][-1].startswith("ltlrl"), err
        assert ("interrupted" if sig == signal.SIGINT else signal.Signals(sig).name) in err, err
        assert "internal error" not in err, err
    else:
        assert code in (0, 1), (code, err)  # the command had finished before the signal arrived
    state = run_state(out)
    if state == "complete" and previous is not None and (out / "run.json").read_bytes() == previous:
        return "previous"
    if state == "complete" and code in (130, 143, 129):
        assert json.loads((out / "run.json").read_text())["interrupted"] is True
    return state


@pytest.fixture(scope="module")
def timing(tmp_path_factory: pytest.TempPathFactory) -> tuple[float, float, Path, bytes]:
    """(start-up seconds, whole-run seconds, a complete run, its run.json bytes), measured now."""
    base = tmp_path_factory.mktemp("signals")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ltlrl", "--version"], check=True, capture_output=True, env=_env())
    startup = time.perf_counter() - t0
    done = base / "done"
    t0 = time.perf_counter()
    proc = subprocess.run(_cmd(done), capture_output=True, text=True, env=_env(), timeout=300)
    whole = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    return startup, whole, done, (done / "run.json").read_bytes()


# Moments as fractions of the run after start-up: early learning, the middle, the write phase (pictures and
# the planner take the last part of a short run), and the very end.
MOMENTS = [(0.05, signal.SIGINT, False, 1), (0.35, signal.SIGKILL, True, 1), (0.6, signal.SIGINT, True, 2),
           (0.8, signal.SIGKILL, False, 1), (0.92, signal.SIGINT, False, 1), (0.5, signal.SIGTERM, True, 1),
           (0.85, signal.SIGHUP, False, 1)]


@pytest.mark.parametrize("fraction, sig, force, repeat", MOMENTS,
                         ids=[f"{s.name}-at-{f:.2f}{'-force' if fo else ''}{'-twice' if r > 1 else ''}"
                              for f, s, fo, r in MOMENTS])
def test_kill_or_interrupt_leaves_a_clean_state(timing: tuple[float, float, Path, bytes], tmp_path: Path,
                                                fraction: float, sig: signal.Signals, force: bool,
                                                repeat: int) -> None:
    import shutil

    startup, whole, done, previous = timing
    out = tmp_path / "run"
    if force:  # --force over an existing complete run: it survives or is replaced by a complete one
        shutil.copytree(done, out)
    delay = startup + fraction * max(whole - startup, 0.2)
    code, err = trial(out, delay, sig, force=force, repeat=repeat)
    state = check_trial(out, code, err, sig, previous if force else None)
    assert state in (("previous", "complete") if force else ("absent", "complete")), (state, delay, err)
    # the next run into the same place removes what a killed run left, and succeeds
    assert main(["learn", str(SCENARIO), "--out", str(out), "--quiet", "--no-plots", "--force"]) == 0
    assert leftovers(tmp_path) == []
    assert run_state(out) == "complete"


def test_two_writers_never_replace_each_other(tmp_path: Path) -> None:
    """Two ``learn`` runs into one ``--out`` without ``--force``: exactly one run directory wins, the other
    is refused at the final rename (and its run kept under a fresh name), never silently replaced."""
    out = tmp_path / "run"
    procs = [subprocess.Popen(_cmd(out, "--no-plots", "--seed", str(seed)), stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True, env=_env()) for seed in (1, 2)]
    results = [(p.wait(timeout=300), p.stderr.read() if p.stderr else "") for p in procs]
    for p in procs:
        if p.stderr:
            p.stderr.close()
    codes = sorted(code for code, _ in results)
    assert codes == [0, 2], results
    if codes[1] == 2:  # the loser: refused before learning, or at the rename with its run kept aside
        err = next(e for c, e in results if c == 2)
        assert "Traceback" not in err and ("is not empty" in err or "was created by another process" in err)
    assert run_state(out) == "complete"
    seeds = {json.loads((d / "run.json").read_text())["seed"] for d in tmp_path.iterdir() if d.is_dir()}
    assert len(seeds) == len([d for d in tmp_path.iterdir() if d.is_dir()])  # no run replaced another
    assert leftovers(tmp_path) == []


def test_an_ignored_signal_stays_ignored(tmp_path: Path) -> None:
    """A job whose parent ignores SIGINT (``cmd &`` in a script, ``trap '' INT``) or SIGHUP (``nohup``) is
    immune to them by design: ltlrl must not install its handler over ``SIG_IGN``."""
    out = tmp_path / "run"
    script = 'trap "" INT HUP; exec "$@"'
    proc = subprocess.Popen(["sh", "-c", script, "sh", *_cmd(out, "--no-plots")], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, env=_env())
    sent = 0
    deadline = time.monotonic() + 120
    while proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
        with contextlib.suppress(ProcessLookupError):
            proc.send_signal(signal.SIGHUP if sent % 2 else signal.SIGINT)
            sent += 1
    _, err = proc.communicate(timeout=120)
    assert sent >= 3  # the signals landed during the run (start-up, learning, saving)
    assert proc.returncode == 0, err
    assert "interrupted" not in err and "Traceback" not in err, err
    assert json.loads((out / "run.json").read_text())["interrupted"] is False


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupt_inside_exec_keeps_the_exit_code(sig: signal.Signals, tmp_path: Path) -> None:
    """A signal landing inside ``exec(str)`` (dataclasses build their methods so: it happens during
    imports) must still give 130/143 under ``python -m``, not a death by SIGINT at exit (CPython marks such
    an interrupt as unhandled even when ltlrl caught it, and ``-m`` then ends the process by SIGINT)."""
    (tmp_path / "inject_exec.py").write_text(
        "import sys, ltlrl.cli.translate as t\n"
        "def run(args):\n"
        f"    exec('import os, signal\\nos.kill(os.getpid(), {int(sig)})\\nfor _ in range(10**7): pass')\n"
        "    return 0\n"
        "t.run = run\n"
        "from ltlrl.cli import main\n"
        "sys.exit(main())\n"
    )
    env = {**_env(), "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, "-m", "inject_exec", "translate", "F a"], capture_output=True,
                          text=True, env=env, timeout=120, cwd=tmp_path)
    assert proc.returncode == (130 if sig == signal.SIGINT else 128 + sig), proc.stderr
    assert proc.stderr.strip().splitlines() == [
        "ltlrl translate: " + ("interrupted" if sig == signal.SIGINT else "terminated (SIGTERM)")]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_sweep_with_workers_stops_in_one_line(sig: signal.Signals, tmp_path: Path) -> None:
    """SIGTERM/Ctrl-C to ``ltlrl sweep --jobs 2`` once its runs have started: exit 143/130, the finished
    rows kept, one line and no worker traceback (the workers end by the driver's terminate)."""
    out = tmp_path / "sweep"
    proc = subprocess.Popen([sys.executable, "-m", "ltlrl", "sweep",
                             str(ROOT / "examples" / "sweeps" / "gamma_options.toml"), "--out", str(out),
                             "--jobs", "2"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env=_env())
    deadline = time.monotonic() + 60
    while not (out / "meta.json").exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.3)  # the workers are importing or running
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    if proc.returncode == 0:
        pytest.skip("the sweep finished before the signal")  # pragma: no cover - a very fast machine
    assert proc.returncode == (130 if sig == signal.SIGINT else 128 + sig), err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ltlrl sweep: "), err
    assert (out / "meta.json").is_file() and leftovers(tmp_path) == []


def test_two_sweeps_into_one_out(tmp_path: Path) -> None:
    """Two ``ltlrl sweep`` into one ``--out`` at once: one runs, the other is refused (exit 2) before it
    writes anything (they interleaved their rows and both exited 0)."""
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "ltlrl", "sweep", str(ROOT / "examples" / "sweeps" / "gamma_options.toml"),
           "--out", str(out), "--jobs", "1"]
    procs = [subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=_env())
             for _ in range(2)]
    results = [(p.wait(timeout=300), p.stderr.read() if p.stderr else "") for p in procs]
    for p in procs:
        if p.stderr:
            p.stderr.close()
    codes = sorted(code for code, _ in results)
    if codes == [0, 0]:  # pragma: no cover - the second one started after the first had finished
        pytest.skip("the sweeps did not overlap")
    assert codes == [0, 2], results
    err = next(e for c, e in results if c == 2)
    assert "another ltlrl process" in err and "Traceback" not in err
    rows = (out / "results.jsonl").read_text().splitlines()
    assert len(rows) == 16 and json.loads((out / "meta.json").read_text())["finished"] is True
    assert not [p for p in tmp_path.iterdir() if "ltlrl-lock" in p.name]
