"""The run directory of ``ltlrl learn``: scenario copy, policy.json, run.json and plots, written atomically.

Assembled here, one floor above ``ltlrl.learning``, ``ltlrl.plan`` and ``ltlrl.render`` (which it draws on),
so the learner knows neither the planner nor the renderers.

Every file is first written into a temporary sibling folder (``.NAME.ltlrl-tmp-PID-XXXXXXXX`` next to
the target); the folder is renamed into place only when all files are complete. A crash or ``kill -9``
while writing leaves no run directory at all (never a half-written one), and the next run into the same
place removes the stale temporary folder. Without ``force`` an existing run directory is never replaced:
the final rename itself refuses a non-empty target, so of two processes racing for one ``--out`` exactly
one wins (the other's run is kept under a fresh name and reported). With ``force`` the old run is swapped
out only at that final rename.

Ctrl-C while writing (see ``ltlrl._interrupts``): the essential files (scenario.toml, policy.json,
run.json) are always completed; the optional parts (pictures, the planner's optimal cost) are skipped
once an interrupt has arrived, and run.json then says ``"interrupted": true``. A picture that cannot be
drawn (full disk, a renderer failure) is skipped with a warning instead of losing the learned policy.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import logging
import os
import platform
import shutil
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltlrl import _interrupts
from ltlrl._io import (
    atomic_write_json,
    atomic_write_text,
    check_output_dir,
    clean_stale_temps,
    make_temp_dir,
    os_reason,
    publish_dir,
)
from ltlrl.errors import LtlrlError, OutputError, RunDirError
from ltlrl.policy import write_policy

if TYPE_CHECKING:
    from ltlrl.learning.lcgmql import LearnResult

__all__ = ["RUN_SCHEMA", "assemble_run_dir", "check_run_dir", "optimal_cost_within", "optimum_fields",
           "run_json", "write_run"]

log = logging.getLogger(__name__)

#: Schema tag of run.json.
RUN_SCHEMA = "ltlrl.run/1"


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("ltlrl", "numpy", "networkx", "matplotlib"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            continue
    return out


def optimal_cost_within(scenario: Any, budget_states: int,
                        seconds: float | None = None) -> tuple[int, int] | None:
    """The exact planner's optimal ``(prefix, cycle)`` when the product fits ``budget_states`` and the search
    ``seconds`` CPU seconds (else None)."""
    if budget_states <= 0 or (seconds is not None and seconds <= 0):
        return None
    try:
        from ltlrl.plan import optimal_cost
    except ImportError:  # pragma: no cover - the planner ships with ltlrl
        return None
    try:
        return optimal_cost(scenario, budget_states=budget_states, seconds=seconds)
    except (LtlrlError, MemoryError) as exc:
        log.info("optimal cost not computed: %s", exc)
        return None


def optimum_fields(scenario: Any, config: Any, plan_cost: tuple[int, int] | None) -> dict[str, Any]:
    """run.json's optimum fields: ``optimal_cost`` (``{prefix, cycle}`` or null), ``optimum`` (``{"status",
    "reason", "seconds"}``: ``optimal``, ``infeasible``, ``too large``, ``out of time`` or ``off``) and,
    when the optimum is not available, ``lower_bound`` (``{"cost", "method", "exact", "seconds"}``) and
    ``cost_over_lower_bound`` (the learned plan's ``prefix + cycle`` over the bound, or null)."""
    out: dict[str, Any] = {"optimal_cost": None}
    if config.optimal_budget <= 0 or config.optimal_seconds == 0:
        out["optimum"] = {"status": "off", "seconds": 0.0,
                          "reason": "turned off (optimal_budget = 0 or optimal_seconds = 0)"}
        return out
    from ltlrl.plan import lower_bound, optimum
    from ltlrl.plan.bounds import TEAM_STATES

    try:
        opt = optimum(scenario, budget_states=config.optimal_budget, seconds=config.optimal_seconds)
    except (LtlrlError, MemoryError) as exc:  # e.g. a backend problem: the run is complete without it
        out["optimum"] = {"status": "error", "reason": str(exc), "seconds": 0.0}
        return out
    reason = opt.reason
    if opt.status == "too large":
        reason += " (optimal_budget)"
    elif opt.status == "out of time":
        reason += " (optimal_seconds)"
    out["optimum"] = {"status": opt.status, "reason": reason, "seconds": round(opt.seconds, 4)}
    if opt.cost is not None:
        out["optimal_cost"] = {"prefix": opt.cost[0], "cycle": opt.cost[1]}
        return out
    # the deterministic bound (each robot alone, then pairs), within the same time; the whole team only
    # when it was not the search that just ran out of time, and never over the state budget
    n = len(scenario.agents)
    lb = lower_bound(scenario, seconds=config.optimal_seconds,
                     team_states=min(TEAM_STATES, config.optimal_budget),
                     max_team=min(2, n - 1) if opt.status == "out of time" else 2)
    out["lower_bound"] = {"cost": lb.cost if lb.feasible else None, "method": lb.method, "exact": lb.exact,
                          "seconds": round(lb.seconds, 4)}
    out["cost_over_lower_bound"] = (round(sum(plan_cost) / lb.cost, 4)
                                    if plan_cost is not None and lb.feasible else None)
    return out


def probability_fields(scenario: Any, config: Any) -> dict[str, Any]:
    """run.json's optimum fields for the probability objective: ``optimal_probability`` (the slippery
    planner's ``Pmax``, or null) and ``optimum`` (``{"status", "reason", "seconds"}``)."""
    import time

    out: dict[str, Any] = {"optimal_cost": None, "optimal_probability": None}
    if config.optimal_budget <= 0 or config.optimal_seconds == 0:
        out["optimum"] = {"status": "off", "seconds": 0.0,
                          "reason": "turned off (optimal_budget = 0 or optimal_seconds = 0)"}
        return out
    from ltlrl.plan import optimal_probability

    t0 = time.process_time()
    try:
        p = optimal_probability(scenario, budget_states=config.optimal_budget)
    except (LtlrlError, MemoryError) as exc:
        out["optimum"] = {"status": "error", "reason": str(exc), "seconds": 0.0}
        return out
    seconds = round(time.process_time() - t0, 4)
    if p is None:
        out["optimum"] = {"status": "too large", "seconds": seconds,
                          "reason": "the product is over the budget (optimal_budget)"}
        return out
    out["optimal_probability"] = p
    out["optimum"] = {"status": "optimal" if p > 0 else "infeasible", "seconds": seconds,
                      "reason": "" if p > 0 else "Pmax = 0: no policy satisfies the task with positive "
                                                 "probability"}
    return out


def run_json(scenario: Any, result: LearnResult, *, optimal: tuple[int, int] | None = None,
             files: list[str] | None = None, optimum: dict[str, Any] | None = None) -> dict[str, Any]:
    """The content of run.json (schema ``ltlrl.run/1``, documented in docs/learning.md).

    ``optimum``: the fields of :func:`optimum_fields` (they replace ``optimal``)."""
    st = result.stats
    cost = result.plan_cost
    out = {
        "schema": RUN_SCHEMA,
        "scenario": {"name": scenario.name, "sha256": scenario.sha256, "task": scenario.task,
                     "source": str(scenario.path) if scenario.path is not None else None},
        "seed": result.seed,
        "settings": result.config.to_dict(),
        "versions": _versions(),
        "model": result.model,
        "env_steps": st.env_steps,
        "updates": st.updates,
        "episodes": st.episodes,
        "wall_seconds": round(st.wall_seconds, 4),
        "cpu_seconds": round(st.cpu_seconds, 4),
        "steps_per_second": round(st.steps_per_second, 1),
        "checks": st.checks,
        "rejected_transitions": st.rejected,
        "product_states_visited": st.product_states,
        "q_table_bytes": st.q_bytes,
        "first_certified_step": result.first_certified_step,
        "first_certified_seconds": (None if result.first_certified_seconds is None
                                    else round(result.first_certified_seconds, 4)),
        "certified_by_learner": result.certified,
        "check_failure": result.reason or None,
        "plan_cost": None if cost is None else {"prefix": cost[0], "cycle": cost[1]},
        "optimal_cost": None if optimal is None else {"prefix": optimal[0], "cycle": optimal[1]},
        "objective": result.objective,
        "stop_reason": result.stop_reason,
        "learned_lower_bound": result.lower_bound,
        "proven_optimal": result.proven_optimal,
        "improvements": [h.to_dict() for h in result.history],
        "lower_bound_history": [{"env_step": s, "bound": b} for s, b in result.bound_history],
        "interrupted": result.interrupted,
        "curve": result.curve.summary(),
        "files": files or [],
        "finished_at": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }
    if result.probability is not None:
        out["probability"] = result.probability
        out["slip"] = scenario.slip
        out["probability_check"] = result.slip_info
    if optimum is not None:
        out.update(optimum)
    return out


def check_run_dir(run_dir: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Validate an output folder before the work: it may not exist, be empty, or (with ``force``) be replaced.

    Also removes stale temporary siblings left by an earlier run into the same place that was killed.
    A symlink stands for the folder it points to (returned): the run directory is assembled there.

    Raises
    ------
    RunDirError
        When it is a file, non-empty without ``force``, or cannot be created (the reason is named).
    """
    target = Path(run_dir)
    shown = repr(str(target))
    if os.path.islink(target):  # a symlink (also a dangling one): the folder it names is the run dir,
        target = Path(os.path.realpath(target))  # and the link stays (a rename onto it would fail)
    clean_stale_temps(target)
    try:
        st = os.stat(target)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise RunDirError(f"--out {shown}: {os_reason(exc, target)}") from None
    if st is not None:
        if not target.is_dir():
            raise RunDirError(f"--out {shown} exists and is not a directory")
        try:
            nonempty = any(target.iterdir())
        except OSError as exc:
            raise RunDirError(f"--out {shown}: cannot list it: {os_reason(exc, target)}") from None
        if nonempty and not force:
            raise RunDirError(f"--out {shown} is not empty; choose a new folder or pass --force to "
                              f"replace it")
    try:
        check_output_dir(target.absolute().parent)
    except OutputError as exc:
        raise RunDirError(f"cannot write the run directory {shown}: {exc.reason}") from None
    return target


def _keep_aside(tmp: Path, target: Path) -> Path:
    """Rename the complete ``tmp`` to the first free ``NAME-2``, ``NAME-3``, ... next to ``target``."""
    for k in range(2, 10_000):
        alt = target.with_name(f"{target.name}-{k}")
        try:
            os.rename(tmp, alt)
            return alt
        except OSError as exc:
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST, errno.ENOTDIR):
                raise
    raise RunDirError(f"no free name next to {str(target)!r} to keep this run")  # pragma: no cover


def assemble_run_dir(run_dir: str | os.PathLike[str], write: Callable[[Path], None], *,
                     force: bool = False) -> Path:
    """Create the folder ``run_dir`` atomically: ``write(tmp)`` fills a temporary sibling, then a rename.

    The mechanics shared by ``ltlrl learn`` and ``ltlrl plan --out``: SIGINT is held while the folder is
    published; any failure (``OSError`` included) removes the temporary folder; without ``force`` a
    run directory that appeared meanwhile is never replaced (this one is kept as ``NAME-2`` and a
    :class:`RunDirError` says so).

    Raises
    ------
    RunDirError
        When ``run_dir`` cannot be used (see :func:`check_run_dir`) or was taken meanwhile.
    OutputError
        When a file cannot be written (full disk, ...), naming it and the reason.
    """
    target = check_run_dir(run_dir, force=force)
    with _interrupts.deferred():
        tmp = make_temp_dir(target)
    try:
        try:
            write(tmp)
        except OutputError as exc:  # name the run directory, not the temporary folder it is assembled in
            raise OutputError(f"cannot write the run directory {str(target)!r}: {exc.reason}; nothing was "
                              f"saved", path=str(target), reason=exc.reason) from None
        with _interrupts.deferred():
            _publish_modes(tmp)
            try:
                publish_dir(tmp, target, replace=force)
            except FileExistsError:
                alt = _keep_aside(tmp, target)
                raise RunDirError(
                    f"--out {str(target)!r} was created by another process meanwhile and is not replaced "
                    f"without --force; this run was saved to {str(alt)!r} instead") from None
    except BaseException:
        with contextlib.suppress(OSError):
            shutil.rmtree(tmp)
        raise
    return target


def _draw_curve(tmp: Path, scenario: Any, result: LearnResult) -> list[str]:
    from ltlrl.render.curve import draw_curve

    try:
        draw_curve(result.curve, tmp / "curve.png", title=f"{scenario.name}: learning curve",
                   certified_at=result.first_certified_step, improvements=result.history,
                   end_step=result.stats.env_steps, bounds=result.bound_history)
    except ImportError as exc:  # matplotlib missing: the run dir is complete without pictures
        log.warning("pictures skipped: %s", exc)
        return []
    return ["curve.png"]


def _draw_plan(tmp: Path, scenario: Any, result: LearnResult) -> list[str]:
    if not result.plan_steps:
        return []
    from ltlrl.envs import GridWorld
    from ltlrl.render.grid import draw_plan

    world = GridWorld.from_scenario(scenario, use_options=result.config.use_options)
    cost = result.plan_cost
    title = (f"{scenario.name}: learned plan" +
             (f" (prefix {cost[0]}, cycle {cost[1]})" if cost is not None else ""))
    marks: list[Any] = []
    if result.probability is not None:
        from ltlrl.render.grid import slip_marks

        world = GridWorld.from_scenario(scenario, use_options=False)
        title = f"{scenario.name}: learned policy, most likely run (P = {result.probability:.4g})"
        marks = slip_marks(result.slip_info.get("risk", ()))
    try:
        draw_plan(world, result.plan_steps, tmp / "plan.png", title=title, loop_start=result.plan_loop_start,
                  marks=marks)
    except ImportError as exc:
        log.warning("plan.png skipped: %s", exc)
        return []
    return ["plan.png"]


def _publish_modes(folder: Path) -> None:
    """Temporary folders are private (0700); give the run dir and its files the usual umask modes."""
    umask = os.umask(0)
    os.umask(umask)
    for f in folder.iterdir():
        os.chmod(f, 0o666 & ~umask)
    os.chmod(folder, 0o777 & ~umask)


def _optional(name: str, step: Callable[[], Any], state: dict[str, Any]) -> Any:
    """Run an optional part of the write phase; skipped after an interrupt, failures only warn."""
    if state["interrupted"] or _interrupts.count():
        state["interrupted"] = True
        state["skipped"].append(name)
        return None
    try:
        return step()
    except KeyboardInterrupt:
        state["interrupted"] = True
        state["skipped"].append(name)
    except OutputError as exc:
        log.warning("%s skipped: %s", name, exc.reason)
        state["skipped"].append(name)
    except OSError as exc:
        log.warning("%s skipped: %s", name, os_reason(exc, exc.filename))
        state["skipped"].append(name)
    except LtlrlError as exc:  # e.g. a grid too large to draw
        log.warning("%s skipped: %s", name, exc)
        state["skipped"].append(name)
    except Exception as exc:  # a failing renderer must not lose the learned policy
        if _interrupts.count():  # the interrupt, swallowed by a library and turned into another error
            state["interrupted"] = True
            state["skipped"].append(name)
            return None
        log.warning("%s skipped: internal error, please report: %s: %s", name, type(exc).__name__, exc)
        state["skipped"].append(name)
    finally:
        if _interrupts.count():  # also an interrupt that some library swallowed
            state["interrupted"] = True
    return None


def write_run(run_dir: str | os.PathLike[str], scenario: Any, result: LearnResult, *, force: bool = False,
              optimal: bool = True, plots: bool = True) -> Path:
    """Write the run directory (scenario.toml, policy.json, run.json, curve.png, plan.png) atomically.

    Parameters
    ----------
    run_dir : path
        The folder to create. It may exist only when empty, or with ``force`` (then it is replaced).
    scenario : Scenario
    result : LearnResult
    force : bool
        Replace a non-empty ``run_dir``.
    optimal : bool
        Record the exact planner's optimal cost when the product has at most
        ``result.config.optimal_budget`` states and the planner finds it within
        ``result.config.optimal_seconds`` CPU seconds; else why not, and a lower bound
        (:func:`optimum_fields`).
    plots : bool
        Draw curve.png and plan.png (needs matplotlib; skipped with a warning when missing).

    Returns
    -------
    Path
        The run directory.

    Raises
    ------
    RunDirError
        See :func:`check_run_dir` and :func:`assemble_run_dir`.
    OutputError
        When an essential file cannot be written (e.g. a full disk); nothing is left behind then.
    """
    state: dict[str, Any] = {"interrupted": bool(result.interrupted), "skipped": []}

    def write(tmp: Path) -> None:
        with _interrupts.deferred():
            atomic_write_text(tmp / "scenario.toml", scenario.text)
            write_policy(tmp / "policy.json", result.policy)
        if _interrupts.count():
            state["interrupted"] = True
        files = ["scenario.toml", "policy.json", "run.json"]
        if plots:
            files += _optional("curve.png", lambda: _draw_curve(tmp, scenario, result), state) or []
            files += _optional("plan.png", lambda: _draw_plan(tmp, scenario, result), state) or []
        off = {"optimal_cost": None, "optimum": {"status": "off", "reason": "not asked", "seconds": 0.0}}
        if result.probability is not None:
            opt = _optional("the maximal probability", lambda: probability_fields(scenario, result.config),
                            state) if optimal else {**off, "optimal_probability": None}
        else:
            opt = _optional("the optimal cost", lambda: optimum_fields(
                scenario, result.config, result.plan_cost), state) if optimal else off
        if opt is None:  # interrupted (or failed) before or while the planner ran
            opt = {"optimal_cost": None, "optimum": {"status": "off", "seconds": 0.0,
                                                     "reason": "skipped: interrupted" if state["interrupted"]
                                                     else "skipped: the planner failed"}}
        with _interrupts.deferred():
            data = run_json(scenario, result, optimum=opt, files=sorted(files))
            if state["interrupted"]:
                data["interrupted"] = True
            atomic_write_json(tmp / "run.json", data)  # nan/inf become null: always valid JSON

    with _interrupts.managed():
        return assemble_run_dir(run_dir, write, force=force)
