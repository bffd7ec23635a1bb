"""Regenerate every picture of docs/tutorial.md: python3 docs/make_tutorial_pictures.py [--out DIR].

Automata and products are drawn with Graphviz (``ltlrl.render.render_dot``, SVG by default; ``--format
png`` to look at them in an image viewer), grids, plans and learning curves with matplotlib (PNG). Every
picture is drawn by the same function, with the same layout options, as the command the tutorial shows
next to it: ``ltlrl.render.pictures`` is what ``ltlrl verify -o/--plan-png`` draws, and the learning
pictures are the ``curve.png`` and ``plan.png`` that ``ltlrl learn`` writes into its run directory.
Every picture the tutorial shows is written here and nowhere else; ``tests/docs/test_docs_pictures.py``
runs this script into a temporary folder and checks that it produces exactly the pictures the tutorial
links. Learning uses a fixed seed, so the output is reproducible on one machine (Graphviz and matplotlib
versions may move things by a pixel).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from ltlrl._style import FONT, letter_text
from ltlrl.automata import BuchiAutomaton, progress_levels, translate
from ltlrl.envs import GridWorld, load_scenario
from ltlrl.learning import learn
from ltlrl.ltl import TRUE, Formula
from ltlrl.plan import plan
from ltlrl.render.graphviz import render_dot
from ltlrl.render.grid import draw_plan, draw_scenario
from ltlrl.render.pictures import draw_run, product_dot
from ltlrl.runs import write_run
from ltlrl.verify import verify_policy, verify_run

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = ROOT / "docs" / "img" / "tutorial"

#: Section 1: the four formulas whose automata the tutorial shows (file stem, formula).
FORMULAS = (
    ("ltl_F_a", "F a"),
    ("ltl_GF_a", "G F a"),
    ("ltl_a_U_b", "a U b"),
    ("ltl_reach_avoid", "F a & F b & G !c"),
)

#: The lasso word of section 1: prefix and cycle letters.
LASSO_PREFIX: tuple[frozenset[str], ...] = (frozenset({"a"}), frozenset())
LASSO_CYCLE: tuple[frozenset[str], ...] = (frozenset({"b"}), frozenset())

#: The scenario used from section 4 on, and the learner's seed.
SCENARIO = "examples/reach_avoid_5x5.toml"
SEED = 0


def _letter(letter: frozenset[str]) -> str:
    return letter_text(letter)


def lasso_dot(prefix: Sequence[frozenset[str]], cycle: Sequence[frozenset[str]]) -> str:
    """DOT of a lasso word: one box per position, the last one looping back to the cycle's start."""
    letters = [*prefix, *cycle]
    lines = ["digraph lasso {", "  rankdir=LR", f'  node [shape=box, style=rounded, fontname="{FONT}"]',
             f'  edge [fontname="{FONT}", fontsize=10]', f'  fontname="{FONT}"',
             '  label="the lasso word u·v^ω with u = ' + " ".join(_letter(x) for x in prefix)
             + ", v = " + " ".join(_letter(x) for x in cycle) + '"', "  labelloc=t"]
    for i, x in enumerate(letters):
        part = "prefix" if i < len(prefix) else "cycle"
        fill = "#eeeeee" if part == "prefix" else "#d9f2d9"
        lines.append(f'  p{i} [label="position {i}\\n{_letter(x)}", style="rounded,filled", '
                     f'fillcolor="{fill}"]')
    for i in range(len(letters) - 1):
        lines.append(f"  p{i} -> p{i + 1}")
    last, back = len(letters) - 1, len(prefix)
    lines.append(f'  p{last} -> p{back} [label="loop back", constraint=false, color="#2ca02c", '
                 f'fontcolor="#2ca02c"]')
    lines.append("}")
    return "\n".join(lines) + "\n"


def tgba_gfa_dot() -> str:
    """The tableau's generalized automaton for ``G F a`` (section 2): one state, acceptance on an edge.

    Drawn by hand (the translator keeps this stage internal); the test checks the final automaton that
    the tutorial derives from it against ``translate("G F a")``.
    """
    return "\n".join([
        "digraph tgba {",
        "  rankdir=LR",
        f'  node [shape=circle, fontname="{FONT}"]',
        f'  edge [fontname="{FONT}"]',
        f'  fontname="{FONT}"',
        '  label="tableau TGBA of G F a: acceptance on edges (●)"',
        "  labelloc=t",
        '  I [label="", style=invis, width=0]',
        "  I -> S0",
        '  S0 [label="S0\\n{G F a}"]',
        '  S0:n -> S0:n [label="a   ● (fulfils F a)", color="#2ca02c", fontcolor="#2ca02c"]',
        '  S0:s -> S0:s [label="!a   (postpones F a)"]',
        "}",
    ]) + "\n"


def first_reach_example() -> BuchiAutomaton:
    """The automaton of section 3: edges 0 → 1, 0 → 2, 2 → 3, 3 → 1; 1 accepting with a self-loop."""
    edges: tuple[tuple[int, Formula, int], ...] = ((0, TRUE, 1), (0, TRUE, 2), (2, TRUE, 3), (3, TRUE, 1),
                                                   (1, TRUE, 1))
    return BuchiAutomaton((), 4, 0, frozenset({1}), edges, name="first-reach example")


def first_reach_levels(aut: BuchiAutomaton) -> dict[int, int | None]:
    """Levels as the paper's Algorithm 2 assigns them: the BFS depth at which a state is first reached."""
    depth = {aut.initial: 0}
    frontier = [aut.initial]
    while frontier:
        nxt = []
        for q in frontier:
            for src, _g, dst in aut.edges:
                if src == q and dst not in depth:
                    depth[dst] = depth[q] + 1
                    nxt.append(dst)
        frontier = nxt
    return {q: depth.get(q) for q in range(aut.n_states)}


class _Writer:
    """Collects the written paths; graph pictures in ``fmt`` (svg or png)."""

    def __init__(self, out: Path, fmt: str) -> None:
        self.out = out
        self.fmt = fmt
        self.written: list[Path] = []
        out.mkdir(parents=True, exist_ok=True)

    def dot(self, stem: str, text: str) -> None:
        self.written.append(render_dot(text, self.out / f"{stem}.{self.fmt}"))

    def png(self, stem: str, draw: Callable[[Path], Path]) -> None:
        self.written.append(draw(self.out / f"{stem}.png"))

    def copy(self, name: str, source: Path) -> None:
        target = self.out / name
        target.write_bytes(source.read_bytes())
        self.written.append(target)


def section_ltl(w: _Writer) -> None:
    """Section 1: the lasso word, and the automata of four formulas."""
    w.dot("ltl_lasso_word", lasso_dot(LASSO_PREFIX, LASSO_CYCLE))
    for stem, formula in FORMULAS:
        w.dot(stem, translate(formula, backend="builtin").to_dot(title=formula))


def section_translator(w: _Writer) -> None:
    """Section 2: the worked example G F a, before and after degeneralization."""
    w.dot("translator_tgba_GF_a", tgba_gfa_dot())
    aut = translate("G F a", backend="builtin")
    w.dot("translator_ba_GF_a", aut.to_dot(title="G F a after degeneralization: state 0 = (S0, 1), "
                                                 "state 1 = (S0, 0)"))


def section_levels(w: _Writer) -> None:
    """Section 3: SCCs and levels of a task automaton; first reach versus longest path."""
    formula = "F a & F b & G !c"
    aut = translate(formula, backend="builtin")
    w.dot("levels_reach_avoid", aut.to_dot(title=f"{formula}: SCCs and progress levels",
                                           levels=progress_levels(aut)))
    ex = first_reach_example()
    w.dot("levels_first_reach", ex.to_dot(title="first reach (the paper's Algorithm 2): the edge 3 → 1 "
                                                "goes down, from L=2 to L=1",
                                          levels=first_reach_levels(ex), highlight_edges=[(3, 1)]))
    w.dot("levels_longest_path", ex.to_dot(title="longest path (ltlrl): levels never decrease",
                                           levels=progress_levels(ex)))


def section_grid(w: _Writer) -> None:
    """Section 4: the scenario, and the verifier's counterexample for "both robots run go_to"."""
    sc = load_scenario(ROOT / SCENARIO)
    w.png("grid_reach_avoid_5x5", lambda p: draw_scenario(sc, p))
    naive = verify_run(ROOT / "verify" / "cases" / "reach_avoid_5x5_naive_options", backend="builtin")
    w.png("grid_go_to_5x5", lambda p: draw_run(naive, p))


def section_learning_and_after(w: _Writer) -> None:
    """Sections 5 to 7: learn, verify (certified and violated), plan exactly."""
    sc = load_scenario(ROOT / SCENARIO)
    res = learn(sc, seed=SEED)
    # the curve of a run with something to learn: warehouse (the 5x5 plan is optimal in its first episode)
    wh = load_scenario(ROOT / "examples" / "warehouse.toml")
    with tempfile.TemporaryDirectory() as tmp:  # the pictures 'ltlrl learn' puts into its run directory
        run = write_run(Path(tmp) / "run", sc, res, optimal=False)
        w.copy("learn_plan.png", run / "plan.png")
        wrun = write_run(Path(tmp) / "warehouse", wh, learn(wh, seed=SEED), optimal=False)
        w.copy("learn_curve.png", wrun / "curve.png")
        # "When robots slip": the most likely run of the learned policy, ⚠ where one slip is fatal
        slippery = load_scenario(ROOT / "examples" / "slippery_reach_avoid.toml")
        srun = write_run(Path(tmp) / "slippery", slippery, learn(slippery, seed=SEED), optimal=False)
        w.copy("learn_slip_plan.png", srun / "plan.png")

    cert = verify_policy(sc, res.policy, backend="builtin")
    w.dot("verify_product_5x5", product_dot(cert))
    ok = verify_run(ROOT / "verify" / "cases" / "tiny_ok", backend="builtin")
    w.dot("verify_product_tiny_ok", product_dot(ok))
    loops = verify_run(ROOT / "verify" / "cases" / "tiny_loops_before_goal", backend="builtin")
    w.dot("verify_counterexample_loop", product_dot(loops))
    bad = verify_run(ROOT / "verify" / "cases" / "tiny_enters_obstacle", backend="builtin")
    w.png("verify_counterexample_obstacle", lambda p: draw_run(bad, p))
    w.dot("verify_counterexample_obstacle_product", product_dot(bad))

    opt = plan(sc, backend="builtin")
    assert opt.cost is not None
    title = f"{sc.name}: optimal plan (prefix {opt.cost[0]}, cycle {opt.cost[1]})"
    steps = [*opt.prefix_steps, *opt.cycle_steps]
    w.png("plan_optimal_5x5", lambda p: draw_plan(GridWorld.from_scenario(sc), steps, p, title=title,
                                                  loop_start=len(opt.prefix_steps)))


SECTIONS: Mapping[str, Callable[[_Writer], None]] = {
    "ltl": section_ltl,
    "translator": section_translator,
    "levels": section_levels,
    "grid": section_grid,
    "learning": section_learning_and_after,
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (default: %(default)s)")
    parser.add_argument("--format", choices=("svg", "png"), default="svg",
                        help="format of the Graphviz pictures (default: svg)")
    parser.add_argument("--only", choices=sorted(SECTIONS), action="append",
                        help="only these sections (repeatable; default: all)")
    args = parser.parse_args(argv)
    w = _Writer(args.out, args.format)
    for name in args.only or list(SECTIONS):
        SECTIONS[name](w)
    for p in w.written:
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
