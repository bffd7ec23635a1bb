"""The API reference builds from the docstrings with the README's pdoc command, without warnings.

pdoc documents a package's submodules only when they are listed in its ``__all__`` (or named on the
command line), so the README's command names every public subpackage; this test runs exactly that
command (into a temporary folder) and checks one page per subpackage.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SUBPACKAGES = ("ltl", "automata", "envs", "learning", "verify", "plan", "render", "policy")


def readme_pdoc_command() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    found = re.findall(r"`(python3 -m pdoc [^`]+)`", text)
    assert len(found) == 1, f"expected one pdoc command in README.md, found {found}"
    argv = shlex.split(found[0])
    assert argv[-2:] == ["-o", "docs/api"], found[0]
    return argv


def test_pdoc_builds_the_api_reference(tmp_path: Path) -> None:
    pytest.importorskip("pdoc")
    argv = readme_pdoc_command()
    out = tmp_path / "api"
    cmd = [sys.executable, *argv[1:-1], str(out)]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    warnings = [line for line in proc.stderr.splitlines() if "warn" in line.lower()]
    assert not warnings, "pdoc warned:\n" + "\n".join(warnings[:20])
    assert (out / "index.html").is_file() and (out / "ltlrl.html").is_file()
    top = (out / "ltlrl.html").read_text(encoding="utf-8")
    for name in ("translate", "load_scenario", "learn", "verify_policy", "plan"):
        assert name in top, f"{name} is missing from the API reference's front page"
    missing = [s for s in SUBPACKAGES if not (out / "ltlrl" / f"{s}.html").is_file()]
    assert not missing, (
        f"the API reference has no page for ltlrl.{', ltlrl.'.join(missing)}: pdoc only follows submodules "
        f"listed in ltlrl.__all__, so name them in the README's command, e.g. "
        f"'python3 -m pdoc ltlrl ltlrl.ltl ltlrl.automata ltlrl.envs ltlrl.learning ltlrl.verify "
        f"ltlrl.render ltlrl.policy ltlrl.config ltlrl.errors -o docs/api'"
    )
    automata = (out / "ltlrl" / "automata.html").read_text(encoding="utf-8")
    assert "BuchiAutomaton" in automata and "progress_levels" in automata
