"""Run every benchmark and regenerate docs/benchmarks.md: the same as ``ltlrl bench`` (same options).

Run:  python bench/run_all.py [--quick] [--seeds 5] [--jobs 2] [--out bench-results/]
                              [--lcrl-python /tmp/lcrl-venv/bin/python]
Works without installing ltlrl (it puts the repository on sys.path).
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ltlrl.cli import main  # noqa: E402

__all__ = ["main"]

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
