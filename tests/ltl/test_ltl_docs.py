"""docs/ltl.md stays true: its Python example runs and every row of its lasso table is checked."""

from __future__ import annotations

import doctest
import re
from pathlib import Path

import pytest

from ltlrl.ltl import evaluate, parse, to_string

DOC = Path(__file__).resolve().parents[2] / "docs" / "ltl.md"


def _letters(cell: str) -> list[frozenset[str]]:
    return [frozenset() if tok == "∅" else frozenset(tok.strip("{}").split(","))
            for tok in cell.replace("`", "").split()]


def _rows() -> list[tuple[str, str, str, str]]:
    text = DOC.read_text(encoding="utf-8")
    table = text.split("| Formula | prefix | cycle | Holds? | Why |")[1].split("\n\n")[0]
    rows = []
    for line in table.strip().splitlines()[1:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        rows.append((cells[0].strip("`"), cells[1], cells[2], cells[3]))
    return rows


def test_doc_examples_run() -> None:
    result = doctest.testfile(str(DOC), module_relative=False, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize(("formula", "prefix", "cycle", "verdict"), _rows())
def test_semantics_table(formula: str, prefix: str, cycle: str, verdict: str) -> None:
    assert verdict in ("yes", "no")
    assert evaluate(parse(formula), _letters(prefix), _letters(cycle)) is (verdict == "yes")


def test_precedence_table() -> None:
    text = DOC.read_text(encoding="utf-8").split("## Precedence")[1].split("Notes:")[0]
    pairs = re.findall(r"\| `([^`]+)` \| `([^`]+)` \|\n", text)
    assert len(pairs) >= 5
    for example, reading in ((x.replace("\\|", "|"), y.replace("\\|", "|")) for x, y in pairs):
        assert parse(example) == parse(reading), (example, reading)
        assert to_string(parse(reading)) == to_string(parse(example))
