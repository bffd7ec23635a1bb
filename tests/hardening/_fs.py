"""Helpers of the hardening tests."""

from __future__ import annotations

from pathlib import Path


def leftovers(root: Path) -> list[Path]:
    """Temporary files or folders ltlrl left under ``root`` (there must be none)."""
    marks = (".ltlrl-tmp-", ".ltlrl-old-", ".ltlrl-lock")
    return [p for p in root.rglob("*") if any(m in p.name for m in marks)]
