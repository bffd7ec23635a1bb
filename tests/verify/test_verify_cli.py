"""``ltlrl verify`` in-process: exit codes, certificate JSON, pictures, one clear message per bad input."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from ltlrl._style import CYCLE
from ltlrl.cli import main
from ltlrl.render.graphviz import dot_available

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "verify" / "cases"


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["verify", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _copy(case: str, tmp_path: Path) -> Path:
    d = tmp_path / case
    shutil.copytree(CASES / case, d)
    return d


def test_certified_summary(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = _run(capsys, str(CASES / "tiny_ok"), "--backend", "builtin")
    assert code == 0 and not err
    assert out.startswith("certified: the policy satisfies F goal & G !obs")
    assert "plan cost: prefix 4 + cycle 1 = 5 steps" in out and "checked in" in out


def test_violation_prints_the_counterexample_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, str(CASES / "tiny_enters_obstacle"))
    assert code == 1
    assert out.startswith("violated: t=2: agent r1 enters obstacle at (1, 1)")
    assert "✗ 2  (1, 1)" in out and "then back to t=4, forever" in out


def test_json_certificate(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    cert_file = tmp_path / "out" / "certificate.json"
    code, out, _ = _run(capsys, str(CASES / "two_swap"), "--json", "--certificate", str(cert_file))
    assert code == 1
    obj = json.loads(out)
    assert obj == json.loads(cert_file.read_text(encoding="utf-8"))
    assert obj["schema"] == "ltlrl.certificate/2" and obj["verdict"] == "violated"
    for key in (
        "formula",
        "scenario_sha256",
        "policy_sha256",
        "backend",
        "automaton",
        "induced",
        "product",
        "checks",
        "witness",
        "counterexample",
        "plan_cost",
        "seconds",
    ):
        assert key in obj
    assert obj["checks"]["invariants"] == {"!collision": False, "!obs": True}
    assert obj["counterexample"]["kind"] == "invariant" and obj["counterexample"]["at"] == 2
    step = obj["counterexample"]["prefix"][0]
    assert set(step) == {"t", "positions", "options", "label", "automaton"}
    assert step["positions"] == [[0, 0], [0, 2]]


def test_scenario_and_policy_flags(capsys: pytest.CaptureFixture[str]) -> None:
    d = CASES / "patrol_ok"
    code, out, _ = _run(capsys, "--scenario", str(d / "scenario.toml"), "--policy", str(d / "policy.json"))
    assert code == 0 and out.startswith("certified")


def test_dot_svg_and_plan_picture(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    dot = tmp_path / "p.dot"
    png = tmp_path / "plan.png"
    args = [str(CASES / "two_ok"), "--dot", str(dot), "--plan-png", str(png)]
    svg = tmp_path / "product.svg"
    if dot_available():
        args += ["-o", str(svg)]
    code, _, err = _run(capsys, *args)
    assert code == 0, err
    text = dot.read_text(encoding="utf-8")
    assert text.startswith("digraph product {") and "peripheries=2" in text and CYCLE in text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    if dot_available():
        assert svg.read_text(encoding="utf-8").lstrip().startswith(("<?xml", "<svg"))


def test_extra_invariant(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, str(CASES / "tiny_ok"), "--invariant", "goal")
    assert code == 1
    assert "agent r1 enters region G at (2, 2) (forbidden: goal)" in out


BAD = [
    (["/nonexistent/run"], "is not a run directory"),
    ([], "missing RUN_DIR"),
    (["--scenario", "x.toml"], "missing --policy"),
    ([str(CASES / "tiny_ok"), "--policy", "p.json"], "not both"),
    (
        [str(CASES / "tiny_ok"), "--invariant", "gaol"],
        "invariant proposition 'gaol' is not defined by scenario tiny (did you mean 'goal'?)",
    ),
    ([str(CASES / "tiny_ok"), "--max-states", "0"], "--max-states must be a positive integer"),
    (
        [
            "--scenario",
            str(CASES / "two_ok" / "scenario.toml"),
            "--policy",
            str(CASES / "tiny_ok" / "policy.json"),
        ],
        "the policy was made for another scenario file",
    ),
]


@pytest.mark.parametrize(("argv", "message"), BAD, ids=[m for _, m in BAD])
def test_bad_input_exit_2(capsys: pytest.CaptureFixture[str], argv: list[str], message: str) -> None:
    code, out, err = _run(capsys, *argv)
    assert code == 2, (out, err)
    assert err.startswith("ltlrl verify: error: ") and message in err
    assert "Traceback" not in err and err.count("\n") <= 2


def test_bad_policy_files_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    d = _copy("tiny_ok", tmp_path)
    pol = json.loads((d / "policy.json").read_text(encoding="utf-8"))
    pol["decisions"][0]["choose"] = ["go_to(H)"]
    pol["options"] = [["up", "down", "left", "right", "stay", "go_to(H)"]]
    (d / "policy.json").write_text(json.dumps(pol), encoding="utf-8")
    code, _, err = _run(capsys, str(d))
    assert code == 2 and "agent r1 has no option 'go_to(H)' in the scenario (did you mean 'go_to(G)'?)" in err
    pol["options"] = [["up", "down", "left", "right", "stay"]]
    pol["decisions"][0]["choose"] = ["rigth"]
    (d / "policy.json").write_text(json.dumps(pol), encoding="utf-8")
    code, _, err = _run(capsys, str(d))
    assert (
        code == 2
        and "decisions[0].choose[0]: unknown option 'rigth' for agent r1 (did you mean 'right'?)" in err
    )
    pol["decisions"][0]["choose"] = ["right"]
    pol["decisions"][0]["positions"] = [[1, 1], [0, 0]]
    (d / "policy.json").write_text(json.dumps(pol), encoding="utf-8")
    code, _, err = _run(capsys, str(d))
    assert code == 2 and "decisions[0].positions: expected 1 [row, col] pair (one per agent), got 2" in err
    (d / "policy.json").unlink()
    code, _, err = _run(capsys, str(d))
    assert code == 2 and "lacks policy.json" in err


def test_formula_and_cell_mismatch(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    d = _copy("tiny_ok", tmp_path)
    pol = json.loads((d / "policy.json").read_text(encoding="utf-8"))
    pol["formula"] = "F goal"
    (d / "policy.json").write_text(json.dumps(pol), encoding="utf-8")
    code, _, err = _run(capsys, str(d))
    assert (
        code == 2 and "the policy was made for 'F goal', but the scenario's task is 'F goal & G !obs'" in err
    )
    pol["formula"] = "F goal & G !obs"
    pol["decisions"][0]["positions"] = [[7, 7]]
    (d / "policy.json").write_text(json.dumps(pol), encoding="utf-8")
    code, _, err = _run(capsys, str(d))
    assert code == 2 and "agent r1's cell [7, 7] is a wall or off the 3x3 grid" in err


def test_internal_inconsistency_exit_3(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import ltlrl.verify.check as check
    from ltlrl.automata import BuchiAutomaton
    from ltlrl.ltl import TRUE

    universal = BuchiAutomaton((), 1, 0, frozenset({0}), ((0, TRUE, 0),))
    real = check._translate.__wrapped__

    def broken(formula: object, backend: str) -> BuchiAutomaton:
        # a "translator" that accepts everything for ¬φ: both products then accept
        from ltlrl.ltl import Not

        return universal if isinstance(formula, Not) else real(formula, backend)

    monkeypatch.setattr(check, "_translate", broken)
    code, _, err = _run(capsys, str(CASES / "tiny_ok"))
    assert code == 3
    assert "INTERNAL INCONSISTENCY" in err and "F goal & G !obs" in err
