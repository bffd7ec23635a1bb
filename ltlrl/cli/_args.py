"""Argument types shared by the subcommands (argparse turns their errors into exit code 2).

Numbers are bounded (a step budget of 10^30 is not a run, it is a hang), and output paths are checked
when the command line is parsed, before any work: a folder that is read-only, a parent that is a file, a
directory given where a file is expected or a symlink loop is refused at once with the reason.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

__all__ = ["bounded_int", "default_max_memory", "memory_size", "output_dir", "output_file", "positive_int",
           "probability"]

#: Integers on the command line are at most this unless a type says otherwise.
MAX_INT = 10**12


def bounded_int(low: int, high: int) -> Callable[[str], int]:
    """An argparse type for integers in ``low..high`` (``1_000`` allowed, as Python's ``int`` allows it).

    Examples
    --------
    >>> bounded_int(0, 10)("7")
    7
    >>> bounded_int(1, 1000)("10000000")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a positive integer of at most 1,000, got '10000000'
    """

    kind = {0: "a non-negative integer", 1: "a positive integer"}.get(low, f"an integer of at least {low}")
    expected = f"{kind} of at most {high:,}"

    def parse(text: str) -> int:
        shown = text if len(text) <= 40 else text[:20] + "…"
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {shown!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {shown!r}")
        return value

    parse.__name__ = "integer"  # argparse names the type in some messages
    return parse


def positive_int(text: str) -> int:
    """An integer from 1 to :data:`MAX_INT` (``1_000`` allowed, as Python's ``int`` allows it).

    Examples
    --------
    >>> positive_int("12_000")
    12000
    >>> positive_int("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a positive integer, got '0'
    """
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text[:40]!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return bounded_int(1, MAX_INT)(text)


def probability(text: str) -> float:
    """A probability in [0, 1] (``0.9``, ``1``, ``9e-1``).

    Examples
    --------
    >>> probability("0.95")
    0.95
    >>> probability("1.5")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a probability in [0, 1], got '1.5'
    """
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a probability in [0, 1], got {text!r}") from None
    if not 0.0 <= value <= 1.0:  # also refuses nan
        raise argparse.ArgumentTypeError(f"expected a probability in [0, 1], got {text!r}")
    return value


#: The largest memory size accepted (1 EiB): more is a typo, and ``int(inf)`` would overflow.
MAX_MEMORY = 2**60

_UNITS = {"": 1, "b": 1, "k": 2**10, "kb": 2**10, "kib": 2**10, "m": 2**20, "mb": 2**20, "mib": 2**20,
          "g": 2**30, "gb": 2**30, "gib": 2**30, "t": 2**40, "tb": 2**40, "tib": 2**40}


def memory_size(text: str) -> int:
    """A memory size in bytes: ``4G``, ``512M``, ``1.5GiB``, ``1000000`` (units are powers of 1024).

    Examples
    --------
    >>> memory_size("4G"), memory_size("1.5 GiB"), memory_size("512m")
    (4294967296, 1610612736, 536870912)
    >>> memory_size("lots")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a memory size such as 4G, 512M or 1.5GiB, got 'lots'
    """
    import re

    m = re.fullmatch(r"\s*(\d+(?:\.\d*)?)\s*([a-zA-Z]*)\s*", text)
    unit = _UNITS.get(m.group(2).lower()) if m else None
    size = float(m.group(1)) * unit if m is not None and unit is not None else 0.0  # inf for 10^400
    if not 1 <= size <= MAX_MEMORY:
        limit = " of at most 1 EiB" if size > MAX_MEMORY else ""
        raise argparse.ArgumentTypeError(f"expected a memory size{limit} such as 4G, 512M or 1.5GiB, "
                                         f"got {text[:40]!r}")
    return int(size)


def default_max_memory() -> int:
    """``LTLRL_MAX_MEMORY`` when set, else half of the machine's physical memory (8 GiB if unknown)."""
    import os

    env = os.environ.get("LTLRL_MAX_MEMORY", "").strip()
    if env:
        try:
            return memory_size(env)
        except argparse.ArgumentTypeError:
            pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8 * 2**30


def _checked_path(text: str, *, folder: bool) -> str:
    from ltlrl._io import check_output_dir, check_output_file
    from ltlrl.errors import OutputError

    try:
        (check_output_dir if folder else check_output_file)(text)
    except OutputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def output_file(text: str) -> str:
    """A path where a file can be written (checked now; the write itself is atomic)."""
    return _checked_path(text, folder=False)


def output_dir(text: str) -> str:
    """A path where a folder can be created or written (checked now)."""
    return _checked_path(text, folder=True)
