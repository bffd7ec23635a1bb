"""``--recheck`` of ``ltlrl verify`` and ``ltlrl show``: an old policy's decisions on an edited scenario."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ltlrl.errors import LtlrlError, RunDirError

__all__ = ["RECHECK_HELP", "recheck_from_args", "recheck_json"]

RECHECK_HELP = ("re-check the policy's decisions, unchanged, on an edited scenario given with --scenario "
                "(same agents and options; the map, regions, starts, task or slip may differ): prints what "
                "changed and what breaks. With RUN_DIR the policy is RUN_DIR/policy.json and the changes are "
                "against RUN_DIR/scenario.toml; else give --policy")


def recheck_from_args(run_dir: str | None, scenario: str | None, policy: str | None, *, backend: str,
                      invariants: list[str], max_states: int, quant: dict[str, Any] | None = None) -> Any:
    """The :class:`~ltlrl.verify.recheck.Recheck` the command-line arguments ask for (``quant``: the
    ``min_probability`` / ``notion`` / ``max_automaton_states`` of :func:`~ltlrl.verify.verify_policy`)."""
    from ltlrl.envs import load_scenario
    from ltlrl.policy import read_policy
    from ltlrl.verify.recheck import recheck_policy

    if scenario is None:
        raise LtlrlError("--recheck needs the edited scenario: --scenario EDITED.toml (with RUN_DIR or "
                         "--policy)")
    if run_dir is not None and policy is not None:
        raise LtlrlError("--recheck takes the policy from RUN_DIR or from --policy, not both")
    original = None
    if run_dir is not None:
        folder = Path(run_dir)
        missing = [f for f in ("scenario.toml", "policy.json") if not (folder / f).is_file()]
        if missing:
            raise RunDirError(f"{run_dir!r} is not a run directory: it lacks {' and '.join(missing)} "
                              f"(a run directory holds scenario.toml and policy.json, as written by "
                              f"'ltlrl learn' or 'ltlrl plan --out')")
        original = load_scenario(folder / "scenario.toml")
        policy_path = folder / "policy.json"
    elif policy is not None:
        policy_path = Path(policy)
    else:
        raise LtlrlError("--recheck needs the policy: a RUN_DIR, or --policy P.json")
    return recheck_policy(load_scenario(scenario), read_policy(policy_path), original=original,
                          backend=backend, invariants=invariants, max_states=max_states,
                          source=str(policy_path), **(quant or {}))


def recheck_json(result: Any) -> dict[str, Any]:
    """The ``recheck`` member of ``ltlrl verify --recheck --json``."""
    before = result.before
    return {
        "changes": list(result.changes),
        "dropped": list(result.dropped),
        "before": None if before is None else before.verdict,
        "diverges_at": result.diverges_at,
        "breaks": result.breaks,
    }
