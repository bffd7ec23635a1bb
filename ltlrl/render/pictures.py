"""The pictures of a verified run, one source for every caller.

``ltlrl verify -o/--plan-png``, the docs generators, the notebook display and the page of ``ltlrl show``
all draw a certificate through these functions, with the same layout options, so a picture in the docs
is what the command prints:

* :func:`product_dot` — the product with the automaton of φ (or of ¬φ for a task violation), the run
  highlighted (:func:`ltlrl.verify.certificate_to_dot` with its default layout);
* :func:`run_figure` / :func:`draw_run` — the run on the grid: the witness of a certified policy, or the
  counterexample of a violated one with a ✗ at the cell and time where it fails (:func:`run_marks`).
"""

from __future__ import annotations

import os
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltlrl.render.grid import CellMark, draw_plan, plan_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ltlrl.verify import Certificate, Lasso

__all__ = ["draw_run", "picture_dot", "product_dot", "run_figure", "run_lasso", "run_marks", "run_title"]


def product_dot(cert: Certificate, *, title: str | None = None) -> str:
    """The product picture of ``cert`` as DOT text (the layout every caller uses)."""
    from ltlrl.verify import certificate_to_dot

    return certificate_to_dot(cert, title=title)


def picture_dot(cert: Certificate) -> tuple[str, str]:
    """What ``ltlrl verify -o`` draws for ``cert``, as DOT text, and what it is, in a few words.

    The product with the automaton of φ or ¬φ (:func:`product_dot`) for a deterministic system or the
    ``surely`` notion; with slip judged by its probability, the induced Markov chain with its bottom
    components coloured (:func:`ltlrl.verify.dot.chain_to_dot`).
    """
    if cert.deterministic or cert.notion == "surely":
        return product_dot(cert), "the product of the run with the automaton"
    from ltlrl.verify.dot import chain_to_dot

    return chain_to_dot(cert), "the induced Markov chain (edge probabilities, bottom components)"


def run_lasso(cert: Certificate) -> Lasso:
    """The run a certificate is about: the witness when certified, else the counterexample.

    Raises
    ------
    ValueError
        When the certificate holds neither (a violated certificate read back without its lasso).
    """
    lasso = cert.witness if cert.certified or cert.counterexample is None else cert.counterexample
    if lasso is None:
        raise ValueError("this certificate holds no run to draw (no witness, no counterexample)")
    return lasso


def run_marks(cert: Certificate) -> list[CellMark]:
    """✗ marks at the cells where a counterexample fails, at its offending step ``t``.

    For an invariant, the cells of the robots that make a forbidden proposition true (the obstacle
    entered; both cells of a collision or a swap); for a policy that cannot go on, every robot's cell at
    the step where it stops. For a task violation the loop is what is wrong, not one step: a ``↻`` at the
    robots' cells where the violating loop starts (``t=k…``). None for a certified run.
    """
    cex = cert.counterexample
    if cert.certified or cex is None or cert.induced_system is None:
        return []
    if cex.kind == "task" and cex.cycle:
        world = cert.induced_system.world
        start = cex.steps[len(cex.prefix)]
        cells = sorted(set(world.cells_of(start.positions)))
        return [CellMark(world.cells[c], symbol="↻", note=f"t={start.t}…",
                         legend="↻ the loop that repeats forever\n(and violates the task)") for c in cells]
    if cex.at is None:
        return []
    world = cert.induced_system.world
    steps = cex.steps
    k = next((j for j, s in enumerate(steps) if s.t == cex.at), len(steps) - 1)
    cur = world.cells_of(steps[k].positions)
    prev = world.cells_of(steps[k - 1].positions) if k else cur
    n = len(cur)
    who: set[int] = set(range(n))
    if cex.kind == "invariant":
        failed = {p[1:] for p, ok in cert.invariants.items() if not ok} & set(steps[k].label)
        bits = world.label_bits(failed)
        who = {i for i in range(n) if int(world.cell_bits[i, cur[i]]) & bits}
        if bits & world.collision_bit:
            for i in range(n):
                for j in range(i + 1, n):
                    if cur[i] == cur[j] or (cur[i] == prev[j] and cur[j] == prev[i]):
                        who |= {i, j}
        who = who or set(range(n))
    legend = "✗ where the run fails" if cex.kind == "invariant" else "✗ where the policy cannot go on"
    cells = sorted({world.cells[cur[i]] for i in who})
    return [CellMark(cell, note=f"t={cex.at}", legend=legend) for cell in cells]


def run_title(cert: Certificate) -> str:
    """``certified (prefix p, cycle c)`` or ``violated — what went wrong``, wrapped to two lines.

    (The task itself is printed under the title of every grid picture.)
    """
    if cert.certified:
        cost = f" (prefix {cert.plan_cost[0]}, cycle {cert.plan_cost[1]})" if cert.plan_cost else ""
        text = f"{cert.scenario_name}: certified plan{cost}"
    else:
        reason = cert.counterexample.reason if cert.counterexample is not None else "violated"
        text = f"violated — {reason}"
    lines = textwrap.wrap(text, 64)
    return "\n".join(lines[:2]) + (" …" if len(lines) > 2 else "")


def _steps(cert: Certificate) -> tuple[list[dict[str, Any]], int | None]:
    lasso = run_lasso(cert)
    steps = [s.to_json() for s in lasso.steps]
    return steps, (len(lasso.prefix) if lasso.cycle else None)


def run_figure(cert: Certificate, *, title: str | None = None) -> Figure:
    """The certificate's run on the grid (:func:`ltlrl.render.grid.plan_figure`), ✗ where it fails."""
    if cert.induced_system is None:
        raise ValueError("this certificate holds no model (it was read back from JSON); re-run the verifier")
    steps, loop = _steps(cert)
    return plan_figure(cert.induced_system.world, steps, loop_start=loop, marks=run_marks(cert),
                       title=run_title(cert) if title is None else title)


def draw_run(cert: Certificate, path: str | os.PathLike[str], *, title: str | None = None) -> Path:
    """Write :func:`run_figure` to ``path`` (``.png``, ``.svg`` or ``.pdf``; deterministic bytes)."""
    if cert.induced_system is None:
        raise ValueError("this certificate holds no model (it was read back from JSON); re-run the verifier")
    steps, loop = _steps(cert)
    return draw_plan(cert.induced_system.world, steps, path, loop_start=loop, marks=run_marks(cert),
                     title=run_title(cert) if title is None else title)
