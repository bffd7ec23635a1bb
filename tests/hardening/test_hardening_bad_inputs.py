"""The bad-input corpus (tests/hardening/corpus.py), run in-process: the error contract of every case.

Each case asserts the README's promise: the documented exit code, no traceback, one error line that names
what was given, what was expected and where, and nothing half-written (no temporary file or folder left,
no output file created).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from _fs import leftovers
from corpus import CASES, Case, Env, place, prepare

from ltlrl.cli import main


def _run_case(case: Case, env: Env, capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    argv = prepare(case, env)
    capsys.readouterr()
    code = main(argv)
    return code, capsys.readouterr().err


@pytest.mark.parametrize("case", [pytest.param(c, marks=[pytest.mark.slow] if c.slow else [], id=c.id)
                                  for c in CASES])
def test_bad_input(
    case: Case, tmp_path: Path, capsys: pytest.CaptureFixture[str], request: pytest.FixtureRequest
) -> None:
    env = Env(
        tmp_path,
        ro=request.getfixturevalue("readonly_dir") if case.needs == "ro" else None,
        full=request.getfixturevalue("full_dir") if case.needs == "full" else None,
    )
    code, err = _run_case(case, env, capsys)
    assert code == case.code, err
    assert "Traceback" not in err and "Error:" not in err.replace("error:", ""), err
    if case.code == 2:
        errors = [line for line in err.splitlines() if ": error: " in line]
        assert len(errors) == 1 and errors[0].startswith("ltlrl"), err  # one message, from ltlrl
        assert max(len(line) for line in err.splitlines()) < 700, "the message echoes too much input"
    for needle in case.needles:
        assert needle in err, (needle, err[-2000:])
    assert leftovers(tmp_path) == []
    for name in case.absent:
        assert not os.path.lexists(place(env, name)), name


def test_the_corpus_covers_every_subcommand_and_is_large() -> None:
    assert len(CASES) >= 100
    commands = {c.argv(Env(Path("/x"), Path("/ro"), Path("/full")))[0] for c in CASES}
    assert {"translate", "explain", "learn", "verify", "plan", "render", "show", "bench", "sweep"} <= commands
