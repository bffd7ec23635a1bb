"""Atomic file writing and hashing shared by the commands that write files."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = [
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "dumps_json",
    "sha256_bytes",
    "sha256_text",
]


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


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename.

    A crash leaves either the old file or the new one, never a half-written file.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600 files; give the usual mode
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Atomically write ``text`` (UTF-8) to ``path``."""
    atomic_write_bytes(path, text.encode("utf-8"))


def _is_flat(obj: Any) -> bool:
    """True for scalars and lists of scalars / of lists of scalars (printed on one line)."""
    if isinstance(obj, list):
        return all(not isinstance(x, dict | list) or (isinstance(x, list) and all(
            not isinstance(y, dict | list) for y in x)) for x in obj)
    return not isinstance(obj, dict)


def dumps_json(obj: Any, *, width: int = 100) -> str:
    """Indented, key-sorted JSON where short flat lists stay on one line (stable, readable bytes).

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

    def enc(o: Any, level: int) -> str:
        pad = "  " * (level + 1)
        end = "  " * level
        if isinstance(o, dict):
            if not o:
                return "{}"
            if all(_is_flat(v) for v in o.values()):
                inline = json.dumps({str(k): o[k] for k in sorted(o, key=str)}, ensure_ascii=False)
                if len(inline) + len(pad) <= width:
                    return inline
            items = [f"{pad}{json.dumps(str(k), ensure_ascii=False)}: {enc(o[k], level + 1)}"
                     for k in sorted(o, key=str)]
            return "{\n" + ",\n".join(items) + "\n" + end + "}"
        if isinstance(o, list | tuple):
            o = list(o)
            if not o:
                return "[]"
            if _is_flat(o):
                inline = json.dumps(o, ensure_ascii=False)
                if len(inline) + len(pad) <= width:
                    return inline
            return "[\n" + ",\n".join(pad + enc(x, level + 1) for x in o) + "\n" + end + "]"
        return json.dumps(o, ensure_ascii=False)

    return enc(obj, 0)


def atomic_write_json(path: str | os.PathLike[str], obj: Any) -> None:
    """Atomically write ``obj`` as :func:`dumps_json` text with a final newline (stable bytes)."""
    atomic_write_text(path, dumps_json(obj) + "\n")
