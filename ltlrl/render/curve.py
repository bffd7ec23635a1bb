"""Learning-curve pictures: return and automaton progress per episode (matplotlib, imported lazily)."""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import numpy as np

from ltlrl._io import atomic_write_bytes
from ltlrl.errors import DependencyNotInstalled, LtlrlError

__all__ = ["curve_figure", "draw_curve", "moving_average"]


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average (the first points average what exists so far).

    Examples
    --------
    >>> moving_average(np.array([1.0, 3.0, 5.0, 7.0]), 2).tolist()
    [1.0, 2.0, 4.0, 6.0]
    """
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0 or window <= 1:
        return v.copy()
    c = np.cumsum(np.insert(v, 0, 0.0))
    out = np.empty_like(v)
    k = np.arange(1, v.size + 1)
    lo = np.maximum(0, k - window)
    out[:] = (c[k] - c[lo]) / (k - lo)
    return out


def _plt() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise DependencyNotInstalled("drawing learning curves needs matplotlib: "
                                     "pip install 'ltlrl[plot]'") from exc
    return plt


def curve_figure(curve: Any, *, title: str | None = None, certified_at: int | None = None) -> Any:
    """A two-panel figure: episode return (and its moving average) and highest progress level reached.

    ``curve`` is a :class:`ltlrl.learning.Curve` (``episode_return``, ``episode_progress``,
    ``episode_end`` arrays and ``max_level``); ``certified_at`` (environment steps) draws a vertical line
    where the learner's check first held.
    """
    plt = _plt()
    ret = np.asarray(curve.episode_return, dtype=np.float64)
    prog = np.asarray(curve.episode_progress, dtype=np.float64)
    x = np.asarray(curve.episode_end, dtype=np.float64)
    window = max(1, ret.size // 20)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    marker = "o" if ret.size < 40 else None
    if ret.size:
        ax1.plot(x, ret, color="#9bb8d3", lw=0.8, marker=marker, ms=3, label="episode return")
        ax2.plot(x, prog, color="#9bd3a6", lw=0.8, marker=marker, ms=3, label="highest level reached")
        if window > 1:
            ax1.plot(x, moving_average(ret, window), color="#1f4e79", lw=1.6, label=f"mean of {window}")
            ax2.plot(x, moving_average(prog, window), color="#1e7b34", lw=1.6, label=f"mean of {window}")
    if certified_at is not None:
        for ax in (ax1, ax2):
            ax.axvline(certified_at, color="#888888", ls="--", lw=1.0)
        ax2.text(certified_at, 0.02, " plan first checked", transform=ax2.get_xaxis_transform(),
                 fontsize=8, color="#555555")
    else:
        ax1.text(0.5, 0.5, "no episode finished", ha="center", va="center", transform=ax1.transAxes)
    ax1.set_ylabel("return")
    ax1.legend(loc="lower right", fontsize=8)
    ax2.set_ylabel("automaton progress")
    ax2.set_xlabel("environment steps")
    ax2.set_ylim(-0.2, max(1, int(curve.max_level)) + 0.2)
    ax2.legend(loc="lower right", fontsize=8)
    if title:
        ax1.set_title(title)
    fig.tight_layout()
    return fig


def draw_curve(curve: Any, path: str | os.PathLike[str], *, title: str | None = None,
               certified_at: int | None = None) -> Path:
    """Write :func:`curve_figure` to ``path`` (``.png``, ``.svg``, ``.pdf``) atomically, stable bytes."""
    p = Path(path)
    fmt = p.suffix.lower().lstrip(".")
    if fmt not in ("png", "svg", "pdf"):
        raise LtlrlError(f"cannot write a learning curve to {str(p)!r}: the suffix must be .png, .svg "
                         f"or .pdf")
    plt = _plt()
    fig = curve_figure(curve, title=title, certified_at=certified_at)
    buf = io.BytesIO()
    meta: dict[str, Any] = {"Software": None} if fmt == "png" else {"Creator": None}
    if fmt in ("svg", "pdf"):
        meta["Date"] = None
    import matplotlib

    with matplotlib.rc_context({"svg.hashsalt": "ltlrl"}):
        fig.savefig(buf, format=fmt, metadata=meta)
    plt.close(fig)
    atomic_write_bytes(p, buf.getvalue())
    return p
