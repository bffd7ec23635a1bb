"""The step-through page of ``ltlrl show``: one self-contained HTML file, no server, no network.

A page steps through a run — the certified run of a policy, a counterexample, a planner's optimal plan,
or the accepted and rejected example words of ``ltlrl explain``: the grid with the robots at step ``t``
(the picture ``ltlrl verify --plan-png`` draws, its robots moved by the page), the automaton of φ (the
picture ``ltlrl translate -o`` draws) with the current state highlighted and the edge just taken, the
letter just read, the progress level, the invariants, and the ✗ step of a failing run. Controls:
play/pause, next/previous, first/last, a slider, a clickable timeline, and the keyboard (← →, space,
Home, End). The pictures are inline SVG from the same renderers the command line uses; the script is a
few hundred lines of plain JavaScript in the page (``ltlrl/render/_page/``); nothing is fetched.
"""

from __future__ import annotations

import html
import json
import os
import re
from collections.abc import Iterable, Sequence
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltlrl._io import atomic_write_text
from ltlrl._style import CYCLE, PREFIX, VIOLATION, letter_text, robot_colour
from ltlrl.errors import DependencyNotInstalled, LtlrlError

if TYPE_CHECKING:
    from ltlrl.automata import BuchiAutomaton
    from ltlrl.ltl import Formula
    from ltlrl.verify import Certificate

__all__ = ["PAGE_INTERVAL_MS", "certificate_page", "formula_page", "write_page"]

#: Milliseconds per step when playing.
PAGE_INTERVAL_MS = 900

#: Id prefix of the automaton's SVG elements on the page.
_AUT = "aut_"


def _asset(name: str) -> str:
    return resources.files("ltlrl.render").joinpath("_page", name).read_text(encoding="utf-8")


def inline_svg(svg: str) -> str:
    """SVG text ready to sit inside HTML: no XML prolog, DOCTYPE, comments or metadata, no fixed size.

    The ``viewBox`` is kept, so the picture scales to its column.

    Examples
    --------
    >>> inline_svg('<?xml version="1.0"?>\\n<!-- x -->\\n<svg width="9pt" height="5pt" viewBox="0 0 10 5"/>')
    '<svg viewBox="0 0 10 5"/>'
    """
    svg = re.sub(r"<\?xml.*?\?>", "", svg, flags=re.S)
    svg = re.sub(r"<!DOCTYPE.*?>", "", svg, flags=re.S)
    svg = re.sub(r"<!--.*?-->", "", svg, flags=re.S)
    svg = re.sub(r"<metadata>.*?</metadata>", "", svg, flags=re.S)
    svg = re.sub(r"(<svg\b[^>]*?)\s+width=\"[^\"]*\"", r"\1", svg, count=1)
    svg = re.sub(r"(<svg\b[^>]*?)\s+height=\"[^\"]*\"", r"\1", svg, count=1)
    return svg.strip()


def _holds(guard: Formula, letter: frozenset[str]) -> bool:
    from ltlrl.ltl import evaluate

    return bool(evaluate(guard, [], [letter]))


def _walk(aut: BuchiAutomaton, letters: Sequence[frozenset[str]], fixed: Sequence[int] | None,
          ) -> tuple[list[list[int]], list[list[int]]]:
    """Per step, the automaton states after reading the letter, and the edges (indices) just taken.

    ``fixed`` gives one state per step (an accepting run chosen by the verifier); otherwise the set of
    all states the automaton can be in (empty once no run can read the word any further).
    """
    states: list[list[int]] = []
    edges: list[list[int]] = []
    before = [aut.initial]
    for t, letter in enumerate(letters):
        if fixed is not None:
            now = [fixed[t]]
        else:
            now = sorted({q2 for q in before for q2 in aut.successors(q, letter)})
        taken = [k for k, (src, guard, dst) in enumerate(aut.edges)
                 if src in before and dst in now and _holds(guard, letter)]
        states.append(now)
        edges.append(taken)
        before = now
    return states, edges


#: At most this many rounds of a cycle are unrolled while waiting for the automaton to repeat.
_MAX_ROUNDS = 64


def _unroll(aut: BuchiAutomaton, letters: Sequence[frozenset[str]], loop: int) -> tuple[list[int], int]:
    """Step indices of the lasso unrolled until the automaton's set of states repeats with the cycle.

    On ``prefix · cycle^ω`` the states an automaton can be in are periodic only from some round of the
    cycle on (reading the cycle once may leave it elsewhere than it entered). Returns the indices into
    ``letters`` of the prefix and as many rounds of the cycle as it takes, and where the repeating part
    starts, so that stepping past the end goes back to the same states.

    Examples
    --------
    >>> from ltlrl.automata import translate
    >>> aut = translate("G F a & G F b", backend="builtin")  # reading {a} forever after {b}
    >>> _unroll(aut, [frozenset({"b"}), frozenset({"a"})], 1)  # states 2, then 0 (accepting), then 1, 1, …
    ([0, 1, 1, 1], 3)

    (After :data:`_MAX_ROUNDS` rounds without a repetition the last round is taken as the cycle.)
    """
    cycle = list(range(loop, len(letters)))
    order = list(range(loop))
    now = {aut.initial}
    for k in order:
        now = {q2 for q in now for q2 in aut.successors(q, letters[k])}
    seen: dict[frozenset[int], int] = {}
    for _ in range(_MAX_ROUNDS):
        key = frozenset(now)
        if key in seen:
            return order, seen[key]
        seen[key] = len(order)
        for k in cycle:
            now = {q2 for q in now for q2 in aut.successors(q, letters[k])}
            order.append(k)
    return order, len(order) - len(cycle)


def _back_edges(aut: BuchiAutomaton, states: Sequence[Sequence[int]], letters: Sequence[frozenset[str]],
                loop: int | None) -> list[int]:
    """The edges from the last step back into the cycle's first step (the lasso closing)."""
    if loop is None or not states:
        return []
    last, first, letter = set(states[-1]), set(states[loop]), letters[loop]
    return [k for k, (src, guard, dst) in enumerate(aut.edges)
            if src in last and dst in first and _holds(guard, letter)]


def _level_of(levels: dict[int, int | None] | None, states: Iterable[int]) -> int | None:
    if levels is None:
        return None
    live = [lv for q in states if (lv := levels.get(q)) is not None]
    return max(live) if live else None


def _run_data(aut: BuchiAutomaton, letters: Sequence[frozenset[str]], *, loop: int | None,
              fixed: Sequence[int] | None, levels: dict[int, int | None] | None, name: str, verdict: str,
              verdict_text: str, positions: Sequence[Sequence[Sequence[int]]] | None = None,
              options: Sequence[Sequence[str | None]] | None = None, forbidden: Sequence[str] = (),
              bad: int | None = None, bad_text: str = "", bad_loop: bool = False) -> dict[str, Any]:
    run_loop = loop  # where the robots' cycle starts (the automaton's may start rounds later)
    if fixed is None and loop is not None:  # the automaton's states repeat with the cycle only later
        order, loop = _unroll(aut, letters, loop)
        letters = [letters[k] for k in order]
        positions = [positions[k] for k in order] if positions is not None else None
        options = [options[k] for k in order] if options is not None else None
    states, edges = _walk(aut, letters, fixed)
    steps = []
    for t, letter in enumerate(letters):
        steps.append({
            "t": t,
            "letter": letter_text(letter),
            "states": states[t],
            "edges": edges[t],
            "level": _level_of(levels, states[t]),
            "accepting": any(q in aut.accepting for q in states[t]),
            "violations": [p for p in forbidden if p in letter],
            "positions": [list(p) for p in positions[t]] if positions is not None else [],
            "options": list(options[t]) if options is not None else [],
        })
    return {"name": name, "verdict": verdict, "verdict_text": verdict_text, "steps": steps, "loop": loop,
            "run_loop": run_loop,
            "back_edges": _back_edges(aut, states, letters, loop), "bad": bad, "bad_text": bad_text,
            "bad_loop": bad_loop}


def _levels_if_meaningful(aut: BuchiAutomaton) -> dict[int, int | None] | None:
    from ltlrl.automata import progress_levels

    levels = progress_levels(aut)
    return levels if len({lv for lv in levels.values() if lv is not None}) > 1 else None


def _automaton_svg(aut: BuchiAutomaton, title: str, levels: dict[int, int | None] | None) -> str:
    from ltlrl.render.notebook import dot_svg

    svg = dot_svg(aut.to_dot(title=title, levels=levels, id_prefix=_AUT))
    if svg is None:
        raise DependencyNotInstalled("the page draws the automaton with Graphviz's 'dot' program: install it "
                                     "(apt-get install graphviz, brew install graphviz, or conda install -c "
                                     "conda-forge graphviz)")
    return inline_svg(svg)


def certificate_page(cert: Certificate, *, title: str | None = None) -> str:
    """The page stepping through the run of a certificate: its witness, or its counterexample.

    Raises
    ------
    ValueError
        For a certificate read back from JSON (it holds no model to draw).
    DependencyNotInstalled
        Without Graphviz's ``dot`` or matplotlib.
    """
    from ltlrl.render.notebook import figure_svg
    from ltlrl.render.pictures import picture_dot, run_figure, run_lasso
    from ltlrl.verify.dot import certificate_automaton

    if cert.induced_system is None:
        raise ValueError("this certificate holds no model (it was read back from JSON); re-run the verifier")
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise DependencyNotInstalled("the page draws the grid with matplotlib: pip install 'ltlrl[plot]'") \
            from None
    world = cert.induced_system.world
    aut = certificate_automaton(cert)
    lasso = run_lasso(cert)
    steps = lasso.steps
    letters = [frozenset(s.label) for s in steps]
    loop = len(lasso.prefix) if lasso.cycle else None
    levels = _levels_if_meaningful(aut)
    forbidden = [k[1:] for k in cert.invariants]
    cex = cert.counterexample
    summary = cert.explain().splitlines()[0]  # the verifier's own verdict, in its own words
    if cert.certified or cex is None:
        verdict, text = "certified", f"✓ {summary}"
        if cert.plan_cost is not None and cert.deterministic:
            text += f" (prefix {cert.plan_cost[0]} + cycle {cert.plan_cost[1]} steps)"
        bad, bad_text, bad_loop = None, "", False
        fixed = [s.automaton for s in steps] if lasso.automaton_of == "phi" else None
        name = "the certified run" if cert.deterministic else "a run of the certified policy (one path)"
    else:
        verdict, text = "violated", f"✗ {summary}"
        bad = next((k for k, s in enumerate(steps) if s.t == cex.at), None) if cex.at is not None else None
        bad_text, bad_loop, fixed = cex.reason, cex.kind == "task", None
        name = "the counterexample"
        if cex.probability is not None:  # a Markov chain's most probable violating prefix
            from ltlrl.verify.certificate import format_probability

            name = f"the most probable violating run (probability {format_probability(cex.probability)})"
    run = _run_data(aut, letters, loop=loop, fixed=fixed, levels=levels, name=name, verdict=verdict,
                    verdict_text=text, positions=[s.positions for s in steps],
                    options=[s.options for s in steps], forbidden=forbidden, bad=bad, bad_text=bad_text,
                    bad_loop=bad_loop)
    grid_svg = inline_svg(figure_svg(run_figure(cert)))
    aut_svg = _automaton_svg(aut, f"automaton of φ = {cert.formula}", levels)
    from ltlrl.render.notebook import dot_svg

    product_text, product_what = picture_dot(cert)  # what ltlrl verify -o draws
    product = dot_svg(product_text)
    data = {
        "title": title or f"{cert.scenario_name}: {name}",
        "task": cert.formula,
        "grid": True,
        "agents": list(world.agent_names),
        "colours": [robot_colour(i) for i in range(world.n_agents)],
        "invariants": forbidden,
        "automaton": {"prefix": _AUT, "of": "φ"},
        "interval_ms": PAGE_INTERVAL_MS,
        "runs": [run],
        "product_what": product_what,
    }
    return _html(data, grid_svg=grid_svg, aut_svg=aut_svg,
                 product_svg=inline_svg(product) if product else None)


def formula_page(formula: str | Formula, *, backend: str = "auto") -> str:
    """The page of ``ltlrl explain``: an accepted and a rejected lasso word, stepped through the automaton.

    Raises
    ------
    FormulaSyntaxError
        For a formula that does not parse.
    DependencyNotInstalled
        Without Graphviz's ``dot``.
    """
    from ltlrl.automata import translate
    from ltlrl.ltl import Not, evaluate, parse, to_string

    f = parse(formula) if isinstance(formula, str) else formula
    text = to_string(f)
    aut = translate(f, backend=backend)
    neg = translate(Not(f), backend=backend)
    levels = _levels_if_meaningful(aut)
    runs = []
    for word, kind in ((aut.accepting_lasso(), "accepted"), (neg.accepting_lasso(), "rejected")):
        if word is None:
            continue
        prefix, cycle = list(word[0]), list(word[1])
        if evaluate(f, prefix, cycle) != (kind == "accepted"):  # pragma: no cover - the translator's bug
            raise LtlrlError(f"the {kind} example word of {text!r} disagrees with the lasso semantics")
        letters = [*prefix, *cycle]
        states, _edges = _walk(aut, letters, None)
        dead = next((t for t, s in enumerate(states) if not s), None)
        if kind == "accepted":
            vt, bad_text = f"✓ accepted: this word satisfies {text}", ""
        elif dead is not None:
            vt = f"✗ rejected: this word violates {text}"
            bad_text = f"t={dead}: no run of the automaton can read {letter_text(letters[dead])}"
        else:
            vt = f"✗ rejected: this word violates {text}"
            bad_text = "the cycle repeats forever without an accepting state of φ infinitely often"
        runs.append(_run_data(aut, letters, loop=len(prefix), fixed=None, levels=levels,
                              name=f"the {kind} word", verdict=kind, verdict_text=vt, bad=dead,
                              bad_text=bad_text, bad_loop=kind == "rejected" and dead is None))
    if not runs:  # pragma: no cover - one of φ and ¬φ always has a word
        raise LtlrlError(f"{text!r}: neither the formula nor its negation has an accepting word")
    data = {
        "title": f"explain: {text}",
        "task": text,
        "grid": False,
        "agents": [],
        "colours": [],
        "invariants": [],
        "automaton": {"prefix": _AUT, "of": "φ"},
        "interval_ms": PAGE_INTERVAL_MS,
        "runs": runs,
    }
    return _html(data, grid_svg=None, aut_svg=_automaton_svg(aut, f"automaton of φ = {text}", levels),
                 product_svg=None)


def _legend(data: dict[str, Any]) -> str:
    esc = html.escape
    parts = []
    for name, colour in zip(data["agents"], data["colours"], strict=True):
        parts.append(f'<span><i class="robot-dot" style="background:{colour}"></i>{esc(name)}</span>')
    parts += [
        '<span><i class="swatch" style="background:#F0E442;border:1px solid #000"></i>current automaton '
        'state</span>',
        f'<span><i class="swatch" style="background:{PREFIX}"></i>edge just taken</span>',
        f'<span><i class="swatch" style="background:{CYCLE}"></i>↻ the cycle, repeated forever</span>',
        f'<span><i class="swatch" style="background:{VIOLATION}"></i>✗ where the run fails</span>',
        "<span>double border: accepting state</span>",
    ]
    keys = ('<span class="keys"><kbd>←</kbd> <kbd>→</kbd> step, <kbd>space</kbd> play/pause, '
            '<kbd>Home</kbd> <kbd>End</kbd> first/last</span>')
    return "\n".join([*parts, keys])


#: The button of a picture pane that shows it over the whole window (the page goes on stepping under it:
#: the keys still work, and the zoomed pane says the step and the letter; Escape or the button again closes).
_ZOOM = ('<span class="zoom-status" aria-hidden="true"></span>'
         '<button type="button" class="zoom" aria-pressed="false" title="show this picture over the whole '
         'window (Esc closes)">⤢ enlarge</button>')


def _html(data: dict[str, Any], *, grid_svg: str | None, aut_svg: str, product_svg: str | None) -> str:
    esc = html.escape
    payload = json.dumps(data, ensure_ascii=False, separators=(",", ":")).replace("</", "<\\/")
    runs = ""
    if len(data["runs"]) > 1:
        runs = '<div id="runs">' + " ".join(
            f'<button type="button" aria-pressed="false">{esc(r["name"])}</button>' for r in data["runs"]
        ) + "</div>"
    grid = ""
    robots = ""
    if grid_svg is not None:
        grid = (f'<section class="pane" id="grid-pane"><h2>the grid at step t{_ZOOM}</h2>'
                f'<div class="svg">{grid_svg}</div></section>')
        robots = ('<div><span class="label">robots (cell, option they run next)</span><ul id="robots">' +
                  "".join(
            f'<li data-agent="{i}"><i class="robot-dot" style="background:{c}"></i><b>{esc(n)}</b> '
            f'<span class="where"></span> <span class="what"></span></li>'
            for i, (n, c) in enumerate(zip(data["agents"], data["colours"], strict=True))) + "</ul></div>")
    invariants = "".join(f'<li data-prop="{esc(p)}"><span class="mark">✓</span> !{esc(p)}</li>'
                         for p in data["invariants"])
    no_invariants = "" if data["invariants"] else (  # a formula's page has none, and hides the box
        '<span id="no-invariants">none: no proposition is forbidden on its own (the task says it all)</span>')
    product = ""
    if product_svg is not None:
        what = esc(data.get("product_what", "the product of the run with the automaton"))
        product = (f'<details id="product"><summary>{what} (<code>ltlrl verify -o</code>)</summary>'
                   f'<div class="svg">{product_svg}</div></details>')
    icons = {  # drawn, not font glyphs: every browser shows them
        "first": '<path d="M3 3h3v18H3zM13 3v18L6 12zM21 3v18l-7-9z"/>',
        "prev": '<path d="M5 3h3v18H5zM20 3v18L9 12z"/>',
        "play": '<path d="M5 3v18l15-9z"/>',
        "next": '<path d="M4 3v18l11-9zM16 3h3v18h-3z"/>',
        "last": '<path d="M3 3v18l7-9zM11 3v18l7-9zM18 3h3v18h-3z"/>',
    }
    labels = {"first": "first step", "prev": "previous step", "play": "play", "next": "next step",
              "last": "last step"}
    buttons = "\n".join(
        f'<button type="button" id="{k}" aria-label="{labels[k]}" title="{labels[k]}">'
        f'<svg viewBox="0 0 24 24" width="28" height="28" aria-hidden="true">{v}</svg></button>'
        for k, v in icons.items())
    body = f"""<header>
<h1>{esc(data["title"])}</h1>
<div class="task">task: {esc(data["task"])}</div>
<div id="verdict"></div>
{runs}
</header>
<main>
<div class="stage{' no-grid' if grid_svg is None else ''}">
{grid}
<div class="side">
<section class="pane" id="aut-pane"><h2>automaton of φ: current state, edge just taken{_ZOOM}</h2>
<div class="svg">{aut_svg}</div></section>
<div id="failure" role="alert" hidden></div>
<section id="status" aria-live="polite">
<div><span class="label">time step</span><span id="time"></span><br><span id="loopnote"></span></div>
<div><span class="label">letter just read</span><span id="letter"></span></div>
<div><span class="label">automaton of φ</span><span id="state"></span></div>
<div{'' if data["grid"] else ' hidden'}><span class="label">invariants at this step</span>
<ul id="invariants">{invariants}</ul>{no_invariants}</div>
{robots}
</section>
</div>
</div>
<nav id="controls" aria-label="step through the run">
{buttons}
<input type="range" id="slider" min="0" max="0" value="0" aria-label="step">
</nav>
<ol id="timeline" aria-label="steps"></ol>
{product}
<footer id="legend">{_legend(data)}</footer>
</main>"""
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="ltlrl show">
<title>{esc(data["title"])}</title>
<style>
{_asset("page.css")}
</style>
</head>
<body data-ready="false">
{body}
<script type="application/json" id="ltlrl-data">{payload}</script>
<script>
{_asset("page.js")}
</script>
</body>
</html>
"""


def write_page(page: str, path: str | os.PathLike[str]) -> Path:
    """Write a page atomically to ``path`` (which must end in ``.html`` or ``.htm``).

    Raises
    ------
    LtlrlError
        For another suffix.
    """
    target = Path(path)
    if target.suffix.lower() not in (".html", ".htm"):
        raise LtlrlError(f"cannot write a page to {str(target)!r}: expected a file ending in .html")
    atomic_write_text(target, page)
    return target
