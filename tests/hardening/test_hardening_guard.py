"""The top-level guard of ``ltlrl.cli.main`` (issue 13, item 7): exit 1 never means "crashed".

An unexpected exception injected into the real work of every subcommand ends in exit code 3 and one line
``ltlrl CMD: internal error, please report (ltlrl VERSION, Python VERSION): ...``, without a traceback;
``--debug`` (anywhere on the command line) or ``LTLRL_DEBUG=1`` adds the traceback. Nothing is left
half-written by a command that crashed while writing.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from _fs import leftovers

from ltlrl import __version__
from ltlrl.cli import COMMANDS, main

ROOT = Path(__file__).resolve().parents[2]
SC3 = str(ROOT / "examples" / "reach_avoid_3x3.toml")
TINY = str(ROOT / "verify" / "cases" / "tiny_ok")
SWEEP = str(ROOT / "examples" / "sweeps" / "gamma_options.toml")

# subcommand -> (the function the command really calls, where the injection goes; its command line)
TARGETS: dict[str, tuple[str, Callable[[Path], list[str]]]] = {
    "translate": ("ltlrl.automata:translate", lambda t: ["translate", "F a & G !b", "-o", str(t / "a.json")]),
    "explain": ("ltlrl.automata:translate", lambda t: ["explain", "G F a"]),
    "learn": ("ltlrl.learning:learn", lambda t: ["learn", SC3, "--out", str(t / "run"), "--quiet"]),
    "verify": ("ltlrl.verify:verify_run", lambda t: ["verify", TINY, "--certificate", str(t / "c.json")]),
    "plan": ("ltlrl.plan:plan", lambda t: ["plan", SC3, "--out", str(t / "run")]),
    "render": ("ltlrl.render.grid:to_ascii", lambda t: ["render", SC3]),
    "show": ("ltlrl.render.page:formula_page",
             lambda t: ["show", "--formula", "F a", "-o", str(t / "p.html")]),
    "bench": ("ltlrl.bench:plan_runs", lambda t: ["bench", "--quick", "--out", str(t / "b")]),
    "sweep": ("ltlrl.bench.sweep:load_sweep", lambda t: ["sweep", SWEEP, "--out", str(t / "s")]),
}

# a variety of what a bug looks like (none of them an LtlrlError or an OSError: those are bad input)
BUGS: list[BaseException] = [
    RuntimeError("injected bug"),
    KeyError("injected bug"),
    ValueError("injected bug"),  # a ValueError that is not ltlrl's own is a bug too, not bad input
    AssertionError("injected bug"),
    RecursionError("injected bug"),
    ZeroDivisionError("injected bug\nwith a second line\nand a third"),
]


def _inject(monkeypatch: pytest.MonkeyPatch, target: str, exc: BaseException) -> None:
    modname, attr = target.split(":")
    mod = importlib.import_module(modname)
    assert callable(getattr(mod, attr))

    def boom(*args: Any, **kwargs: Any) -> Any:
        raise exc

    monkeypatch.setattr(mod, attr, boom)


def test_every_subcommand_has_an_injection() -> None:
    assert set(TARGETS) == set(COMMANDS)


@pytest.mark.parametrize("command", sorted(TARGETS))
@pytest.mark.parametrize("bug", BUGS, ids=lambda e: type(e).__name__)
def test_an_unexpected_exception_is_exit_3_and_one_line(
    command: str, bug: BaseException, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("LTLRL_DEBUG", raising=False)
    target, argv = TARGETS[command]
    _inject(monkeypatch, target, bug)
    capsys.readouterr()
    assert main(argv(tmp_path)) == 3
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if "internal error" in line]
    assert len(lines) == 1, err
    head = f"ltlrl {command}: internal error, please report (ltlrl {__version__}, Python "
    assert lines[0].startswith(head)
    assert type(bug).__name__ in lines[0] and "injected bug" in lines[0] and "--debug" in lines[0]
    assert "Traceback (most recent" not in err, err
    assert err.count("\n") == 1, err  # one line: a message of several lines is joined
    assert leftovers(tmp_path) == []
    assert not [p for p in tmp_path.iterdir() if p.name in ("run", "a.json", "c.json", "p.html")]


@pytest.mark.parametrize("how", ["flag-first", "flag-last", "env"])
def test_the_traceback_only_with_debug(how: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv("LTLRL_DEBUG", raising=False)
    target, argv = TARGETS["plan"]
    _inject(monkeypatch, target, RuntimeError("injected bug"))
    args = argv(tmp_path)
    if how == "flag-first":
        args = ["--debug", *args]
    elif how == "flag-last":
        args = [*args, "--debug"]
    else:
        monkeypatch.setenv("LTLRL_DEBUG", "1")
    capsys.readouterr()
    assert main(args) == 3
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "RuntimeError: injected bug" in err
    assert err.rstrip().splitlines()[-1].startswith("ltlrl plan: internal error, please report")


@pytest.mark.parametrize("value", ["0", "", "false"])
def test_ltlrl_debug_off_values(value: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("LTLRL_DEBUG", value)
    target, argv = TARGETS["render"]
    _inject(monkeypatch, target, RuntimeError("injected bug"))
    assert main(argv(tmp_path)) == 3
    assert "Traceback (most recent" not in capsys.readouterr().err


def test_an_exception_whose_message_itself_fails(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    class Nasty(Exception):
        def __str__(self) -> str:
            raise RuntimeError("str() of the exception failed")

    target, argv = TARGETS["translate"]
    _inject(monkeypatch, target, Nasty())
    assert main(argv(tmp_path)) == 3
    err = capsys.readouterr().err
    assert "internal error, please report" in err and "Nasty" in err and "Traceback (most" not in err


def test_the_guard_in_a_real_process(tmp_path: Path) -> None:
    """The console script's process: exit status 3, one line on stderr, nothing on stdout."""
    code = (
        "import sys, ltlrl.automata as a\n"
        "def boom(*args, **kwargs): raise RuntimeError('injected bug')\n"
        "a.translate = boom\n"
        "from ltlrl.cli import main\n"
        "sys.exit(main())\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "LTLRL_DEBUG"}
    for debug in ([], ["--debug"]):
        proc = subprocess.run([sys.executable, "-c", code, "translate", "F a", *debug], capture_output=True,
                              text=True, env=env, timeout=120)
        assert proc.returncode == 3, proc.stderr
        assert proc.stdout == ""
        assert ("Traceback (most recent" in proc.stderr) == bool(debug), proc.stderr
        if not debug:
            assert proc.stderr.count("\n") == 1 and "internal error, please report" in proc.stderr
