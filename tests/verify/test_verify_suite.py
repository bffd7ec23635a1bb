"""The verification suite: each golden case gives its expected verdict with every backend; files current."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"_suite_{name}", ROOT / "verify" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


run_suite = _load("run_suite")
make_cases = _load("make_cases")


def test_every_case_passes_with_every_backend() -> None:
    results = run_suite.run_suite(storm=False)
    names = {r.case for r in results}
    assert len(names) >= 20
    bad = [f"{r.case} [{r.backend}]: {'; '.join(r.problems)}" for r in results if not r.ok]
    assert not bad, "\n".join(bad)
    # both verdicts and every kind of wrong policy are represented
    assert {r.expected for r in results} == {"certified", "violated"}
    for needed in (
        "enters_obstacle",
        "collide",
        "loops_before_goal",
        "one_goal",
        "wrong_order",
        "never_returns",
        "incomplete",
    ):
        assert any(needed in n for n in names), needed


def test_runner_exit_code_and_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert run_suite.main(["--no-storm"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("| case | backend | verdict |") and "checks passed" in out


def test_runner_reports_a_wrong_expectation(tmp_path: Path) -> None:
    src = ROOT / "verify" / "cases" / "tiny_ok"
    d = tmp_path / "tiny_ok"
    d.mkdir()
    for f in ("scenario.toml", "policy.json"):
        (d / f).write_bytes((src / f).read_bytes())
    (d / "expected.json").write_text('{"verdict": "violated", "kind": "task"}', encoding="utf-8")
    results = run_suite.run_suite(tmp_path, storm=False)
    assert results and not results[0].ok
    assert "verdict certified, expected violated" in results[0].problems[0]


def test_case_files_are_up_to_date(tmp_path: Path) -> None:
    make_cases.write_cases(tmp_path)
    for d in sorted(tmp_path.iterdir()):
        generated = "bfs_policy" in (d / "policy.json").read_text(encoding="utf-8")
        for f in sorted(d.iterdir()):
            shipped = ROOT / "verify" / "cases" / d.name / f.name
            assert shipped.is_file(), f"missing {shipped}; run python verify/make_cases.py"
            if generated and f.name == "policy.json":
                continue  # made by a search over the translator's automaton: may change with it
            assert shipped.read_bytes() == f.read_bytes(), f"{shipped} is stale: python verify/make_cases.py"


def test_storm_agrees_where_installed() -> None:
    pytest.importorskip("stormpy")
    cases = ROOT / "verify" / "cases"
    for name in ("tiny_ok", "two_swap", "patrol_never_returns", "corridor_slip_violated", "walled_slip_ok"):
        r = run_suite.check_case(cases / name, "builtin", storm=True)
        assert r.ok, (name, r.problems)
        assert r.storm is not None
    # "certified" on a chain means every path; almost-sure satisfaction is weaker
    r = run_suite.check_case(cases / "corridor_slip_violated", "builtin", storm=True)
    assert r.verdict == "violated" and r.storm == pytest.approx(1.0)
