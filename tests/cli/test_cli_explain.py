"""``ltlrl explain``: the walk-through's claims are re-checked, pictures are written, bad input exits 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from ltlrl.cli import main
from ltlrl.cli.explain import explain_text


@pytest.mark.parametrize("formula", ["F a", "G F a", "a U b", "F a & F b & G !c", "G (a -> F b)"])
def test_walkthrough_sections_and_checked_words(formula: str) -> None:
    text, pictures = explain_text(formula)
    for heading in ("1. Parse tree", "2. Negation normal form", "3. Büchi automaton",
                    "4. Strongly connected components", "5. Example words"):
        assert heading in text
    assert "accepted:" in text and "rejected:" in text
    assert "(evaluator agrees: False)" not in text
    assert text.count("(evaluator agrees: True)") == 2
    assert all(dot.startswith("digraph") for dot in pictures.values())


def test_unsatisfiable_and_valid_formulas_are_explained() -> None:
    text, _ = explain_text("a & !a")
    assert "unsatisfiable" in text
    text, _ = explain_text("a | !a")
    assert "valid" in text


def test_parse_tree_shows_precedence() -> None:
    text, _ = explain_text("F a & G b")
    tree = text.split("1. Parse tree")[1].split("2.")[0]
    lines = [x.strip() for x in tree.strip().splitlines()]
    assert lines[1].startswith("&")  # the conjunction is the root: (F a) & (G b)


def test_cli_writes_pictures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["explain", "G F a", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Pictures:" in out
    assert (tmp_path / "automaton.dot").read_text().startswith("digraph")
    assert (tmp_path / "levels.dot").exists() and (tmp_path / "negation.dot").exists()


def test_bad_formula_exits_2_with_caret(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["explain", "F (a &"]) == 2
    err = capsys.readouterr().err
    assert "error" in err and "^" in err and "Traceback" not in err
