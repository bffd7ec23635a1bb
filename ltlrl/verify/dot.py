"""DOT drawings of a certificate's product (induced system ⊗ automaton of φ) in Spot's visual style."""

from __future__ import annotations

import itertools

from ltlrl.automata.levels import progress_levels
from ltlrl.verify.certificate import Certificate

__all__ = ["MAX_PRODUCT_NODES", "certificate_to_dot"]

#: Products above this many states are drawn truncated (BFS order from the initial states) with a "…" node.
MAX_PRODUCT_NODES = 200

_HIGHLIGHT = "#e31a1c"


def _esc(s: str) -> str:
    return s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")


def certificate_to_dot(cert: Certificate, *, which: str | None = None, max_nodes: int = MAX_PRODUCT_NODES,
                       title: str | None = None) -> str:
    """The product of the certificate's induced system with the automaton of φ (or ¬φ), as DOT text.

    ``which`` is ``"phi"`` (the witness highlighted) or ``"not_phi"`` (the counterexample highlighted); by
    default ``"not_phi"`` for a task violation, else ``"phi"``.

    States read ``positions, q`` (one ``(row, col)`` per agent, then the automaton state) with the
    progress level ``L=k`` of ``q`` (:func:`~ltlrl.automata.progress_levels`); accepting states are double
    circles; the witness (or counterexample) lasso is bold red; an invisible point marks the initial
    states. Above ``max_nodes`` states the first ones in BFS order are drawn and a ``…`` node stands for
    the rest. Deterministic output.

    Examples
    --------
    >>> from ltlrl.verify.check import _doctest_certificate
    >>> dot = certificate_to_dot(_doctest_certificate())
    >>> dot.startswith("digraph product {") and "doublecircle" in dot and _HIGHLIGHT in dot
    True
    """
    if cert._views is None:
        raise ValueError(
            "this certificate holds no product (it was read back from JSON); re-run the verifier"
        )
    if which is None:
        cex = cert.counterexample
        which = "not_phi" if cex is not None and cex.kind == "task" else "phi"
    if which not in ("phi", "not_phi"):
        raise ValueError(f"which must be 'phi' or 'not_phi', got {which!r}")
    system = cert._views["system"]
    prod, lasso, aut = cert._views[which]
    world = system.world
    levels = progress_levels(aut)
    n = prod.n_states
    drawn = list(range(min(n, max_nodes)))  # product nodes are numbered in BFS order
    on = set(drawn)
    hl_nodes: set[int] = set()
    hl_edges: set[tuple[int, int]] = set()
    if lasso is not None:
        path, cycle = lasso
        hl_nodes = set(path) | set(cycle)
        hl_edges = set(itertools.pairwise(path)) | set(zip(cycle, [*cycle[1:], cycle[0]], strict=True))
    what = "" if which == "phi" else "product with the automaton of ¬φ: "
    head = title if title is not None else f"{what}{cert.formula}  —  {cert.verdict}"
    lines = [
        "digraph product {",
        "  rankdir=LR",
        '  node [shape=circle, fontname="Lato", fontsize=10]',
        '  edge [fontname="Lato", fontsize=9]',
        f'  label="{_esc(head)}"',
        "  labelloc=t",
        '  I [label="", style=invis, width=0]',
    ]
    for k in prod.initial:
        if k in on:
            lines.append(f"  I -> p{k}")
    for k in drawn:
        x, q = prod.xs[k], prod.qs[k]
        pos = " ".join(f"({r},{c})" for r, c in world.positions(system.cells[x]))
        lv = levels.get(q)
        label = f"{pos}, {q}\nL={'dead' if lv is None else lv}"
        attrs = [f'label="{_esc(label)}"']
        if prod.accepting[k]:
            attrs.append("shape=doublecircle")
        if k in hl_nodes:
            attrs.append(f'penwidth=2.5, color="{_HIGHLIGHT}"')
        lines.append(f"  p{k} [{', '.join(attrs)}]")
    hidden = 0
    for k in drawn:
        x = prod.xs[k]
        for k2 in prod.adj[k]:
            if k2 not in on:
                hidden += 1
                continue
            lab = ", ".join(sorted(world.label_set(_label(system, x, prod.xs[k2])))) or "∅"
            attrs = [f'label="{_esc(lab)}"']
            if (k, k2) in hl_edges:
                attrs.append(f'penwidth=2.5, color="{_HIGHLIGHT}", fontcolor="{_HIGHLIGHT}"')
            lines.append(f"  p{k} -> p{k2} [{', '.join(attrs)}]")
    if n > len(drawn):
        lines.append(f'  more [label="…\\n{n - len(drawn)} more states", shape=plaintext]')
        src = sorted({k for k in drawn for k2 in prod.adj[k] if k2 not in on})
        for k in src[:20]:
            lines.append(f"  p{k} -> more [style=dashed]")
    lines.append("}")
    _ = hidden
    return "\n".join(lines) + "\n"


def _label(system: object, x: int, x2: int) -> int:
    for w, bits, _p in system.succ[x]:  # type: ignore[attr-defined]
        if w == x2:
            return int(bits)
    return 0
