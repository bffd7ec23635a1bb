"""The benchmark harness: `ltlrl bench --quick` produces well-formed rows and a report (no timing asserts)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ltlrl.bench import READING_END, READING_START, extract_reading, peer_grid, plan_runs
from ltlrl.cli import main
from ltlrl.envs import load_scenario

ROOT = Path(__file__).resolve().parent.parent

REQUIRED = {
    "experiment": str,
    "kind": str,
    "scenario": str,
    "variant": str,
    "seed": int,
    "verdict": str,
    "versions": dict,
    "machine": dict,
}
SECTIONS = (
    "## Machine and software",
    "## How to rerun",
    "## 1. Table 2.1, reproduced",
    "## 2. Shaping ablation",
    "## 3. The γ effect",
    "## 4. Scale: more agents",
    "## 5. Peer side by side: LCRL",
    "## Findings",
    "## Reading",
)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, Path, str, str]:
    out = tmp_path_factory.mktemp("bench")
    old = os.getcwd()
    env_old = os.environ.pop("LTLRL_LCRL_PYTHON", None)  # the peer must skip cleanly here
    os.chdir(ROOT)
    try:
        rc = main(["bench", "--quick", "--jobs", "2", "--out", str(out)])
    finally:
        os.chdir(old)
        if env_old is not None:
            os.environ["LTLRL_LCRL_PYTHON"] = env_old
    return rc, out, (out / "results.jsonl").read_text(), (out / "benchmarks.md").read_text()


def test_quick_rows_are_well_formed(quick_run: tuple[int, Path, str, str]) -> None:
    rc, _, raw, _ = quick_run
    assert rc == 0
    rows = [json.loads(line) for line in raw.splitlines()]
    assert len(rows) == len(
        plan_runs(quick=True, seeds=1, experiments=frozenset({"paper", "shaping", "scale", "peer"}))
    )
    for r in rows:
        for key, typ in REQUIRED.items():
            assert isinstance(r[key], typ), (key, r)
        assert r["error"] is None
        assert r["verdict"] in {"certified", "violated"}
        assert {"python", "numpy", "ltlrl"} <= set(r["versions"])
        assert {"cpu", "cores", "memory_gib"} <= set(r["machine"])
        if r["kind"] == "learn":
            assert r["env_steps"] > 0 and r["wall_s"] > 0 and r["cpu_s"] >= 0
            assert r["joint_states"] == r["cells"] ** r["agents"]
            if r["experiment"] == "paper":
                assert r["env_steps"] == r["config"]["fixed_steps"]
                assert r["config"]["gamma"] == 0.9 and r["config"]["batch_size"] == 32
        if r["verdict"] == "certified":
            # a certified plan is never cheaper than the exact planner's optimum
            assert r["optimal_cost"] is not None and r["plan_cost"] is not None
            assert sum(r["plan_cost"]) >= sum(r["optimal_cost"])
    kinds = {(r["experiment"], r["kind"]) for r in rows}
    assert {("paper", "learn"), ("scale", "plan"), ("peer", "learn")} <= kinds
    assert {r["shaping"] for r in rows if r["experiment"] == "paper"} == {"none", "paper", "potential"}
    assert not any(r["kind"] == "lcrl" for r in rows)


def test_quick_report_has_the_sections(quick_run: tuple[int, Path, str, str]) -> None:
    _, out, _, doc = quick_run
    for s in SECTIONS:
        assert s in doc, s
    assert "Quick run" in doc
    assert "LCRL peer was skipped" in doc
    assert READING_START in doc and READING_END in doc
    assert "| 3×3 | with options |" in doc
    assert (out / "meta.json").exists()


def test_report_only_keeps_the_reading(quick_run: tuple[int, Path, str, str]) -> None:
    _, out, _, doc = quick_run
    mine = "Hand-written: options help on the bigger grids."
    (out / "benchmarks.md").write_text(doc.replace(extract_reading(doc) or "", mine))
    assert main(["bench", "--quick", "--report-only", "--out", str(out), "--root", str(ROOT)]) == 0
    again = (out / "benchmarks.md").read_text()
    assert extract_reading(again) == mine
    assert again.count(READING_START) == 1


def test_bad_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--experiments", "papr"]) == 2
    assert "did you mean 'paper'" in capsys.readouterr().err
    assert main(["bench", "--report-only", "--out", str(tmp_path), "--root", str(ROOT)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["bench", "--root", str(tmp_path)]) == 2
    assert "not an ltlrl repository" in capsys.readouterr().err


def test_full_plan_covers_the_issue() -> None:
    runs = plan_runs(
        quick=False,
        seeds=5,
        experiments=frozenset({"paper", "shaping", "scale", "peer"}),
        lcrl_python="/x/python",
        peer_grids={f"examples/single_agent_{n}x{n}.toml": {} for n in (3, 5, 8, 12)},
    )
    paper = [r for r in runs if r.experiment == "paper"]
    assert len(paper) == 4 * 2 * 3 * 5  # grids x variants x shapings x seeds
    assert sum(r.experiment == "budget" for r in runs) == 4 * 2 * 5
    assert len({r.key for r in runs}) == len(runs)
    assert sum(r.kind == "lcrl" for r in runs) == 4 * 5
    assert {r.scenario for r in runs if r.kind == "plan"} >= {
        "examples/three_agents.toml",
        "bench/scenarios/four_agents.toml",
    }


def test_four_agent_scenario_loads() -> None:
    sc = load_scenario(ROOT / "bench" / "scenarios" / "four_agents.toml")
    assert len(sc.agents) == 4 and sc.grid.height == sc.grid.width == 6


def test_peer_grid_of_the_examples() -> None:
    g = peer_grid(load_scenario(ROOT / "examples" / "single_agent_12x12.toml"))
    assert g["shape"] == [12, 12] and g["start"] == [0, 0] and g["goal"] == [[11, 11]]
    assert [6, 11] not in g["obstacles"] and len(g["obstacles"]) == 11


LCRL_PYTHON = os.environ.get("LTLRL_LCRL_PYTHON")


@pytest.mark.skipif(not LCRL_PYTHON or not Path(LCRL_PYTHON).exists(), reason="LTLRL_LCRL_PYTHON not set")
def test_peer_script_runs_lcrl() -> None:
    g = peer_grid(load_scenario(ROOT / "examples" / "single_agent_3x3.toml"))
    proc = subprocess.run(
        [
            str(LCRL_PYTHON),
            str(ROOT / "bench" / "peer_lcrl.py"),
            "--grid",
            json.dumps(g),
            "--seeds",
            "0",
            "--episodes",
            "200",
            "--iterations",
            "200",
            "--tests",
            "5",
        ],
        check=True,
        timeout=300,
        capture_output=True,
        text=True,
    )
    row = json.loads(proc.stdout.splitlines()[-1])
    assert row["shortest_path"] == 4 and row["env_steps"] > 0
    assert 0.0 <= row["success_rate"] <= 1.0
    if row["success"]:
        assert row["path_length"] >= row["shortest_path"]


def test_run_all_script_help() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "run_all.py"), "--help"],
        check=False,
        timeout=120,
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert proc.returncode == 0 and "--quick" in proc.stdout


def test_report_survives_failed_runs(tmp_path: Path) -> None:
    from ltlrl.bench import make_figures, render_report

    bad = {"experiment": "paper", "kind": "learn", "scenario": "reach_avoid_5x5", "variant": "options",
           "shaping": "paper", "seed": 0, "verdict": "error", "error": "RuntimeError: boom"}
    rows = [bad, {**bad, "seed": 1}, {**bad, "experiment": "peer", "scenario": "single_agent_3x3"}]
    figs = make_figures(rows, tmp_path / "img")
    text = render_report(rows, meta={}, doc_path=tmp_path / "b.md", img_dir=tmp_path / "img", figures=figs)
    assert "RuntimeError: boom" in text and "| 5×5 | with options |" in text and "0/2" in text
