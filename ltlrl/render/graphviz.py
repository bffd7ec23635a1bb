"""Turn DOT text into SVG/PNG/PDF files with Graphviz's ``dot`` binary, or explain how to install it."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from ltlrl._io import atomic_write_bytes, atomic_write_text
from ltlrl.errors import DependencyNotInstalled, LtlrlError

__all__ = ["IMAGE_FORMATS", "dot_available", "render_dot"]

#: File suffixes rendered with ``dot``; ``.dot``/``.gv`` are written as text.
IMAGE_FORMATS = ("svg", "png", "pdf")

_INSTALL = (
    "Graphviz's 'dot' program is needed to write images: install it with "
    "'apt-get install graphviz' (Debian/Ubuntu), 'brew install graphviz' (macOS) or "
    "'conda install -c conda-forge graphviz'; or ask for DOT text instead (--dot, or an -o FILE.dot)."
)


def dot_available() -> bool:
    """True when the Graphviz ``dot`` binary is on PATH."""
    return shutil.which("dot") is not None


def dot_to_image(dot: str, fmt: str, *, timeout: float = 60.0) -> bytes:
    """Run ``dot -T<fmt>`` on ``dot`` and return the image bytes."""
    exe = shutil.which("dot")
    if exe is None:
        raise DependencyNotInstalled(_INSTALL)
    proc = subprocess.run([exe, f"-T{fmt}"], input=dot.encode("utf-8"), capture_output=True,
                          timeout=timeout, check=False)
    if proc.returncode != 0:
        err = proc.stderr.decode(errors="replace").strip()
        raise LtlrlError(f"dot failed (exit {proc.returncode}): {err}")
    return proc.stdout


def render_dot(dot: str, path: str | os.PathLike[str]) -> Path:
    """Write ``dot`` to ``path``: as text for ``.dot``/``.gv``, else as an image by its suffix.

    Raises
    ------
    LtlrlError
        For an unknown suffix (the message lists the known ones).
    DependencyNotInstalled
        When an image is asked for and ``dot`` is not installed.
    """
    target = Path(path)
    suffix = target.suffix.lower().lstrip(".")
    if suffix in ("dot", "gv"):
        atomic_write_text(target, dot)
        return target
    if suffix not in IMAGE_FORMATS:
        raise LtlrlError(
            f"cannot render to {str(target)!r}: expected a file ending in "
            f"{', '.join('.' + s for s in ('dot', 'gv', *IMAGE_FORMATS))}"
        )
    atomic_write_bytes(target, dot_to_image(dot, suffix))
    return target
