"""The page of ``ltlrl show`` without a browser: the data it steps through, one file, bad input.

What the page *shows* in a browser is tested in tests/browser/; here the data behind it is checked
against the verifier and the automata (which state the automaton is in at each step, which edge was
taken, where the ✗ is), and the command line's sources and errors.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

from ltlrl.automata import translate
from ltlrl.cli import main
from ltlrl.ltl import evaluate
from ltlrl.render.graphviz import dot_available
from ltlrl.render.page import certificate_page, formula_page, inline_svg, write_page
from ltlrl.verify import verify_run
from ltlrl.verify.dot import certificate_automaton

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "verify" / "cases"

pytest.importorskip("matplotlib")
pytestmark = pytest.mark.skipif(not dot_available(), reason="Graphviz's dot is not installed")


def _data(page: str) -> dict[str, Any]:
    m = re.search(r'<script type="application/json" id="ltlrl-data">(.*?)</script>', page, flags=re.S)
    assert m is not None
    return dict(json.loads(m.group(1)))


def _edges_are_taken(aut: Any, steps: list[dict[str, Any]], loop: int | None, back: list[int]) -> None:
    """Every highlighted edge leaves a state of the step before, enters one of this step, and allows its
    letter; and every state of a step is reached by a highlighted edge."""
    before = [aut.initial]
    for step in steps:
        letter = frozenset(p for p in step["letter"].strip("{}∅").split(", ") if p)
        for k in step["edges"]:
            src, guard, dst = aut.edges[k]
            assert src in before and dst in step["states"] and evaluate(guard, [], [letter])
        assert {aut.edges[k][2] for k in step["edges"]} == set(step["states"])
        before = step["states"]
    if loop is not None:
        assert back or not steps[loop]["states"]  # a live run goes back into its cycle along some edge
        for k in back:
            assert aut.edges[k][0] in steps[-1]["states"] and aut.edges[k][2] in steps[loop]["states"]


def test_certified_page_follows_the_witness() -> None:
    cert = verify_run(CASES / "reach_avoid_5x5_ok")
    data = _data(certificate_page(cert))
    (run,) = data["runs"]
    assert run["verdict"] == "certified" and run["bad"] is None and data["grid"]
    steps = cert.witness.steps  # type: ignore[union-attr]
    assert [s["states"] for s in run["steps"]] == [[s.automaton] for s in steps]
    assert [s["positions"] for s in run["steps"]] == [[list(p) for p in s.positions] for s in steps]
    assert run["loop"] == len(cert.witness.prefix)  # type: ignore[union-attr]
    assert run["steps"][-1]["accepting"] and [s["level"] for s in run["steps"]][-1] == 2
    _edges_are_taken(certificate_automaton(cert), run["steps"], run["loop"], run["back_edges"])
    assert data["agents"] == ["r1", "r2"] and data["invariants"] == ["collision", "obs"]


@pytest.mark.parametrize("case", ["tiny_enters_obstacle", "two_collide", "tiny_loops_before_goal",
                                  "tiny_incomplete", "patrol_never_returns"])
def test_counterexample_pages_mark_the_failure(case: str) -> None:
    cert = verify_run(CASES / case)
    cex = cert.counterexample
    assert cex is not None
    page = certificate_page(cert)
    (run,) = _data(page)["runs"]
    assert run["verdict"] == "violated" and cex.reason in run["verdict_text"]
    aut = certificate_automaton(cert)
    # the page steps through the counterexample, its cycle unrolled until the automaton repeats too
    pre, cyc = len(cex.prefix), len(cex.cycle)
    unrolled = [cex.steps[k if k < pre else pre + (k - pre) % cyc] if cyc else cex.steps[k]
                for k in range(len(run["steps"]))]
    assert [s["positions"] for s in run["steps"]] == [[list(p) for p in s.positions] for s in unrolled]
    assert len(run["steps"]) >= len(cex.steps)
    # the page's automaton states are every state the automaton of φ can be in after each letter
    states: list[int] = [aut.initial]
    for s, shown in zip(unrolled, run["steps"], strict=True):
        states = sorted({q2 for q in states for q2 in aut.successors(q, frozenset(s.label))})
        assert shown["states"] == states
    if run["loop"] is not None:  # going round the cycle comes back to the same states
        assert (run["loop"] - pre) % cyc == 0 and run["loop"] >= pre
        letter = frozenset(unrolled[run["loop"]].label)
        assert sorted({q2 for q in states for q2 in aut.successors(q, letter)}) == \
            run["steps"][run["loop"]]["states"]
    _edges_are_taken(aut, run["steps"], run["loop"], run["back_edges"])
    if cex.kind == "task":
        assert run["bad"] is None and run["bad_loop"]  # the loop is what is wrong
    else:
        assert run["steps"][run["bad"]]["t"] == cex.at and not run["bad_loop"]
    if cex.kind == "invariant":
        assert run["steps"][run["bad"]]["violations"]
        assert 'id="mark-0"' in page  # the ✗ on the grid


def test_slippery_pages_say_what_the_verifier_checked() -> None:
    """With slip the page's verdict is the verifier's own: almost surely, or a probability below 1."""
    almost = _data(certificate_page(verify_run(CASES / "corridor_slip_violated")))
    assert almost["runs"][0]["verdict_text"] == (
        "✓ certified: the policy satisfies F goal and the invariants almost surely (with probability 1)")
    assert almost["title"] == "corridor_slip: a run of the certified policy (one path)"
    page = certificate_page(verify_run(CASES / "ledge_slip_likely"))  # P ≈ 0.973 < 1; forbidden = []
    assert '<span id="no-invariants">none: no proposition is forbidden' in page
    likely = _data(page)
    assert likely["runs"][0]["verdict_text"].startswith("✗ violated: P(task and safe) = 0.972992 < 1")
    assert likely["title"] == "ledge_slip: the most probable violating run (probability 0.025)"
    assert "<summary>the induced Markov chain" in page  # what ltlrl verify -o draws with slip
    surely_page = certificate_page(verify_run(CASES / "corridor_slip_violated", notion="surely"))
    surely = _data(surely_page)
    assert surely["runs"][0]["verdict_text"].startswith("✗ violated: some run of the Markov chain")
    assert "<summary>the product of the run with the automaton" in surely_page


def test_show_checks_what_verify_checks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`ltlrl show` takes verify's --min-probability / --surely, and its page says the same verdict."""
    page = tmp_path / "p.html"
    assert main(["show", str(CASES / "ledge_slip_likely"), "--min-probability", "0.9", "-o", str(page)]) == 0
    assert _data(page.read_text(encoding="utf-8"))["runs"][0]["verdict_text"] == (
        "✓ certified: the policy satisfies !obs U goal and the invariants with probability 0.972992 ≥ 0.9 "
        "(--min-probability)")
    assert main(["show", str(CASES / "walled_slip_ok"), "--surely", "-o", str(page)]) == 0
    verdict = _data(page.read_text(encoding="utf-8"))["runs"][0]["verdict_text"]
    assert "on every path of the Markov chain" in verdict
    capsys.readouterr()
    both = ["--surely", "--min-probability", "0.5"]
    assert main(["show", str(CASES / "tiny_ok"), *both, "-o", str(page)]) == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_formula_page_words_are_what_the_evaluator_says() -> None:
    data = _data(formula_page("a U b"))
    assert not data["grid"] and [r["verdict"] for r in data["runs"]] == ["accepted", "rejected"]
    aut = translate("a U b")
    for run in data["runs"]:
        _edges_are_taken(aut, run["steps"], run["loop"], run["back_edges"])
    patrol = _data(formula_page("G F a & G F b"))["runs"]
    # a cycle may enter the automaton in another state than it keeps: unrolled until both repeat
    for run in patrol:
        last = run["steps"][-1]["states"]
        letter = frozenset(p for p in run["steps"][run["loop"]]["letter"].strip("{}∅").split(", ") if p)
        assert sorted({q2 for q in last for q2 in translate("G F a & G F b").successors(q, letter)}) == \
            run["steps"][run["loop"]]["states"]
    forever_a = data["runs"][1]  # ({a})^ω: b never comes, so the loop is what is wrong
    assert forever_a["bad"] is None and forever_a["bad_loop"]
    assert "without an accepting state" in forever_a["bad_text"]
    dies = _data(formula_page("G a"))["runs"][1]  # a letter without a: no run of the automaton goes on
    assert dies["bad"] is not None and dies["steps"][dies["bad"]]["states"] == [] and not dies["bad_loop"]
    assert dies["bad_text"].startswith(f"t={dies['bad']}: no run of the automaton can read")


def test_page_is_one_file_with_everything_inline(tmp_path: Path) -> None:
    page = certificate_page(verify_run(CASES / "two_collide"))
    assert page.startswith("<!DOCTYPE html>") and page.count("<svg") >= 3
    assert "<?xml" not in page and "<!DOCTYPE svg" not in page and "<metadata>" not in page
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", page)
    assert 'id="aut_q0"' in page and 'id="robot-1"' in page and 'id="cell-0-0"' in page
    assert "function show(" in page and ".stage" in page  # the script and the style are in the page
    with pytest.raises(Exception, match=r"expected a file ending in \.html"):
        write_page(page, tmp_path / "x.txt")
    assert write_page(page, tmp_path / "x.html").read_text(encoding="utf-8") == page


def test_inline_svg_keeps_the_view_box_and_drops_the_rest() -> None:
    svg = ('<?xml version="1.0"?>\n<!DOCTYPE svg PUBLIC "x"\n "y">\n<!-- made by -->\n<svg width="10pt" '
           'height="5pt" viewBox="0 0 10 5" xmlns="http://www.w3.org/2000/svg"><metadata>m</metadata>'
           '<g/></svg>')
    assert inline_svg(svg) == '<svg viewBox="0 0 10 5" xmlns="http://www.w3.org/2000/svg"><g/></svg>'


def test_show_sources(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    planned = tmp_path / "opt"
    assert main(["plan", str(ROOT / "examples" / "reach_avoid_3x3.toml"), "--out", str(planned)]) == 0
    capsys.readouterr()
    assert main(["show", str(planned), "-o", str(tmp_path / "a.html")]) == 0  # a planner's run directory
    assert "the certified run of reach_avoid_3x3" in capsys.readouterr().out
    scenario = ROOT / "examples" / "reach_avoid_3x3.toml"
    assert main(["show", str(scenario), "-o", str(tmp_path / "b.html")]) == 0
    assert _data((tmp_path / "b.html").read_text(encoding="utf-8")) == \
        _data((tmp_path / "a.html").read_text(encoding="utf-8"))  # a scenario: its optimal plan, the same
    d = CASES / "tiny_ok"
    assert main(["show", "--scenario", str(d / "scenario.toml"), "--policy", str(d / "policy.json"), "-o",
                 str(tmp_path / "c.html"), "--title", "my run"]) == 0
    assert "<title>my run</title>" in (tmp_path / "c.html").read_text(encoding="utf-8")
    assert main(["show", str(CASES / "tiny_enters_obstacle"), "-o", str(tmp_path / "d.html")]) == 0
    out = capsys.readouterr().out
    assert "the counterexample of tiny" in out and "file://" in out


BAD = [
    ([], "missing what to show"),
    (["--formula", "F (a &"], "^"),
    (["/nonexistent/run"], "is not a run directory"),
    ([str(CASES / "tiny_ok"), "--policy", "p.json"], "not both"),
    (["--scenario", "s.toml"], "missing --policy"),
    (["--formula", "F a", str(CASES / "tiny_ok")], "give it alone"),
    ([str(CASES / "tiny_ok"), "--invariant", "gaol"], "did you mean 'goal'?"),
]


@pytest.mark.parametrize(("args", "message"), BAD)
def test_show_bad_input(args: list[str], message: str, tmp_path: Path,
                        capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "page.html"
    assert main(["show", *args, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_show_needs_an_html_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", str(CASES / "tiny_ok"), "-o", str(tmp_path / "page.png")]) == 2
    assert "expected a file ending in .html" in capsys.readouterr().err
    assert main(["show", str(CASES / "tiny_ok")]) == 2  # -o is required
    assert "-o/--output" in capsys.readouterr().err
