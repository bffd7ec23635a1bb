"""docs/exercises.md: every command runs as documented, and every claim of the solutions holds.

The claims are written here a second time, as data, and checked twice: they must appear in the
solutions (so the page says them) and they must be true (checked by translating, evaluating and
verifying). When ltlrl changes and a claim stops holding, this test names it.
"""

from __future__ import annotations

import itertools
import re
import shlex
from pathlib import Path

import pytest
from test_docs_commands import needs_pictures, run_command, sh_commands

from ltlrl.automata import progress_levels, translate
from ltlrl.ltl import evaluate

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "exercises.md"

#: Exercise 1: formula -> (states, accepting, deterministic, complete, levels, accepted word, rejected word).
#: Words are (prefix, cycle) lists of letters.
AUTOMATA = {
    "F (a & F b)": (3, {2}, True, True, {0: 0, 1: 1, 2: 2},
                    ([{"a"}, {"b"}], [set()]), ([{"b"}, {"a"}], [set()])),
    "!b U a": (2, {1}, True, False, {0: 0, 1: 1}, ([{"a"}], [set()]), ([{"b"}], [set()])),
    "G (a -> X b)": (2, {0, 1}, True, False, {0: 0, 1: 0}, ([], [{"a", "b"}]), ([{"a"}], [set()])),
    "G F a & G F b": (3, {0}, True, True, {0: 0, 1: 0, 2: 0},
                      ([], [{"a"}, {"b"}]), ([{"a"}, {"b"}], [set()])),
}

#: Phrases of the solutions the checks below establish.
SAYS = [
    "**3 states**", "**accepting state 2**", "**levels 0, 1, 2**", "`{a} {b} (∅)^ω`", "`{b} {a} (∅)^ω`",
    "**2 states**", "**accepting state 1**", "**not complete**", "`{a} (∅)^ω`", "`{b} (∅)^ω`",
    "**both accepting**", "**every level is 0**", "`({a, b})^ω`", "**accepting state 0**",
    "**one SCC: every level is 0**", "`({a} {b})^ω`",
    '**"t=5: policy\nincomplete at positions [(2, 1)]"**',
    '**"t=2: agents r1 and r2 swap cells (0, 1) and (0, 2)"**',
    "**not certified**", "**still is**", '**"t=8: policy incomplete"**', "**differs from t=4 on**",
    "**prefix 12 + cycle 1**", "**almost surely (with probability 1)**", "**violated with `--surely`**",
    "**certified on every path of the Markov chain**",
    "**prefix 6 + cycle 1**", "**`Pmax = 0.972264`**", "**up through row 0**", "**`Pmax = 0.84913`**",
    "**`P(task and safe) = 0.972264 < 1 (almost surely)`**", "**certified**",
    "**t=1: the policy's memory is stuck**", "**`P(task and safe) = 0`**",
    "**some run of the Markov chain (with slips; below) loops forever (t=0..0)**",
]


def _letters(word: list[set[str]]) -> list[frozenset[str]]:
    return [frozenset(x) for x in word]


def _text(x: list[set[str]]) -> str:
    return " ".join("{" + ", ".join(sorted(s)) + "}" if s else "∅" for s in x)


def test_the_solutions_say_what_is_checked() -> None:
    text = PAGE.read_text(encoding="utf-8")
    solutions = text.split("## Solutions", 1)[1]
    flat = " ".join(solutions.split())
    for phrase in SAYS:
        assert " ".join(phrase.split()) in flat, f"the solutions no longer say {phrase!r}"
    for formula in AUTOMATA:
        assert f"`{formula}`" in solutions


@pytest.mark.parametrize("formula", sorted(AUTOMATA))
def test_exercise_1_automata(formula: str) -> None:
    states, accepting, det, complete, levels, good, bad = AUTOMATA[formula]
    aut = translate(formula, backend="builtin")
    assert aut.n_states == states and set(aut.accepting) == accepting
    assert aut.is_deterministic() is det and aut.is_complete() is complete
    assert progress_levels(aut) == levels
    assert evaluate(formula, _letters(good[0]), _letters(good[1]))
    assert aut.accepts(_letters(good[0]), _letters(good[1]))
    assert not evaluate(formula, _letters(bad[0]), _letters(bad[1]))
    assert not aut.accepts(_letters(bad[0]), _letters(bad[1]))
    solutions = PAGE.read_text(encoding="utf-8").split("## Solutions", 1)[1]
    for prefix, cycle in (good, bad):
        word = (_text(prefix) + " " if prefix else "") + f"({_text(cycle)})^ω"
        assert f"`{word}`" in solutions, word


@needs_pictures
def test_exercise_commands_run_and_show_what_the_solutions_say(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("examples", "verify", "docs"):
        (tmp_path / name).symlink_to(ROOT / name)
    monkeypatch.chdir(tmp_path)
    outputs = {}
    for cmd, expected in sh_commands(PAGE.read_text(encoding="utf-8")):
        argv = shlex.split(cmd, comments=True)
        for flag, value in itertools.pairwise(argv):
            if flag in ("-o", "--out"):
                assert value.startswith("runs/"), f"{cmd!r} writes outside runs/"
        code, out = run_command(cmd, tmp_path, capsys)
        assert code == expected, f"{cmd!r} exited {code}, the page says {expected}:\n{out[-3000:]}"
        outputs[" ".join(argv)] = out

    def output(*words: str) -> str:
        (found,) = [out for cmd, out in outputs.items() if all(w in cmd.split() for w in words)]
        return found

    broken = output("verify", "docs/exercises/tiny_leaves_goal.json")
    assert "t=5: policy incomplete at positions [(2, 1)]" in broken and "{goal}" in broken
    assert "t=2: agents r1 and r2 swap cells (0, 1) and (0, 2)" in output("verify", "verify/cases/two_swap")
    blocked = output("verify", "docs/exercises/reach_avoid_5x5_blocked.toml")
    assert "changes: obstacle added at (4, 1)" in blocked
    assert "now:    violated: t=8: policy incomplete" in blocked
    assert "differs from t=4 on" in blocked and "before: certified" in blocked
    elsewhere = output("verify", "docs/exercises/reach_avoid_5x5_elsewhere.toml")
    assert "now:    certified" in elsewhere and "the run is the same as before" in elsewhere
    relearned = output("verify", "runs/exercises/blocked")
    m = re.search(r"optimum: prefix (\d+) \+ cycle (\d+) = \d+ steps; gap (\d+) step", relearned)
    assert relearned.startswith("certified") and m is not None and m.group(1, 2) == ("12", "1")
    assert int(m.group(3)) >= 0
    corridor = "ltlrl verify verify/cases/corridor_slip_violated"
    almost = "and the invariants almost surely (with probability 1)"
    assert outputs[corridor].startswith(f"certified: the policy satisfies F goal {almost}")
    assert "some run of the Markov chain (with slips; below) loops forever" in outputs[f"{corridor} --surely"]
    walled_ok = "ltlrl verify verify/cases/walled_slip_ok"
    assert outputs[walled_ok].startswith(f"certified: the policy satisfies G !obs {almost}")
    assert "certified: the policy satisfies G !obs on every path of the Markov chain" in \
        outputs[f"{walled_ok} --surely"]
    assert (tmp_path / "runs" / "exercises" / "what_if.html").stat().st_size > 10_000
    # 5. the ledge: the short plan walks it, the safest policy goes round, neither is certified
    ledge = "ltlrl plan docs/exercises/ledge_slip.toml"
    assert "cost: prefix 6 + cycle 1 = 7 steps" in outputs[f"{ledge} --nominal"]
    assert all(f"(2,{c}) -> right" in outputs[f"{ledge} --nominal"] for c in range(6))  # along the ledge
    safe = outputs[ledge]
    assert "Pmax = 0.972264" in safe and "(2,0) -> up   ∅   slip risk 0.025" in safe
    assert all(f"(0,{c}) ->" in safe for c in range(7)) and "10    1  (2,6) -> stay   {goal}" in safe
    walled = outputs["ltlrl plan docs/exercises/ledge_slip_walled.toml"]
    assert "Pmax = 0.84913 " in walled and 0.84913 < 0.975 ** 6 < 0.972264
    verify_safe = "ltlrl verify runs/exercises/ledge_safe"
    assert outputs[verify_safe].startswith("violated: P(task and safe) = 0.972264 < 1 (almost surely)")
    assert "most probable violating run (probability 0.025): t=1:" in outputs[verify_safe]
    assert outputs[f"{verify_safe} --min-probability 0.97"].startswith("certified: the policy satisfies "
                                                                       "!obs U goal and the invariants "
                                                                       "with probability 0.972264")
    assert "violated: some run of the Markov chain (with slips; below) loops forever (t=0..0)" in \
        outputs[f"{verify_safe} --surely"]
    short = outputs["ltlrl verify runs/exercises/ledge_short"]
    assert short.startswith("violated: P(task and safe) = 0 < 1 (almost surely)")
    assert "(probability 0.025): t=1: the policy's memory is stuck: its automaton has no successor" in short
    assert (tmp_path / "runs" / "exercises" / "ledge_short.html").stat().st_size > 10_000


def test_the_elsewhere_recheck_is_the_same_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Exercise 3: with the obstacle at (3, 4) nothing changes for the plan (checked on a planned run too)."""
    from ltlrl.cli import main

    run = tmp_path / "opt"
    assert main(["plan", str(ROOT / "examples" / "reach_avoid_5x5.toml"), "--out", str(run)]) == 0
    capsys.readouterr()
    edited = ROOT / "docs" / "exercises" / "reach_avoid_5x5_elsewhere.toml"
    assert main(["verify", str(run), "--scenario", str(edited), "--recheck"]) == 0
    out = capsys.readouterr().out
    assert "changes: obstacle added at (3, 4)" in out and "the run is the same as before" in out
