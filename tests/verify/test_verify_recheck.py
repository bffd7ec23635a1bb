"""``ltlrl verify RUN --scenario edited.toml --recheck``: an old policy's decisions on a changed world."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ltlrl.cli import main
from ltlrl.envs import load_scenario, parse_scenario
from ltlrl.policy import read_policy
from ltlrl.verify import verify_run
from ltlrl.verify.recheck import recheck_policy, scenario_changes

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "verify" / "cases"
TINY = CASES / "tiny_ok"


def _edit(tmp_path: Path, old: str, new: str, case: Path = TINY) -> Path:
    text = (case / "scenario.toml").read_text(encoding="utf-8")
    assert old in text
    out = tmp_path / "edited.toml"
    out.write_text(text.replace(old, new, 1), encoding="utf-8")
    return out


def _recheck(edited: Path, case: Path = TINY):  # type: ignore[no-untyped-def]
    return recheck_policy(load_scenario(edited), read_policy(case / "policy.json"),
                          original=load_scenario(case / "scenario.toml"), backend="builtin")


def test_an_obstacle_on_the_path_breaks_the_plan(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    edited = _edit(tmp_path, '"1..",', '"1.o",')
    r = _recheck(edited)
    assert r.changes == ("obstacle added at (0, 2)",) and r.dropped == ()
    assert r.before is not None and r.before.certified and not r.certificate.certified and r.breaks
    cex = r.certificate.counterexample
    assert cex is not None and cex.kind == "invariant" and cex.at == 2
    assert cex.reason == "t=2: agent r1 enters obstacle at (0, 2)"
    assert r.diverges_at is None  # the same cells as before: only now one of them is an obstacle
    assert main(["verify", str(TINY), "--scenario", str(edited), "--recheck"]) == 1
    out = capsys.readouterr().out
    assert out.startswith("recheck: the policy's decisions, unchanged, on the edited scenario")
    assert "changes: obstacle added at (0, 2)" in out and "before: certified (prefix 4 + cycle 1)" in out
    assert "now:    violated: t=2: agent r1 enters obstacle at (0, 2)" in out and "✗ 2" in out
    assert main(["verify", str(TINY), "--scenario", str(edited), "--recheck", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "violated" and data["recheck"] == {
        "changes": ["obstacle added at (0, 2)"], "dropped": [], "before": "certified", "diverges_at": None,
        "breaks": True}


def test_a_comment_changes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    edited = tmp_path / "commented.toml"
    text = (TINY / "scenario.toml").read_text(encoding="utf-8")
    edited.write_text(text + "# a comment\n", encoding="utf-8")
    assert main(["verify", "--scenario", str(edited), "--policy", str(TINY / "policy.json")]) == 2
    err = capsys.readouterr().err
    assert "made for another scenario file" in err and "--recheck" in err  # the way out is named
    assert main(["verify", str(TINY), "--scenario", str(edited), "--recheck"]) == 0
    out = capsys.readouterr().out
    assert "changes: none to the model (only the file's text differs)" in out
    assert "now:    certified (prefix 4 + cycle 1)" in out and "the run is the same as before" in out


def test_a_wall_drops_decisions_and_the_run_diverges(tmp_path: Path) -> None:
    r = _recheck(_edit(tmp_path, '"1..",', '"1.#",'))
    assert r.changes == ("wall added at (0, 2)",) and r.dropped == ("1 decision at (0, 2)",)
    assert not r.certificate.certified and r.certificate.counterexample.kind == "task"  # type: ignore[union-attr]
    assert r.diverges_at == 2  # the robot bumps into the wall and stays at (0, 1)


def test_moved_goal_start_and_task(tmp_path: Path) -> None:
    same = _recheck(_edit(tmp_path, '"..G",', '"..G",'))  # a control: an unchanged copy
    assert same.changes == () and same.certificate.certified
    moved = _recheck(_edit(tmp_path, '"1..",\n  ".o.",\n  "..G",', '"1..",\n  ".o.",\n  "G..",'))
    assert moved.changes == ("region G is at (2, 0) instead of (2, 2)",)
    assert "never reaches goal" in moved.certificate.counterexample.reason  # type: ignore[union-attr]
    start = _recheck(_edit(tmp_path, '"1..",\n  ".o.",', '"...",\n  "1o.",'))
    assert start.changes == ("r1 starts at (1, 0) instead of (0, 0)",)
    assert start.certificate.counterexample.kind == "incomplete"  # type: ignore[union-attr]
    assert start.diverges_at == 0
    task = _recheck(_edit(tmp_path, 'task = "F goal & G !obs"', 'task = "G !obs"'))
    assert task.changes == ("the task is 'G !obs' instead of 'F goal & G !obs'",)
    assert task.certificate.certified and task.certificate.formula == "G !obs"


def test_same_agents_and_options_are_required(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    renamed = tmp_path / "renamed.toml"
    renamed.write_text((TINY / "scenario.toml").read_text(encoding="utf-8").replace("r1", "bot"),
                       encoding="utf-8")
    assert main(["verify", str(TINY), "--scenario", str(renamed), "--recheck"]) == 2
    assert "--recheck keeps the agents: the policy is for ['r1']" in capsys.readouterr().err
    case = CASES / "tiny_options_ok"
    no_option = _edit(tmp_path, 'options = ["go_to(G)"]', "options = []", case=case)
    assert main(["verify", str(case), "--scenario", str(no_option), "--recheck"]) == 2
    err = capsys.readouterr().err
    assert "has no option 'go_to(G)'" in err and "Traceback" not in err


@pytest.mark.parametrize(("args", "message"), [
    ([str(TINY), "--recheck"], "--recheck needs the edited scenario"),
    (["--scenario", str(TINY / "scenario.toml"), "--recheck"], "--recheck needs the policy"),
    ([str(TINY), "--scenario", str(TINY / "scenario.toml"), "--policy", str(TINY / "policy.json"),
      "--recheck"], "not both"),
    ([str(CASES), "--scenario", str(TINY / "scenario.toml"), "--recheck"], "is not a run directory"),
    ([str(TINY), "--scenario", str(TINY / "scenario.toml")], "add --recheck"),
])
def test_bad_recheck_arguments(args: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_recheck_on_the_same_scenario_is_verify() -> None:
    """With nothing changed, a recheck agrees with the verifier on every golden case."""
    for case in sorted(p for p in CASES.iterdir() if (p / "policy.json").is_file()):
        sc = load_scenario(case / "scenario.toml")
        r = recheck_policy(sc, read_policy(case / "policy.json"), original=sc, backend="builtin")
        plain = verify_run(case, backend="builtin")
        assert (r.certificate.verdict, r.certificate.plan_cost) == (plain.verdict, plain.plan_cost), case.name
        assert r.changes == () and r.dropped == () and r.diverges_at is None, case.name
        assert r.certificate.counterexample == plain.counterexample, case.name


def test_scenario_changes_in_words() -> None:
    base = ('task = "F g"\nmap = ["1.G", "..."]\n[[agents]]\nname = "r1"\n'
            '[propositions]\ng = { region = "G" }\n')
    a = parse_scenario(base)
    b = parse_scenario(base.replace('"..."', '"#..", "..."').replace('task = "F g"', 'task = "G F g"\n'
                                                                      'slip = 0.1\nforbidden = []'))
    assert scenario_changes(a, b) == [
        "the grid is 3x3 instead of 2x3",
        "wall added at (1, 0)",
        "the task is 'G F g' instead of 'F g'",
        "the invariants are [] instead of ['collision', 'obs']",
        "slip is 0.1 instead of 0.0",
    ]
    c = parse_scenario(base.replace('g = { region = "G" }', 'g = { region = "G", agent = "r1" }'))
    assert scenario_changes(a, c) == ["proposition g changed"]


def test_show_a_recheck(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    from ltlrl.render.graphviz import dot_available

    if not dot_available():
        pytest.skip("Graphviz's dot is not installed")
    edited = _edit(tmp_path, '"1..",', '"1.o",')
    page = tmp_path / "what_if.html"
    assert main(["show", str(TINY), "--scenario", str(edited), "--recheck", "-o", str(page)]) == 0
    assert "the counterexample of tiny" in capsys.readouterr().out
    assert "t=2: agent r1 enters obstacle at (0, 2)" in page.read_text(encoding="utf-8")


@pytest.mark.parametrize(("flags", "code", "notion"), [
    ((), 1, "almost-surely"),  # slip > 0: the default asks for probability 1
    (("--min-probability", "0.9"), 0, "probability"),
    (("--min-probability", "0.99"), 1, "probability"),
    (("--surely",), 1, "surely"),
    (("--almost-surely",), 1, "almost-surely"),
])
def test_recheck_honours_the_threshold_and_the_notion(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flags: tuple[str, ...], code: int, notion: str
) -> None:
    case = CASES / "ledge_slip_likely"  # P(task and safe) = 1369/1407 ≈ 0.973
    edited = _edit(tmp_path, 'name = "ledge_slip"', 'name = "ledge_slip_edited"', case)
    argv = ["verify", str(case), "--scenario", str(edited), "--recheck", "--backend", "builtin", "--json",
            *flags]
    assert main(argv) == code
    obj = json.loads(capsys.readouterr().out)
    assert obj["notion"] == notion and obj["recheck"]["before"] == obj["verdict"]
    assert abs(obj["probability"]["both"] - 1369 / 1407) < 1e-9
