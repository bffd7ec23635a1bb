"""The ``ltlrl`` command line: ``main(argv=None) -> int``; each subcommand lives in its own module.

Exit codes: 0 success / certified, 1 property violated or task infeasible, 2 bad input (including a path
that cannot be read or written, and an input too large for the documented limits), 3 internal error or
inconsistency (two independent checks disagreed; please report), 130 interrupted.

One guard around every subcommand (:func:`main`) keeps those promises for commands added later too: an
``LtlrlError`` is one ``ltlrl CMD: error: ...`` line and exit 2; an ``OSError`` names the path and the
reason (exit 2); any other exception is a one-line "internal error, please report" with the version and
exit 3 (the traceback only with ``--debug`` or ``LTLRL_DEBUG=1``); Ctrl-C anywhere is one line and exit
130, SIGTERM and SIGHUP the same with exit 143 and 129 (see ``ltlrl._interrupts``).
"""

from __future__ import annotations

import argparse
import contextlib
import difflib
import importlib
import logging
import os
import sys
import traceback
from collections.abc import Sequence

from ltlrl import _interrupts
from ltlrl.errors import InconsistencyError, LtlrlError, did_you_mean

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_INCONSISTENT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_VIOLATED",
    "build_parser",
    "main",
]

EXIT_OK = 0
EXIT_VIOLATED = 1
EXIT_BAD_INPUT = 2
EXIT_INCONSISTENT = 3
EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130

#: subcommand name -> module under ltlrl.cli providing ``add_parser(subparsers)`` and ``run(args)``.
COMMANDS = {
    "translate": "ltlrl.cli.translate",
    "explain": "ltlrl.cli.explain",
    "learn": "ltlrl.cli.learn",
    "verify": "ltlrl.cli.verify",
    "plan": "ltlrl.cli.plan",
    "render": "ltlrl.cli.render",
    "show": "ltlrl.cli.show",
    "bench": "ltlrl.cli.bench",
    "sweep": "ltlrl.cli.sweep",
}

_EPILOG = """\
New to ltlrl? Start with the tutorial, docs/tutorial.md in the ltlrl repository (LTL, automata, scenarios,
learning, certificates, step by step). 'ltlrl COMMAND --help' describes each command.

exit codes: 0 ok/certified, 1 violated/infeasible, 2 bad input, 3 internal error, 130 interrupted
(Ctrl-C; 143 SIGTERM, 129 SIGHUP: stopped the same way).
--debug (or LTLRL_DEBUG=1) shows the Python traceback of an error.

"""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors exit with code 2 and a one-line hint (argparse default)."""


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (subcommands whose module is missing are left out)."""
    from ltlrl import __version__

    parser = _Parser(
        prog="ltlrl",
        description="Learn plans for LTL tasks in multi-agent gridworlds (LCgMQL) and certify them.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"ltlrl {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="show the Python traceback of an error (also LTLRL_DEBUG=1)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for modname in COMMANDS.values():
        try:
            mod = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name == modname:
                continue
            raise
        mod.add_parser(sub)
    return parser


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}  # pragma: no cover


def _first_positional(argv: Sequence[str]) -> str | None:
    """The first argument that is not an option: the subcommand (the top level has only flags)."""
    for a in argv:
        if a == "--":
            return None
        if not a.startswith("-"):
            return a
    return None


def _unknown_arguments(sub: argparse.ArgumentParser, extras: Sequence[str]) -> str:
    names = {s.lstrip("-"): s for act in sub._actions for s in act.option_strings if s.startswith("--")}
    first = extras[0].split("=")[0]
    hint = ""
    if first.startswith("-"):
        close = difflib.get_close_matches(first.lstrip("-"), list(names), n=1, cutoff=0.6)
        hint = f" (did you mean {names[close[0]]!r}?)" if close else ""
    return f"unrecognized argument{'s' if len(extras) > 1 else ''}: {' '.join(extras)}{hint}"


def _unknown_flags(parser: argparse.ArgumentParser, tokens: Sequence[str]) -> list[str]:
    """The tokens that look like options of ``parser`` but are none (nor an abbreviation of one)."""
    known = parser._option_string_actions
    unknown = []
    for tok in tokens:
        if tok == "--":
            break
        if not tok.startswith("-") or tok == "-" or parser._negative_number_matcher.match(tok):
            continue
        name = tok.split("=", 1)[0]
        if name in known or (not name.startswith("--") and name[:2] in known):  # -oFILE
            continue
        if name.startswith("--") and any(o.startswith(name) for o in known if o.startswith("--")):
            continue  # an abbreviation (argparse decides whether it is ambiguous)
        unknown.append(tok)
    return unknown


def _parse(parser: argparse.ArgumentParser, argv: list[str]) -> argparse.Namespace:
    """Parse; usage errors go to the subcommand's parser, with a "did you mean" (SystemExit 2)."""
    subs = _subparsers(parser)
    cmd = _first_positional(argv)
    if cmd is not None and cmd not in subs:
        parser.print_usage(sys.stderr)
        print(f"ltlrl: error: unknown command {cmd!r}{did_you_mean(cmd, subs)}; the commands are "
              f"{', '.join(subs)}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)
    # an unknown flag is named first, also when required arguments are missing too (argparse would
    # complain about those and never mention the typo)
    at = argv.index(cmd) if cmd is not None else len(argv)
    for owner, tokens in ((parser, argv[:at]), (subs.get(cmd or ""), argv[at + 1 :])):
        if owner is not None and not {"-h", "--help"} & set(tokens):
            unknown = _unknown_flags(owner, tokens)
            if unknown:
                owner.error(_unknown_arguments(owner, unknown))
    args, extras = parser.parse_known_args(argv)
    if extras:
        sub = subs.get(getattr(args, "command", None) or "")
        if sub is None:
            parser.error(_unknown_arguments(parser, extras))
        sub.error(_unknown_arguments(sub, extras))
    return args


class _Stderr(logging.Handler):
    """Library warnings as ``ltlrl: warning: ...`` lines on stderr (library code never prints)."""

    def emit(self, record: logging.LogRecord) -> None:
        with contextlib.suppress(Exception):  # a broken stderr must not turn into an error
            print(f"ltlrl: {record.levelname.lower()}: {record.getMessage()}", file=sys.stderr)


def _setup_logging() -> logging.Handler:
    handler = _Stderr(level=logging.WARNING)
    logging.getLogger("ltlrl").addHandler(handler)
    return handler


def _internal_error(prog: str, exc: BaseException, debug: bool) -> int:
    from ltlrl import __version__

    with contextlib.suppress(Exception):  # a broken exception must not break the report of it
        _traceback(exc, debug)
    try:
        text = str(exc)
    except Exception:  # the exception's own __str__ failed
        text = "<its message could not be printed>"
    what = " ⏎ ".join(part.strip() for part in f"{type(exc).__name__}: {text}".splitlines() if part.strip())
    what = what.rstrip(":")  # one line, whatever the message holds
    if len(what) > 300:
        what = what[:300] + "…"
    hint = "" if debug else "; run again with --debug (or LTLRL_DEBUG=1) for the traceback"
    print(f"{prog}: internal error, please report (ltlrl {__version__}, Python {sys.version.split()[0]}): "
          f"{what}{hint}", file=sys.stderr)
    return EXIT_INTERNAL


def _quiet_broken_pipe() -> None:
    """stdout went away (``ltlrl ... | head``): stop writing to it, without an error at exit."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # pragma: no cover - no real stdout (tests)
        pass


def _run(argv: list[str], prog: list[str]) -> int:
    """Parse and run one command; returns its exit code (raises on errors). ``prog[0]`` becomes the
    program name for messages (``ltlrl learn``) as soon as the command is known."""
    parser = build_parser()
    try:
        args = _parse(parser, argv)
    except SystemExit as exc:  # argparse: --help/--version exit 0, usage errors exit 2
        return int(exc.code) if isinstance(exc.code, int) else EXIT_BAD_INPUT
    if not getattr(args, "command", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    prog[0] = f"ltlrl {args.command}"
    return int(args.run(args))


def _split_debug(argv: list[str]) -> tuple[list[str], bool]:
    """Remove ``--debug`` wherever it stands before ``--`` (every command accepts it)."""
    end = argv.index("--") if "--" in argv else len(argv)
    kept = [a for a in argv[:end] if a != "--debug"] + argv[end:]
    env = os.environ.get("LTLRL_DEBUG", "").strip().lower() not in ("", "0", "false", "no")
    return kept, env or len(kept) != len(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code instead of exiting (tests call it in-process).

    With ``argv=None`` (a real process: the ``ltlrl`` console script, ``python -m ltlrl``) SIGINT is
    routed through ltlrl's handler for the whole run and blocked once the command has finished (a Ctrl-C
    until then means exit code 130); in-process calls leave signal handling alone.
    """
    process = argv is None
    args_list, debug = _split_debug(list(sys.argv[1:] if argv is None else argv))
    if process:
        _interrupts.install()
    handler = _setup_logging()
    where = ["ltlrl"]
    code = EXIT_INTERNAL
    said = False  # the command reported its own interruption
    try:
        _interrupts.release()
        if _interrupts.count():
            raise KeyboardInterrupt  # Ctrl-C during start-up
        code = _run(args_list, where)
        said = code == EXIT_INTERRUPTED
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
    except SystemExit as exc:  # a library or command called sys.exit
        code = exc.code if isinstance(exc.code, int) else (EXIT_OK if exc.code is None else EXIT_BAD_INPUT)
    except InconsistencyError as exc:
        _traceback(exc, debug)
        print(f"{where[0]}: INTERNAL INCONSISTENCY (please report): {_bounded(str(exc))}", file=sys.stderr)
        code = EXIT_INCONSISTENT
    except LtlrlError as exc:
        _traceback(exc, debug)
        print(f"{where[0]}: error: {_bounded(str(exc))}", file=sys.stderr)
        code = EXIT_BAD_INPUT
    except BrokenPipeError:
        _quiet_broken_pipe()
        code = EXIT_OK
    except OSError as exc:  # a path the command could not read or write, outside the _io helpers
        _traceback(exc, debug)
        from ltlrl._io import os_reason

        path = f"{str(exc.filename)!r}: " if exc.filename else ""
        print(f"{where[0]}: error: {path}{os_reason(exc, exc.filename)}", file=sys.stderr)
        code = EXIT_BAD_INPUT
    except MemoryError as exc:
        _traceback(exc, debug)
        print(f"{where[0]}: error: out of memory: the input is too large for this machine (see the "
              f"limits in docs/reference.md)", file=sys.stderr)
        code = EXIT_BAD_INPUT
    except Exception as exc:  # anything else is a bug in ltlrl ...
        if _interrupts.count():  # ... unless it is the interrupt, turned into another error by the code it
            _traceback(exc, debug)  # landed in (an import, a __set_name__, a library's cleanup)
            code = EXIT_INTERRUPTED
        else:
            code = _internal_error(where[0], exc, debug)
    finally:
        logging.getLogger("ltlrl").removeHandler(handler)
    interrupted = _interrupts.finish() if process else _interrupts.count() > 0
    if interrupted and process:
        _forget_unhandled_interrupt()
    if interrupted or code == EXIT_INTERRUPTED:  # also an interrupt that something swallowed
        code = _interrupts.exit_code()  # 130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP
        if not said:
            _say(f"{where[0]}: {_interrupts.what()}")
    return code


def _forget_unhandled_interrupt() -> None:
    """Keep the exit code ours after an interrupt that landed inside ``exec(str)`` (dataclasses build
    their methods that way, so it happens during imports).

    CPython marks a ``KeyboardInterrupt`` leaving any ``exec`` of a string as "unhandled" even when it is
    caught later, and then ends the process by SIGINT (exit status -2, "130" in a shell) instead of with
    the code ``main`` returned. The mark is cleared at the start of the next ``exec`` of a string, so
    running an empty one here does exactly that.
    """
    exec("None", {})  # a constant string: see the docstring


def _bounded(message: str, width: int = 400) -> str:
    """``message`` with every line cut to ``width`` characters: errors never echo megabytes of input.

    Examples
    --------
    >>> _bounded("x" * 1000, 20)
    'xxxxxxxxxx … (990 more characters)'
    """
    lines = []
    for line in message.splitlines() or [""]:
        if len(line) > width:
            line = f"{line[: width // 2]} … ({len(line) - width // 2:,} more characters)"
        lines.append(line)
    return "\n".join(lines)


def _traceback(exc: BaseException, debug: bool) -> None:
    if debug:
        traceback.print_exception(exc, file=sys.stderr)


def _say(line: str) -> None:
    with contextlib.suppress(OSError, ValueError):
        sys.stdout.flush()
    with contextlib.suppress(OSError, ValueError):
        print(line, file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
