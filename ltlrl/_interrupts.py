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

A SIGINT that the parent process *ignores* stays ignored: a job started with ``&`` from a non-interactive
shell, under ``nohup`` or by a supervisor that wants it immune to the terminal's Ctrl-C. ltlrl then never
installs its handler, so such a run cannot be interrupted by SIGINT (as the shell intended), only stopped
by SIGTERM or SIGKILL.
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

__all__ = ["count", "deferred", "finish", "install", "installed", "managed", "release",
           "running_as_the_command", "uninstall"]


class _State:
    count = 0  # SIGINTs received since install()
    defer = 0  # nesting depth of deferred() sections (the start-up hold counts as one)
    installed = False
    held = False  # install(hold=True) and not yet released


_STATE = _State()


def _handler(signum: int, frame: FrameType | None) -> None:
    _STATE.count += 1
    if _STATE.defer == 0 and (_STATE.count == 1 or _STATE.count >= 4):
        raise KeyboardInterrupt


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def install(*, hold: bool = False) -> bool:
    """Route SIGINT through ltlrl's counting handler (main thread only; returns whether it did).

    ``hold=True`` starts in a deferred state (used while the command line starts up: an interrupt then
    is only recorded, and the command exits 130 as soon as it can look); :func:`release` ends it.
    """
    if not _main_thread() or _ignored():
        return False
    if not _STATE.installed:
        signal.signal(signal.SIGINT, _handler)
        _STATE.installed = True
        _STATE.count = 0
        if hold:
            _STATE.held = True
            _STATE.defer += 1
    return True


def _ignored() -> bool:
    """SIGINT is ignored (``SIG_IGN`` inherited from the parent, e.g. ``cmd &`` in a script, ``nohup``)."""
    return signal.getsignal(signal.SIGINT) == signal.SIG_IGN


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
    _STATE.defer += 1  # from here a SIGINT is only counted, never raised
    if _main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    pending = _STATE.count > 0
    _STATE.installed = False
    _STATE.count = 0
    _STATE.defer = 0
    _STATE.held = False
    return pending


def uninstall() -> None:
    """Give SIGINT back to Python's default handler and forget the count (tests, end of ``main``)."""
    if _STATE.installed and _main_thread():
        signal.signal(signal.SIGINT, signal.default_int_handler)
    _STATE.installed = False
    _STATE.count = 0
    _STATE.defer = 0
    _STATE.held = False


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
    signal.signal(signal.SIGINT, _handler)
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
