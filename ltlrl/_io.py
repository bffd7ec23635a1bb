"""Files in and out, shared by every command: atomic writes with clear errors, bounded reads, hashing.

Writing. Every file ltlrl writes goes through :func:`atomic_write_bytes`, every folder through
:func:`make_temp_dir` + :func:`publish_dir`: the content is written under a temporary sibling name
``.NAME.ltlrl-tmp-PID-XXXXXXXX[.suffix]`` and renamed into place only when it is complete, so a crash, a
full disk or ``kill -9`` never leaves a half-written file under the real name. Any ``OSError`` on the way
becomes an :class:`~ltlrl.errors.OutputError` that names the path and the reason (read-only, no space,
a parent that is a file, a symlink loop, ...). Temporary siblings left behind by a process that died are
removed by the next write into the same place (:func:`clean_stale_temps`).

Reading. :func:`read_text` reads a UTF-8 input file with a size limit and says precisely what is wrong
with the path (missing, a directory, a symlink loop, not a regular file, too large, not UTF-8); a UTF-8
byte-order mark is accepted and dropped.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import gc
import hashlib
import json
import math
import os
import re
import secrets
import shutil
import stat
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from ltlrl.errors import OutputError

__all__ = [
    "TEMP_MARK",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "check_output_dir",
    "check_output_file",
    "clean_stale_temps",
    "dumps_json",
    "ensure_dir",
    "json_safe",
    "make_temp_dir",
    "os_reason",
    "output_errors",
    "publish_dir",
    "read_json",
    "read_text",
    "sha256_bytes",
    "sha256_text",
]

#: What every temporary name contains: ``.NAME.ltlrl-tmp-PID-TOKEN`` (and ``.ltlrl-old-`` for a run
#: directory being replaced).
TEMP_MARK = ".ltlrl-tmp-"

#: A temporary sibling whose process is still alive is left alone unless it is older than this (seconds):
#: process ids are reused, and no write phase lasts a day.
STALE_AFTER_SECONDS = 24 * 3600


def sha256_bytes(data: bytes) -> str:
    """Hex sha256 of ``data``.

    Examples
    --------
    >>> sha256_bytes(b"")[:12]
    'e3b0c44298fc'
    """
    return hashlib.sha256(data).hexdigest()


def sha256_text(text: str) -> str:
    """Hex sha256 of the UTF-8 encoding of ``text``."""
    return sha256_bytes(text.encode("utf-8"))


# ------------------------------------------------------------------------------------------ error text

_REASONS = {
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.EROFS: "the file system is read-only",
    errno.ENOSPC: "no space left on the device",
    errno.EDQUOT: "the disk quota is exceeded",
    errno.EFBIG: "the file is too large for the file system",
    errno.EISDIR: "it is a directory",
    errno.ENOTDIR: "a part of the path is not a folder",
    errno.ELOOP: "too many levels of symbolic links (a symlink loop?)",
    errno.ENAMETOOLONG: "the name is too long",
    errno.EEXIST: "it already exists",
    errno.ENOTEMPTY: "the folder is not empty",
    errno.ENOENT: "no such file or folder",
    errno.EBUSY: "the device or resource is busy",
    errno.EIO: "an input/output error",
}


def _first_non_folder(path: Path) -> Path | None:
    """The first existing component of ``path`` (from the root down) that is not a folder, if any."""
    for anc in (*reversed(path.parents), path):
        try:
            st = os.stat(anc)
        except OSError:
            return None
        if not stat.S_ISDIR(st.st_mode):
            return anc if anc != path else None
    return None


def os_reason(exc: OSError, path: str | os.PathLike[str] | None = None) -> str:
    """A short, plain reason for an ``OSError`` (naming the culprit when a parent is a file).

    Examples
    --------
    >>> os_reason(OSError(errno.ENOSPC, "No space left on device"))
    'no space left on the device'
    """
    if exc.errno == errno.ENOTDIR and path is not None:
        culprit = _first_non_folder(Path(path))
        if culprit is not None:
            return f"{str(culprit)!r} is a file, not a folder"
    reason = _REASONS.get(exc.errno or -1)
    if reason is None:
        reason = (exc.strerror or str(exc) or type(exc).__name__).rstrip(".")
        reason = reason[:1].lower() + reason[1:]
    return reason


def _output_error(what: str, path: str | os.PathLike[str], reason: str) -> OutputError:
    return OutputError(f"cannot {what} {str(path)!r}: {reason}", path=str(path), reason=reason)


@contextlib.contextmanager
def output_errors(path: str | os.PathLike[str], what: str = "write") -> Iterator[None]:
    """Turn any ``OSError`` inside the block into an :class:`OutputError` naming ``path`` and the reason."""
    try:
        yield
    except OutputError:
        raise
    except OSError as exc:
        raise _output_error(what, path, os_reason(exc, path)) from None


# ------------------------------------------------------------------------------------- checking paths

def _stat(path: Path) -> os.stat_result | None:
    try:
        return os.stat(path)
    except FileNotFoundError:
        return None


def _check_parent_writable(target: Path, what: str) -> None:
    """The nearest existing ancestor of ``target`` must be a writable folder (or we could create it)."""
    probe = target.absolute().parent
    with output_errors(target, what):
        while True:
            st = _stat(probe)
            if st is not None:
                break
            if probe.parent == probe:  # pragma: no cover - the root always exists
                break
            probe = probe.parent
        if st is not None and not stat.S_ISDIR(st.st_mode):
            raise _output_error(what, target, f"{str(probe)!r} is a file, not a folder")
        if not os.access(probe, os.W_OK | os.X_OK):
            ro = _read_only_fs(probe)
            reason = "the file system is read-only" if ro else "permission denied"
            raise _output_error(what, target, f"{reason} (in {str(probe)!r})")


def _read_only_fs(path: Path) -> bool:
    try:
        return bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):  # pragma: no cover - not on POSIX
        return False


def check_output_file(path: str | os.PathLike[str]) -> Path:
    """Check, before any work, that a file can be written at ``path`` (raises :class:`OutputError`).

    Refuses an existing directory, a path below a file, a symlink loop and a folder that is not writable.
    The write itself (:func:`atomic_write_bytes`) still reports what goes wrong later (e.g. a full disk).
    """
    target = Path(path)
    with output_errors(target):
        st = _stat(target)
        if st is not None and stat.S_ISDIR(st.st_mode):
            raise _output_error("write", target, "it is a directory (give a file name)")
        if _direct(target, st):  # /dev/null, /dev/stdout, a FIFO: written into, not replaced
            if not os.access(target, os.W_OK):
                raise _output_error("write", target, "permission denied")
            return target
    _check_parent_writable(_final(target), "write")
    return target


def _direct(target: Path, st: os.stat_result | None) -> bool:
    """Whether ``target`` is written straight into instead of replaced by a rename: an existing file that is
    not a regular file (a device such as /dev/null, a FIFO, a socket), or anything under /dev or /proc
    (``/dev/stdout`` is the terminal, a pipe or the file the shell redirected it to: renaming over it would
    replace the link itself, and as root even a device node)."""
    if st is not None and not stat.S_ISREG(st.st_mode):
        return True
    return str(target.absolute()).startswith(("/dev/", "/proc/"))


_OWN_FD = re.compile(r"/(?:dev/fd|proc/self/fd)/(\d+)")


def _write_direct(target: Path, data: bytes) -> None:
    """Write into a device or FIFO; ``/dev/stdout``-like names use the process's own descriptor, after
    what was printed, so the output lands where the shell sent stdout (a pipe, a redirected file)."""
    name = str(target.absolute())
    fd = {"/dev/stdout": 1, "/dev/stderr": 2}.get(name)
    m = _OWN_FD.fullmatch(name)
    if m is not None:
        fd = int(m.group(1))
    if fd is None:
        with open(target, "wb") as fh:  # no temporary sibling next to a device; not atomic, by nature
            fh.write(data)
        return
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _final(target: Path) -> Path:
    """The file a symlink ``target`` points to (a write replaces that file and keeps the link), else
    ``target``."""
    if not os.path.islink(target):
        return target
    return Path(os.path.realpath(target))


def _is_dir(target: Path) -> bool:
    """Whether the folder ``target`` exists (False: nothing there); a file of that name is an error."""
    with output_errors(target, "create the folder"):
        st = _stat(target)
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise _output_error("create the folder", target, "a file of that name exists")
    return st is not None


def check_output_dir(path: str | os.PathLike[str]) -> Path:
    """Check, before any work, that a folder can be created or written at ``path`` (:class:`OutputError`)."""
    target = Path(path)
    if not _is_dir(target):
        _check_parent_writable(target, "create the folder")
    elif not os.access(target, os.W_OK | os.X_OK):
        reason = "the file system is read-only" if _read_only_fs(target) else "permission denied"
        raise _output_error("write into the folder", target, reason)
    return target


def ensure_dir(path: str | os.PathLike[str]) -> Path:
    """Create the folder ``path`` (and its parents) unless it exists; errors name the path and reason."""
    target = Path(path)
    if not _is_dir(target):
        with output_errors(target, "create the folder"):
            target.mkdir(parents=True, exist_ok=True)
    return target


# ---------------------------------------------------------------------------------- temporary siblings

def _temp_path(target: Path, kind: str = "tmp", suffix: str = "") -> Path:
    return target.parent / f".{target.name}.ltlrl-{kind}-{os.getpid()}-{secrets.token_hex(4)}{suffix}"


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: alive, another user's
        return True
    return True


def clean_stale_temps(target: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporary siblings of ``target`` left by processes that died; return what was removed.

    A temporary sibling is ``.NAME.ltlrl-tmp-PID-...`` or ``.NAME.ltlrl-old-PID-...`` next to ``target``;
    it is stale when process PID no longer runs (or it is older than a day). A stale ``-old-`` folder is
    the previous run directory of an interrupted ``--force`` replacement: it is put back when ``target``
    is missing, else removed. Best effort: errors are ignored (the write that follows reports its own).
    """
    t = Path(target)
    parent = t.parent if str(t.parent) else Path(".")
    pattern = re.compile(r"\." + re.escape(t.name) + r"\.ltlrl-(tmp|old)-(\d+)-[0-9a-f]+")
    removed: list[Path] = []
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return removed
    now = time.time()
    for entry in entries:
        m = pattern.match(entry.name)
        if m is None:
            continue
        try:
            age = now - entry.stat(follow_symlinks=False).st_mtime
        except OSError:
            continue
        if _pid_alive(int(m.group(2))) and age < STALE_AFTER_SECONDS:
            continue
        path = Path(entry.path)
        with contextlib.suppress(OSError):
            if m.group(1) == "old" and not os.path.lexists(t):
                os.rename(path, t)  # an interrupted --force replacement: the previous run comes back
            elif entry.is_dir(follow_symlinks=False):
                shutil.rmtree(path)
            else:
                os.unlink(path)
            removed.append(path)
    return removed


# ------------------------------------------------------------------------------------------ file writes

def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary sibling and a rename (creating missing parent folders).

    A crash, an interrupt or a full disk leaves either the old file or the new one, never a half-written
    file; the temporary file is removed on failure. A symlink stays a symlink (the file it points to is
    replaced); a device, FIFO or anything under /dev and /proc (``/dev/null``, ``/dev/stdout``) is written
    into directly, never replaced.

    Raises
    ------
    OutputError
        Naming the path and the reason (read-only, no space, it is a directory, a parent is a file, ...).
    """
    given = Path(path)
    tmp: Path | None = None
    with output_errors(given):
        st = _stat(given)
        if st is not None and stat.S_ISDIR(st.st_mode):
            raise _output_error("write", given, "it is a directory (give a file name)")
        if _direct(given, st):
            _write_direct(given, data)
            return
        target = _final(given)  # through a symlink: its file is replaced, the link stays
        target.parent.mkdir(parents=True, exist_ok=True)
        clean_stale_temps(target)
        tmp = _temp_path(target, suffix=".tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the umask applies
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Atomically write ``text`` (UTF-8) to ``path``."""
    atomic_write_bytes(path, text.encode("utf-8"))


def json_safe(obj: Any) -> Any:
    """``obj`` with every non-finite float (nan, inf) replaced by None, so it can be written as JSON.

    Examples
    --------
    >>> json_safe({"a": [1.0, float("nan")], "b": float("inf"), "c": "x"})
    {'a': [1.0, None], 'b': None, 'c': 'x'}
    """
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    return obj


def _is_flat(obj: Any) -> bool:
    """True for scalars and lists of scalars / of lists of scalars (printed on one line)."""
    if isinstance(obj, list):
        return all(not isinstance(x, dict | list) or (isinstance(x, list) and all(
            not isinstance(y, dict | list) for y in x)) for x in obj)
    return not isinstance(obj, dict)


def dumps_json(obj: Any, *, width: int = 100) -> str:
    """Indented, key-sorted JSON where short flat lists stay on one line (stable, readable bytes).

    Strict JSON: a nan or infinite float raises ``ValueError`` (clean data with :func:`json_safe`).

    Examples
    --------
    >>> print(dumps_json({"b": [[0, 1], [2, 3]], "a": {"x": None}, "c": [{"d": 1}]}))
    {
      "a": {"x": null},
      "b": [[0, 1], [2, 3]],
      "c": [
        {"d": 1}
      ]
    }
    """

    def dumps(o: Any) -> str:
        return json.dumps(o, ensure_ascii=False, allow_nan=False)

    def enc(o: Any, level: int) -> str:
        pad = "  " * (level + 1)
        end = "  " * level
        if isinstance(o, dict):
            if not o:
                return "{}"
            if all(_is_flat(v) for v in o.values()):
                inline = dumps({str(k): o[k] for k in sorted(o, key=str)})
                if len(inline) + len(pad) <= width:
                    return inline
            items = [f"{pad}{dumps(str(k))}: {enc(o[k], level + 1)}" for k in sorted(o, key=str)]
            return "{\n" + ",\n".join(items) + "\n" + end + "}"
        if isinstance(o, list | tuple):
            o = list(o)
            if not o:
                return "[]"
            if _is_flat(o):
                inline = dumps(o)
                if len(inline) + len(pad) <= width:
                    return inline
            return "[\n" + ",\n".join(pad + enc(x, level + 1) for x in o) + "\n" + end + "]"
        return dumps(o)

    return enc(obj, 0)


def atomic_write_json(path: str | os.PathLike[str], obj: Any) -> None:
    """Atomically write ``obj`` as :func:`dumps_json` text with a final newline (stable bytes).

    A non-finite float (nan, inf) is written as ``null`` (:func:`json_safe`): the file is always JSON.
    """
    atomic_write_text(path, dumps_json(json_safe(obj)) + "\n")


# ----------------------------------------------------------------------------------------- folder writes

def make_temp_dir(target: str | os.PathLike[str]) -> Path:
    """Create a private temporary sibling folder of ``target`` to assemble it in (see :func:`publish_dir`).

    Creates the parent folders, and removes stale temporary siblings of ``target`` first.
    """
    t = Path(target)
    with output_errors(t, "create the folder"):
        ensure_dir(t.absolute().parent)
        clean_stale_temps(t)
        tmp = _temp_path(t)
        os.mkdir(tmp, 0o700)
    return tmp


def _rename_exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2(RENAME_EXCHANGE)``); False when not supported."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def publish_dir(tmp: Path, target: str | os.PathLike[str], *, replace: bool = False) -> None:
    """Rename the complete folder ``tmp`` to ``target`` atomically.

    Without ``replace`` an existing non-empty ``target`` is never touched: the rename itself refuses
    it (``rename(2)`` replaces only an empty folder), so two processes racing for one name cannot both
    win; the loser gets ``FileExistsError`` and keeps ``tmp``. With ``replace`` an existing folder is
    swapped out atomically (or, where the file system cannot swap, moved aside first: a crash in
    between leaves an ``-old-`` sibling that :func:`clean_stale_temps` puts back) and then deleted.

    Raises
    ------
    FileExistsError
        ``target`` exists and is not empty (only without ``replace``).
    OutputError
        Any other failure, naming ``target`` and the reason.
    """
    t = Path(target)
    try:
        os.rename(tmp, t)
        return
    except OSError as exc:
        if exc.errno == errno.ENOTDIR and os.path.lexists(t) and not t.is_dir():
            raise _output_error("create the folder", t, "a file of that name exists") from None
        if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
            raise _output_error("create the folder", t, os_reason(exc, t)) from None
        if not replace:
            raise FileExistsError(errno.EEXIST, "the folder exists and is not empty", str(t)) from None
    with output_errors(t, "replace the folder"):
        if _rename_exchange(tmp, t):
            shutil.rmtree(tmp, ignore_errors=True)  # tmp now holds the old content
            return
        old = _temp_path(t, "old")
        os.rename(t, old)
        os.rename(tmp, t)
        shutil.rmtree(old, ignore_errors=True)


# ------------------------------------------------------------------------------------------------ reading

def read_text(path: str | os.PathLike[str], *, what: str, max_bytes: int,
              error: Callable[[str], Exception]) -> str:
    """Read a UTF-8 text input file (a leading byte-order mark is dropped), at most ``max_bytes`` long.

    Parameters
    ----------
    path : path
        The file.
    what : str
        What the file should be, for messages (``"a scenario file (.toml)"``).
    max_bytes : int
        Larger files are refused before reading them.
    error : callable
        Builds the exception to raise from a message (e.g. a located ``ScenarioError``).

    Examples
    --------
    >>> read_text("/nonexistent/x.toml", what="a scenario file", max_bytes=10, error=ValueError)
    Traceback (most recent call last):
    ...
    ValueError: no such file (expected a scenario file)
    """
    p = Path(path)
    try:
        st = os.stat(p)
        if stat.S_ISDIR(st.st_mode):
            raise error(f"is a directory (expected {what})")
        if not stat.S_ISREG(st.st_mode):
            raise error(f"is not a regular file (expected {what}; pipes and devices are not read)")
        if st.st_size > max_bytes:
            raise error(f"is {_size(st.st_size)}; {what} may have at most {_size(max_bytes)} "
                        f"(see the limits in docs/reference.md)")
        with open(p, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except FileNotFoundError:
        raise error(f"no such file (expected {what})") from None
    except OSError as exc:
        raise error(f"cannot read it: {os_reason(exc, p)}") from None
    if len(data) > max_bytes:
        raise error(f"is larger than {_size(max_bytes)}; {what} may have at most that much")
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise error(f"is UTF-16 text (it starts with a UTF-16 byte-order mark); save it as UTF-8 ({what})")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]  # the UTF-8 byte-order mark some editors write: harmless, dropped
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise error(f"is not UTF-8 text: byte 0x{data[exc.start]:02x} at line {line}, column {col} "
                    f"(expected {what}, saved as UTF-8)") from None


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON (JSON has no NaN or Infinity)")


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) == len(pairs):  # the common case, at C speed
        return out
    out = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"duplicate key {k!r} in a JSON object")
        out[k] = v
    return out


def read_json(path: str | os.PathLike[str], *, what: str, max_bytes: int,
              error: Callable[..., Exception]) -> Any:
    """Read a strict JSON file: :func:`read_text`, then no NaN/Infinity, no repeated keys, bounded nesting.

    Errors are built by ``error(message)``, or ``error(message, line=L, column=C)`` where the JSON text
    has a located problem.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "x.json"
    >>> _ = p.write_text('{"a": NaN}')
    >>> read_json(p, what="a JSON file", max_bytes=100, error=ValueError)
    Traceback (most recent call last):
    ...
    ValueError: ('NaN is not valid JSON (JSON has no NaN or Infinity)', 1, 7)
    """
    text = read_text(path, what=what, max_bytes=max_bytes, error=error)
    collecting = gc.isenabled()
    gc.disable()  # JSON has no cycles: the collector's passes over millions of new lists tripled the time
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise error(f"not valid JSON: {exc.msg}", exc.lineno, exc.colno) from None
    except RecursionError:
        raise error(f"arrays or objects nested too deeply for {what}") from None
    except ValueError as exc:  # a duplicate key or a NaN/Infinity constant (located)
        for const in ("NaN", "-Infinity", "Infinity"):
            if str(exc).startswith(const):
                at = text.find(const)
                line, col = text.count("\n", 0, at) + 1, at - text.rfind("\n", 0, at)
                raise error(str(exc), line, col) from None
        raise error(str(exc)) from None
    finally:
        if collecting:
            gc.enable()


def _size(n: int) -> str:
    """Human-readable byte count.

    Examples
    --------
    >>> _size(512), _size(4 * 1024 * 1024), _size(1536)
    ('512 bytes', '4 MiB', '1.5 KiB')
    """
    if n < 1024:
        return f"{n} bytes"
    for unit in ("KiB", "MiB", "GiB", "TiB"):
        n_f = n / 1024
        if n_f < 1024 or unit == "TiB":
            return f"{n_f:.1f} {unit}".replace(".0 ", " ")
        n = int(n_f)
    return f"{n} bytes"  # pragma: no cover
