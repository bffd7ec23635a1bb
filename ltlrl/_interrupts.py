"""Ctrl-C (SIGINT) handling shared by the command line and the code that saves results.

Python turns SIGINT into a ``KeyboardInterrupt`` raised wherever the main thread happens to be, which is
fragile: raised inside a ``__del__`` or a weakref callback it is printed and swallowed ("Exception
ignored in ..."), and raised while results are being saved it throws them away. ltlrl therefore routes
SIGINT through one handler that *counts* interrupts and raises ``KeyboardInterrupt`` only

- for the first interrupt (and again from the fourth on, so a stuck program stays interruptible), and
- outside :func:`deferred` sections (the few milliseconds in which essential files are written).

Code that saves results asks :func:`count` whether an interrupt arrived (also one that was swallowed), and
the command line turns any recorded interrupt into exit code 130. Without :func:`install` (ltlrl used as
a library), :func:`deferred` installs the handler for the duration of its block and delivers a held
interrupt as ``KeyboardInterrupt`` when the block ends.

SIGTERM (``kill``, a job scheduler's time limit) and SIGHUP (the terminal went away) are handled the
same way under the command line: they stop the command like Ctrl-C, what Ctrl-C saves is saved, and the
exit code is 128 + the signal number (143, 129) instead of 130 (:func:`exit_code`).

A signal that the parent process *ignores* stays ignored: SIGINT for a job started with ``&`` from a
non-interactive shell, SIGHUP under ``nohup``, anything after ``trap '' SIG``. ltlrl then never installs
its handler for it, so such a run is not stopped by that signal, as the shell intended.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import signal
import sys
import threading
from collections.abc import Iterator
from types import FrameType
from typing import Any

__all__ = ["SIGNALS", "count", "deferred", "exit_code", "finish", "install", "installed", "managed",
           "release", "running_as_the_command", "uninstall", "what"]

#: The signals the command line turns into a clean stop (those the platform has).
SIGNALS: tuple[signal.Signals, ...] = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))


class _State:
    count = 0  # stop signals (SIGINT, SIGTERM, SIGHUP) received since install()
    first: int | None = None  # the first of them (it decides the exit code); kept after finish()
    owned: tuple[int, ...] = ()  # the signals install() routed to _handler
    defer = 0  # nesting depth of deferred() sections (the start-up hold counts as one)
    installed = False
    held = False  # install(hold=True) and not yet released


_STATE = _State()


def _handler(signum: int, frame: FrameType | None) -> None:
    _STATE.count += 1
    if _STATE.first is None:
        _STATE.first = signum
    if _STATE.defer == 0 and (_STATE.count == 1 or _STATE.count >= 4):
        raise KeyboardInterrupt


def _unraisable(unraisable: Any) -> None:
    """``sys.unraisablehook`` while the handler is installed: a ``KeyboardInterrupt`` raised inside a
    ``__del__`` or a weakref callback cannot propagate and Python would print it with a traceback
    ("Exception ignored in ..."); it is already counted, so it is dropped. Anything else is reported as
    Python would."""
    if unraisable.exc_type is KeyboardInterrupt:
        return
    sys.__unraisablehook__(unraisable)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def install(*, hold: bool = False) -> bool:
    """Route SIGINT, SIGTERM and SIGHUP through ltlrl's counting handler (main thread only; a signal the
    parent ignores stays ignored; returns whether any was routed).

    ``hold=True`` starts in a deferred state (used while the command line starts up: an interrupt then
    is only recorded, and the command exits 130 as soon as it can look); :func:`release` ends it.
    """
    if not _main_thread():
        return False
    if not _STATE.installed:
        owned = []
        for sig in SIGNALS:
            current = signal.getsignal(sig)
            if current == signal.SIG_IGN or (sig != signal.SIGINT and current != signal.SIG_DFL):
                continue  # ignored by the parent (or someone else's handler): left as it is
            signal.signal(sig, _handler)
            owned.append(sig)
        if not owned:
            return False
        _STATE.owned = tuple(owned)
        _STATE.installed = True
        _STATE.count = 0
        _STATE.first = None
        if sys.unraisablehook is sys.__unraisablehook__:
            sys.unraisablehook = _unraisable
        if hold:
            _STATE.held = True
            _STATE.defer += 1
    return True


def running_as_the_command() -> bool:
    """True in the ``ltlrl`` console script and under ``python -m ltlrl`` / ``python -m ltlrl.cli``."""
    if os.path.basename(sys.argv[0] if sys.argv else "") == "ltlrl":
        return True
    argv = getattr(sys, "orig_argv", [])
    return any(a == "-m" and b in ("ltlrl", "ltlrl.cli") for a, b in itertools.pairwise(argv))


def release() -> None:
    """End the start-up hold of :func:`install` (``hold=True``); a no-op otherwise."""
    if _STATE.held:
        _STATE.held = False
        _STATE.defer -= 1


def finish() -> bool:
    """The command has finished: ignore SIGINT for the rest of the process; True when one arrived.

    Python gives SIGINT back to its default action while it shuts down (unless it is ignored), so a
    Ctrl-C in those last milliseconds would kill the process by the signal instead of ending it with an
    exit code. The caller turns an interrupt counted up to here into exit code 130.
    """
    _STATE.defer += 1  # from here a signal is only counted, never raised
    if _main_thread():
        for sig in _STATE.owned or (signal.SIGINT,):
            signal.signal(sig, signal.SIG_IGN)
    _STATE.owned = ()
    pending = _STATE.count > 0
    _STATE.installed = False
    _STATE.count = 0
    _STATE.defer = 0
    _STATE.held = False
    return pending


def uninstall() -> None:
    """Give SIGINT back to Python's default handler and forget the count (tests, end of ``main``)."""
    if _STATE.installed and _main_thread():
        for sig in _STATE.owned or (signal.SIGINT,):
            signal.signal(sig, signal.default_int_handler if sig == signal.SIGINT else signal.SIG_DFL)
    if sys.unraisablehook is _unraisable:
        sys.unraisablehook = sys.__unraisablehook__
    _STATE.owned = ()
    _STATE.installed = False
    _STATE.count = 0
    _STATE.defer = 0
    _STATE.held = False


def exit_code() -> int:
    """The exit code of a command stopped by a signal: 130 for Ctrl-C (SIGINT, or none recorded), else 128 +
    the signal number (SIGTERM 143, SIGHUP 129), as a shell reports a process killed by it."""
    return 130 if _STATE.first in (None, signal.SIGINT) else 128 + int(_STATE.first)


def what() -> str:
    """How the command was stopped, for its one line: ``interrupted`` or ``terminated (SIGTERM)``."""
    if _STATE.first in (None, signal.SIGINT):
        return "interrupted"
    name = signal.Signals(_STATE.first).name
    return f"{'hung up' if name == 'SIGHUP' else 'terminated'} ({name})"


def installed() -> bool:
    """True while ltlrl's handler owns SIGINT (the command line installed it)."""
    return _STATE.installed


def count() -> int:
    """How many SIGINTs arrived since the handler was installed (0 when it is not installed)."""
    return _STATE.count


@contextlib.contextmanager
def managed() -> Iterator[None]:
    """Make sure ltlrl's counting handler owns SIGINT during the block.

    Under the command line's handler this does nothing. Otherwise (ltlrl used as a library, main thread)
    it installs the handler for the block and, when the block ends normally after an interrupt was
    counted, delivers it as ``KeyboardInterrupt`` then, so the caller still sees its Ctrl-C. Off the main
    thread it does nothing.
    """
    python_default = _main_thread() and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    if _STATE.installed or not python_default:
        yield
        return
    _STATE.count = 0
    _STATE.first = None
    signal.signal(signal.SIGINT, _handler)
    if sys.unraisablehook is sys.__unraisablehook__:
        sys.unraisablehook = _unraisable
    _STATE.installed = True
    try:
        yield
    finally:
        held = _STATE.count > 0
        uninstall()
    if held:
        raise KeyboardInterrupt


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT during the block: an interrupt is recorded (see :func:`count`), not raised.

    Under the command line's handler the held interrupt stays recorded (the command exits 130 when it has
    finished saving); otherwise see :func:`managed`.

    Examples
    --------
    >>> with deferred():
    ...     pass
    >>> installed()
    False
    """
    with managed():
        _STATE.defer += 1
        try:
            yield
        finally:
            _STATE.defer -= 1
