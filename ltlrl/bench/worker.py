"""One benchmark run in a worker process: learn (or plan, or run the peer), verify, compare to the optimum."""

from __future__ import annotations

import functools
import json
import logging
import os
import platform
import resource
import shutil
import subprocess
import time
from pathlib import Path
from typing import Any

from ltlrl.bench.experiments import PAPER_PROTOCOL, SHAPING_SCALE, RunSpec

__all__ = ["OPTIMAL_BUDGET", "machine_info", "run_spec", "versions"]

log = logging.getLogger(__name__)

#: The planner is asked for the optimum only when the product has at most this many states.
OPTIMAL_BUDGET = 400_000_000


def _read(path: str) -> str:
    try:
        return Path(path).read_text()
    except OSError:
        return ""


def machine_info() -> dict[str, Any]:
    """CPU model, cores, memory and GPU presence of this machine (Linux /proc; best effort elsewhere).

    Examples
    --------
    >>> sorted(machine_info())
    ['cores', 'cpu', 'gpu', 'memory_gib', 'os']
    """
    cpu = next(
        (
            line.split(":", 1)[1].strip()
            for line in _read("/proc/cpuinfo").splitlines()
            if line.startswith("model name")
        ),
        platform.processor() or platform.machine(),
    )
    mem_kb = next(
        (
            int(line.split()[1])
            for line in _read("/proc/meminfo").splitlines()
            if line.startswith("MemTotal:")
        ),
        0,
    )
    gpu = "NVIDIA (nvidia-smi found)" if shutil.which("nvidia-smi") else "none"
    return {
        "cpu": cpu,
        "cores": os.cpu_count() or 1,
        "memory_gib": round(mem_kb / 2**20, 1),
        "gpu": gpu,
        "os": f"{platform.system()} {platform.release()}",
    }


def versions() -> dict[str, str]:
    """Versions of Python, numpy and ltlrl.

    Examples
    --------
    >>> sorted(versions())
    ['ltlrl', 'numpy', 'python']
    """
    import numpy

    from ltlrl import __version__

    return {"python": platform.python_version(), "numpy": numpy.__version__, "ltlrl": __version__}


def _reset_peak() -> None:
    """Reset this process's peak resident set size (Linux: write 5 to /proc/self/clear_refs)."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
    except OSError:
        pass


def _peak_mb() -> float:
    """Peak resident set size since the last :func:`_reset_peak` (falls back to ru_maxrss), in MiB."""
    for line in _read("/proc/self/status").splitlines():
        if line.startswith("VmHWM:"):
            return round(int(line.split()[1]) / 1024, 1)
    return round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)


def _resolve(spec: RunSpec) -> str:
    p = Path(spec.scenario)
    return str(p if p.is_absolute() else Path(spec.root or Path.cwd()) / p)


@functools.cache
def _load(path: str) -> Any:
    from ltlrl.envs import load_scenario

    return load_scenario(path)


@functools.cache
def _optimal(path: str) -> tuple[int, int] | None:
    from ltlrl.plan import optimal_cost

    return optimal_cost(_load(path), budget_states=OPTIMAL_BUDGET)


def _config(spec: RunSpec, scenario: Any) -> Any:
    cfg = scenario.learning
    changes: dict[str, Any] = {"use_options": spec.variant == "options"}
    if spec.protocol == "paper":
        changes |= PAPER_PROTOCOL
        if spec.fixed_steps is not None:
            changes["fixed_steps"] = spec.fixed_steps
    if spec.shaping is not None:
        changes["shaping"] = spec.shaping
        changes["shaping_scale"] = SHAPING_SCALE[spec.shaping]
    return cfg.replace(**changes)


def _base_row(spec: RunSpec) -> dict[str, Any]:
    return {
        "experiment": spec.experiment,
        "kind": spec.kind,
        "scenario_file": spec.scenario,
        "scenario": Path(spec.scenario).stem,
        "variant": spec.variant,
        "shaping": spec.shaping,
        "protocol": spec.protocol,
        "seed": spec.seed,
        "wall_s": None,
        "env_steps": None,
        "first_certified_step": None,
        "plan_cost": None,
        "optimal_cost": None,
        "verdict": None,
        "error": None,
    }


def _learn_row(spec: RunSpec, row: dict[str, Any]) -> None:
    from ltlrl.learning import learn
    from ltlrl.verify import verify_policy

    scenario = _load(_resolve(spec))
    cfg = _config(spec, scenario)
    optimal = _optimal(_resolve(spec))
    _reset_peak()
    t0, c0 = time.perf_counter(), time.process_time()
    res = learn(scenario, config=cfg, seed=spec.seed)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    peak = _peak_mb()
    t1 = time.perf_counter()
    cert = verify_policy(scenario, res.policy)
    row.update(
        {
            "wall_s": round(wall, 4),
            "cpu_s": round(cpu, 4),
            "env_steps": res.stats.env_steps,
            "first_certified_step": res.first_certified_step,
            "plan_cost": list(cert.plan_cost) if cert.plan_cost else None,
            "optimal_cost": list(optimal) if optimal else None,
            "verdict": cert.verdict,
            "learner_certified": res.certified,
            "verify_s": round(time.perf_counter() - t1, 4),
            "agents": res.model.get("agents"),
            "cells": res.model.get("cells"),
            "joint_states": res.model.get("joint_states"),
            "product_states": res.model.get("product_states"),
            "joint_options": res.model.get("joint_options"),
            "automaton_states": res.model.get("automaton_states"),
            "product_states_visited": res.stats.product_states,
            "q_bytes": res.stats.q_bytes,
            "peak_rss_mb": peak,
            "config": {
                k: v
                for k, v in cfg.to_dict().items()
                if k
                in (
                    "fixed_steps",
                    "max_steps",
                    "batch_size",
                    "gamma",
                    "shaping",
                    "shaping_scale",
                    "use_options",
                    "update_every",
                    "check_every",
                )
            },
        }
    )


def _plan_row(spec: RunSpec, row: dict[str, Any]) -> None:
    from ltlrl.envs import GridWorld
    from ltlrl.plan import plan
    from ltlrl.verify import verify_policy

    scenario = _load(_resolve(spec))
    _reset_peak()
    c0 = time.process_time()
    res = plan(scenario, max_product_states=OPTIMAL_BUDGET)
    cpu = time.process_time() - c0
    peak = _peak_mb()
    world = GridWorld.from_scenario(scenario)
    verdict = verify_policy(scenario, res.policy()).verdict if res.feasible else "infeasible"
    row.update(
        {
            "wall_s": round(res.seconds, 4),
            "cpu_s": round(cpu, 4),
            "plan_cost": list(res.cost) if res.cost else None,
            "optimal_cost": list(res.cost) if res.cost else None,
            "verdict": verdict,
            "agents": world.n_agents,
            "cells": world.n_cells,
            "joint_states": world.n_joint,
            "product_states": res.product_size,
            "automaton_states": res.automaton.n_states,
            "product_states_visited": res.product_states,
            "peak_rss_mb": peak,
        }
    )


def _peer_row(spec: RunSpec, row: dict[str, Any]) -> None:
    peer = dict(spec.peer)
    script = Path(str(peer["script"]))
    if not script.is_absolute():
        script = Path(spec.root or Path.cwd()) / script
    cmd = [
        str(peer["python"]),
        str(script),
        "--grid",
        json.dumps(peer["grid"]),
        "--seeds",
        str(spec.seed),
        *[str(a) for a in peer.get("args", ())],
    ]
    proc = subprocess.run(
        cmd, check=False, timeout=float(peer.get("timeout", 3600)), capture_output=True, text=True
    )
    if proc.returncode != 0:
        tail = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise RuntimeError(f"peer exited with {proc.returncode}: {tail}")
    line = next(ln for ln in reversed(proc.stdout.splitlines()) if ln.startswith("{"))
    out = json.loads(line)
    success = bool(out["success"])
    row.update(
        {
            "wall_s": out["wall_s"],
            "cpu_s": out.get("cpu_s"),
            "env_steps": out["env_steps"],
            "verdict": "success" if success else "failure",
            "success_rate": out["success_rate"],
            "path_length": out["path_length"],
            "shortest_path": out["shortest_path"],
            "q_states": out.get("q_states"),
            "peer_settings": out.get("settings"),
            "peer_version": out.get("lcrl_version"),
            "peer_command": [str(peer["python"]), str(peer["script"]), "--grid", "<grid JSON>", *cmd[4:]],
        }
    )


def run_spec(spec: RunSpec) -> dict[str, Any]:
    """Run one benchmark run and return its raw result row (errors are recorded in the row, not raised).

    Row fields: ``experiment, kind, scenario, scenario_file, variant, shaping, protocol, seed, wall_s,
    env_steps, first_certified_step, plan_cost, optimal_cost, verdict, error, versions, machine`` and
    kind-specific ones (joint state counts, peak memory, the peer's success rate and path length).
    ``verdict`` is the verifier's (``"certified"``/``"violated"``) for learned policies, ``"certified"`` for
    the planner's policy, ``"success"``/``"failure"`` for the peer.
    """
    row = _base_row(spec)
    try:
        if spec.kind == "learn":
            _learn_row(spec, row)
        elif spec.kind == "plan":
            _plan_row(spec, row)
        elif spec.kind == "lcrl":
            _peer_row(spec, row)
        else:
            raise ValueError(f"unknown run kind {spec.kind!r}")
    except KeyboardInterrupt:  # pragma: no cover - interactive
        raise
    except Exception as exc:  # a failed run is a result too; the harness reports it
        log.warning("run %s failed: %s", spec.label(), exc)
        row["verdict"] = "error"
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["versions"] = versions()
    row["machine"] = machine_info()
    return row
