"""bench/gamma_effect.py: exact value propagation for low and suitable gamma, and the figure it writes."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "bench" / "gamma_effect.py"


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("_bench_gamma_effect", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("gamma", [0.5, 0.95])
def test_value_iteration_is_gamma_to_the_distance(gamma: float) -> None:
    bench = _load()
    dist = bench.bfs_distance(bench.GRID)
    values = bench.value_iteration(bench.GRID, gamma)
    walls = np.array([[ch == "#" for ch in row] for row in bench.GRID])
    assert np.isnan(values[walls]).all() and np.isnan(dist[walls]).all()
    away = ~walls & (dist > 0)
    np.testing.assert_allclose(values[away], gamma ** (dist[away] - 1), atol=1e-10)
    # the walls make some cells farther than their Manhattan distance
    goal = np.argwhere(np.array([[ch == "G" for ch in row] for row in bench.GRID]))[0]
    rows, cols = np.indices(dist.shape)
    manhattan = np.abs(rows - goal[0]) + np.abs(cols - goal[1])
    assert (dist[away] > manhattan[away]).any()


def test_script_prints_table_and_writes_figure(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, str(SCRIPT), "--out", str(tmp_path)], capture_output=True,
                          text=True, check=True, timeout=120)
    png = tmp_path / "gamma_effect.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob("*.tmp"))
    out = done.stdout
    assert "| 8 | 0.007812 | 0.6983 |" in out  # 0.5**7 and 0.95**7
    assert "γ = 0.5: V* falls below 1% of the goal reward from distance 8 on" in out
    assert "γ = 0.95: V* falls below 1% of the goal reward from distance 91 on" in out
    assert "Command: python bench/gamma_effect.py --out" in out


def test_script_rejects_bad_gamma(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, str(SCRIPT), "--out", str(tmp_path), "--gammas", "1.5"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "--gammas must be in (0, 1), got 1.5" in done.stderr
    assert not list(tmp_path.iterdir())
