"""``ltlrl verify --optimality``: the gap between a certified plan and the planner's optimum."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ltlrl.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_planned_policy_has_gap_zero(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    assert main(["plan", str(ROOT / "examples" / "reach_avoid_3x3.toml"), "--out", str(run)]) == 0
    capsys.readouterr()
    assert main(["verify", str(run), "--optimality", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)["optimality"]
    assert report["gap"] == 0
    assert report["optimal_cost"]["prefix"] >= 1


def test_summary_reports_optimum_and_gap(capsys: pytest.CaptureFixture[str]) -> None:
    case = ROOT / "verify" / "cases" / "tiny_ok"
    assert main(["verify", str(case), "--optimality"]) == 0
    out = capsys.readouterr().out
    assert "optimum: prefix" in out and "gap" in out
