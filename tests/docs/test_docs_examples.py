"""Every script in examples/ runs (from the repository root, as the docs say) and does what it claims."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = sorted((ROOT / "examples").glob("*.py"))


@pytest.mark.parametrize("script", SCRIPTS, ids=[p.name for p in SCRIPTS])
def test_example_script_runs(script: Path) -> None:
    proc = subprocess.run([sys.executable, str(script.relative_to(ROOT))], cwd=ROOT, capture_output=True,
                          text=True, timeout=300, check=False)
    assert proc.returncode == 0, f"{script.name} exited {proc.returncode}:\n{proc.stdout}\n{proc.stderr}"
    assert proc.stdout.strip(), f"{script.name} printed nothing"


def test_quickstart_reports_a_certified_plan_and_a_nonnegative_gap() -> None:
    proc = subprocess.run([sys.executable, "examples/quickstart.py", "examples/single_agent_3x3.toml"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == "single_agent_3x3: F goal & G !obs"
    assert any(line.startswith("certified:") for line in lines)
    gap = next(line for line in lines if line.startswith("optimality gap:"))
    assert int(gap.split()[2]) >= 0  # a learned plan can never beat the exact optimum


def test_quickstart_bad_input_is_one_clear_message(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "examples/quickstart.py", str(tmp_path / "missing.toml")],
                          cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "missing.toml" in proc.stderr
