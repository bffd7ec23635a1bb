"""Regression: a swap on the step that closes the loop (issue #14; was an IndexError in ``_Runs.steps``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ltlrl.automata import BuchiAutomaton
from ltlrl.cli import main
from ltlrl.envs import parse_scenario
from ltlrl.ltl import TRUE, evaluate
from ltlrl.policy import Policy, write_policy
from ltlrl.verify import verify_policy

SCENARIO = (
    'name = "swap_loop"\ntask = "G !obs"\nmap = ["12", ".."]\n[[agents]]\nname = "r1"\n'
    '[[agents]]\nname = "r2"\n'
)
PRIM = ("up", "down", "left", "right", "stay")
IDLE = (None, None)
#: r1 walks round the square while r2 waits, then the two swap straight back into the start state.
DECISIONS = {
    (((0, 0), (0, 1)), 0, IDLE): ("down", "stay"),
    (((1, 0), (0, 1)), 0, IDLE): ("right", "left"),
    (((1, 1), (0, 0)), 0, IDLE): ("up", "stay"),
    (((0, 1), (0, 0)), 0, IDLE): ("left", "right"),
}


def _case() -> tuple[object, Policy]:
    sc = parse_scenario(SCENARIO)
    memoryless = BuchiAutomaton((), 1, 0, frozenset({0}), ((0, TRUE, 0),))
    return sc, Policy(sc.sha256, sc.task, ("r1", "r2"), (PRIM, PRIM), memoryless, DECISIONS)


def test_swap_closing_the_loop_is_a_counterexample() -> None:
    sc, policy = _case()
    cert = verify_policy(sc, policy, backend="builtin")  # type: ignore[arg-type]
    cex = cert.counterexample
    assert cert.verdict == "violated" and cex is not None and cex.kind == "invariant"
    assert cex.at == 4 and "swap cells (0, 1) and (0, 0)" in cex.reason
    assert [s.t for s in cex.steps] == list(range(len(cex.steps)))
    # the printed lasso is the run's word: the swap back to the start is the loop's last letter
    prefix, cycle = cex.word()
    assert "collision" in cycle[-1]
    assert evaluate(sc.formula, prefix, cycle)  # G !obs holds: only the invariant fails


def test_cli_exit_1_not_a_traceback(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _sc, policy = _case()
    (tmp_path / "scenario.toml").write_text(SCENARIO, encoding="utf-8")
    write_policy(tmp_path / "policy.json", policy)
    assert main(["verify", str(tmp_path)]) == 1
    out, err = capsys.readouterr()
    assert out.startswith("violated: t=4: agents r1 and r2 swap cells") and not err


def test_uncaught_error_is_exit_3_please_report(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import ltlrl.verify

    def boom(*_a: object, **_k: object) -> None:
        raise IndexError("list index out of range")

    monkeypatch.setattr(ltlrl.verify, "verify_run", boom)
    assert main(["verify", str(tmp_path)]) == 3
    err = capsys.readouterr().err
    assert "internal error, please report" in err and "IndexError" in err and "Traceback" not in err
