"""examples/tutorial.ipynb runs top to bottom in a fresh kernel and shows its pictures (notebook extras).

Skipped cleanly when nbformat, nbclient or ipykernel are missing (``pip install nbformat nbclient
ipykernel``), or when Graphviz's ``dot`` or matplotlib is missing (the notebook draws with both).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from ltlrl.render.graphviz import dot_available

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOK = ROOT / "examples" / "tutorial.ipynb"

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")
pytest.importorskip("matplotlib")
pytestmark = pytest.mark.skipif(not dot_available(), reason="Graphviz's dot is not installed")


def _outputs(cell: Any, kind: str) -> list[str]:
    found = []
    for out in cell.get("outputs", []):
        data = out.get("data", {})
        if kind in data:
            found.append(data[kind])
        if kind == "text/plain" and out.get("output_type") == "stream":
            found.append(out.get("text", ""))
    return found


def test_notebook_is_small_and_stored_without_outputs() -> None:
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert 8 <= len(code) <= 30
    assert all(not c.get("outputs") and c.get("execution_count") is None for c in code), \
        "commit the notebook without outputs (Kernel > Restart & Clear Output)"
    headings = [c.source.splitlines()[0] for c in nb.cells
                if c.cell_type == "markdown" and c.source.startswith("## ")]
    tutorial = (ROOT / "docs" / "tutorial.md").read_text(encoding="utf-8")
    for h in headings:  # the notebook mirrors the tutorial's sections
        assert h in tutorial, f"notebook section {h!r} is not a tutorial section"
    assert len(headings) == 8


def test_notebook_executes(tmp_path: Path) -> None:
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                                     resources={"metadata": {"path": str(ROOT / "examples")}})
    client.execute()
    code = [c for c in nb.cells if c.cell_type == "code"]
    errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, errors
    svgs = [s for c in code for s in _outputs(c, "image/svg+xml")]
    assert len(svgs) >= 7, "the automata, scenario, curve, certificate and plan should display as SVG"
    text = "\n".join(t for c in code for t in _outputs(c, "text/plain"))
    assert "certified: the policy satisfies F goal1 & F goal2 & G !obs & G !collision" in text
    assert "violated - t=2: agent r1 enters obstacle at (1, 1)" in text
    assert "gap:" in text
