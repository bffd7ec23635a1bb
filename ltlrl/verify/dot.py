"""DOT drawings of a certificate's product (induced system ⊗ automaton of φ or of ¬φ), read like a story.

One layout for every caller (``ltlrl verify -o``, the docs generators, the notebook display, the page of
``ltlrl show``): the run laid out in rows of :data:`PRODUCT_ROW` states read like text, states as
ellipses naming each robot's cell and the automaton state, the prefix of the lasso in blue, its cycle
in green (or vermillion when it is the violating loop of a counterexample), the offending step of a
failing run as a vermillion edge into a ✗ node, and a legend under the title.
"""

from __future__ import annotations

import itertools
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass

from ltlrl._style import CYCLE, FONT, PREFIX, VIOLATION, letter_text
from ltlrl.automata.buchi import BuchiAutomaton
from ltlrl.automata.levels import progress_levels
from ltlrl.verify.certificate import Certificate, Step

__all__ = [
    "MAX_CHAIN_NODES",
    "MAX_PRODUCT_NODES",
    "PRODUCT_ROW",
    "certificate_automaton",
    "certificate_to_dot",
    "chain_to_dot",
    "run_nodes",
    "short_reason",
]

#: Products above this many states are drawn truncated (the highlighted run first, then breadth-first
#: order) with a "…" node standing for the rest: a bigger picture is unreadable anyway.
MAX_PRODUCT_NODES = 50

#: States of the highlighted run per row (rows are stacked, read like text).
PRODUCT_ROW = 4

_BAD = "bad"  # the DOT name of the ✗ node


def _esc(s: str) -> str:
    return s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")


def _html(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def certificate_automaton(cert: Certificate, which: str = "phi") -> BuchiAutomaton:
    """The verifier's own automaton of φ (``which="phi"``) or of ¬φ (``"not_phi"``) behind ``cert``.

    Raises
    ------
    ValueError
        For a certificate read back from JSON (it holds no automata), or another ``which``.
    """
    if cert._views is None:
        raise ValueError("this certificate holds no automata (it was read back from JSON); "
                         "re-run the verifier")
    if which not in ("phi", "not_phi"):
        raise ValueError(f"which must be 'phi' or 'not_phi', got {which!r}")
    aut: BuchiAutomaton = cert._views[which][2]
    return aut


def run_nodes(system: object, steps: Sequence[Step]) -> list[int]:
    """The induced-system nodes a run of ``steps`` passes (from node 0, matching cells and memory).

    A counterexample stores steps, not nodes; this walks the system from its start, at each step taking
    the successor with the step's cells and memory state, and stops where no successor matches.
    """
    world = system.world  # type: ignore[attr-defined]
    want = [(tuple(world.cells_of(s.positions)), s.automaton) for s in steps]
    if not want:
        return []
    nodes = [0]
    for cells, m in want[1:]:
        nxt = [w for w, _bits, _p in system.succ[nodes[-1]]  # type: ignore[attr-defined]
               if system.cells[w] == cells and system.memory[w] == m]  # type: ignore[attr-defined]
        if not nxt:
            break
        nodes.append(nxt[0])
    return nodes


@dataclass
class _Story:
    """What the picture highlights: prefix and cycle nodes/edges, ✗ nodes, the ✗ edge(s) and note."""

    order: list[int]  # highlighted product nodes in run order (laid out in rows)
    prefix_edges: set[tuple[int, int]]
    cycle_edges: set[tuple[int, int]]
    cycle_nodes: set[int]
    bad_nodes: set[int]
    bad_edges: set[tuple[int, int]]
    bad_from: list[int]  # product nodes with an edge into the extra ✗ node
    bad_letter: str = ""
    bad_head: str = ""  # "✗ t=2"
    bad_note: str = ""  # what went wrong, a few short lines
    cycle_colour: str = CYCLE


def _lasso_story(lasso: tuple[list[int], list[int]] | None, *, violating: bool) -> _Story:
    if lasso is None:
        return _Story([], set(), set(), set(), set(), set(), [])
    path, cycle = lasso
    order = list(dict.fromkeys([*path, *cycle]))
    return _Story(order, set(itertools.pairwise(path)),
                  set(zip(cycle, [*cycle[1:], cycle[0]], strict=True)), set(cycle), set(), set(), [],
                  cycle_colour=VIOLATION if violating else CYCLE)


#: What went wrong, in a few words, for the kinds whose reason is a long sentence.
_SHORT = {
    "incomplete": "the policy has no decision here",
    "not_initiable": "the chosen option cannot start here",
    "stuck": "the policy's memory cannot follow this step",
    "ambiguous": "the policy's memory does not say which successor",
}


def short_reason(kind: str, reason: str) -> str:
    """What went wrong in a few words (no ``t=..:`` head; the first clause), wrapped to short lines.

    Examples
    --------
    >>> short_reason("invariant", "t=2: agent r1 enters obstacle at (1, 1)").splitlines()
    ['agent r1 enters obstacle', 'at (1, 1)']
    """
    if kind in _SHORT:
        text = _SHORT[kind]
    else:
        head, sep, rest = reason.partition(": ")
        text = rest if sep and head.startswith("t=") else reason
        text = text.split("; ")[0]
    return "\n".join(textwrap.wrap(text, 26)[:4])


def _failure_story(cert: Certificate, prod: object) -> _Story:
    """The counterexample's run overlaid on the product with φ, up to the ✗ step."""
    cex = cert.counterexample
    assert cex is not None
    system = cert._views["system"]
    steps = cex.steps
    nodes = run_nodes(system, steps)
    at = cex.at if cex.at is not None else len(steps) - 1
    bad_step = cex.kind in ("invariant", "stuck", "ambiguous")  # the step itself is wrong
    xs, adj = prod.xs, prod.adj  # type: ignore[attr-defined]
    story = _Story([], set(), set(), set(), set(), set(), [])
    frontier = [k for k in prod.initial if xs[k] == nodes[0]]  # type: ignore[attr-defined]
    story.order += frontier
    for t in range(1, min(at, len(nodes) - 1) + 1):
        nxt: list[int] = []
        edges = []
        for k in frontier:
            for k2 in adj[k]:
                if xs[k2] == nodes[t]:
                    edges.append((k, k2))
                    if k2 not in nxt:
                        nxt.append(k2)
        if not nxt:  # the automaton of φ has no move on this letter: the run is rejected here
            story.bad_from = frontier
            story.bad_letter = letter_text(steps[t].label)
            story.bad_head = f"✗ t={t}"
            story.bad_note = (short_reason(cex.kind, cex.reason) if t == at else
                              f"the automaton of φ\nhas no move on {story.bad_letter}")
            return story
        (story.bad_edges if t == at and bad_step else story.prefix_edges).update(edges)
        frontier = nxt
        story.order += [k for k in nxt if k not in story.order]
    story.bad_nodes.update(frontier)
    story.bad_head = f"✗ t={at}"
    story.bad_note = short_reason(cex.kind, cex.reason)
    return story


def _wrap_rows(order: Sequence[str], per_row: int | None) -> tuple[list[list[str]], bool]:
    if per_row is None or len(order) <= per_row:
        return [list(order)], False
    return [list(order[i:i + per_row]) for i in range(0, len(order), per_row)], True


def certificate_to_dot(cert: Certificate, *, which: str | None = None, max_nodes: int = MAX_PRODUCT_NODES,
                       title: str | None = None, per_row: int | None = PRODUCT_ROW) -> str:
    """The product of the certificate's induced system with the automaton of φ (or ¬φ), as DOT text.

    ``which`` is ``"phi"`` or ``"not_phi"``; by default ``"not_phi"`` for a task violation (the product in
    which the violating lasso is accepted), else ``"phi"``. What is highlighted:

    * certified: the witness lasso, its prefix blue and its cycle green;
    * a task violation (``"not_phi"``): the counterexample lasso, prefix blue, the violating cycle
      vermillion; the states read ``q¬φ=…`` and show no progress levels (they belong to φ);
    * any other violation (an invariant, a policy that cannot go on): the counterexample's run in blue up
      to the offending step, which is a vermillion edge, labelled with the letter read, into a ✗ node
      naming what went wrong (or, when the product goes on, the ✗ marks the state reached).

    A state reads one line per robot (``r1 (0,0)``), then ``q=…`` (the automaton state) and ``L=…`` (its
    progress level, when the automaton has more than one level). Edges carry the letter read on arrival
    (``∅``: no proposition holds). Accepting states have a double border. The highlighted run is laid out
    in rows of ``per_row`` states (``None``: one left-to-right line). A product of more than ``max_nodes``
    states is too big to read: then only the highlighted run is drawn (at most ``max_nodes`` of its
    states), and the legend says how many states are left out. Deterministic output.

    Examples
    --------
    >>> from ltlrl.verify.check import _doctest_certificate
    >>> dot = certificate_to_dot(_doctest_certificate())
    >>> dot.startswith("digraph product {") and "peripheries=2" in dot and CYCLE in dot
    True
    >>> 'r1 (0,0)' in dot and 'q=1' in dot
    True
    """
    if cert._views is None:
        raise ValueError(
            "this certificate holds no product (it was read back from JSON); re-run the verifier"
        )
    if max_nodes < 1:
        raise ValueError(f"max_nodes must be at least 1, got {max_nodes}")
    if per_row is not None and per_row < 1:
        raise ValueError(f"per_row must be at least 1 (or None), got {per_row}")
    cex = cert.counterexample
    if which is None:
        which = "not_phi" if cex is not None and cex.kind == "task" else "phi"
    if which not in ("phi", "not_phi"):
        raise ValueError(f"which must be 'phi' or 'not_phi', got {which!r}")
    system = cert._views["system"]
    prod, lasso, aut = cert._views[which]
    world = system.world
    if which == "not_phi":
        story = _lasso_story(lasso, violating=True)
    elif cex is not None and cex.kind != "task":
        story = _failure_story(cert, prod)
    else:
        story = _lasso_story(lasso, violating=False)
    levels = progress_levels(aut) if which == "phi" else {}
    show_levels = len({lv for lv in levels.values() if lv is not None}) > 1
    qname = "q" if which == "phi" else "q¬φ"

    n = prod.n_states
    if n <= max_nodes:  # the whole product, the run highlighted
        drawn = list(dict.fromkeys([*story.order, *range(n)]))
    else:  # too big to read: the run only (its first max_nodes states), the rest counted in the legend
        drawn = list(story.order[:max_nodes]) or list(range(max_nodes))
    on = set(drawn)
    hl = set(story.order) & on

    # title and legend
    if which == "phi":
        what = f"{cert.formula}  —  {cert.verdict}"
    else:
        what = f"product with the automaton of ¬φ, φ = {cert.formula}  —  {cert.verdict}"
    head = title if title is not None else what
    legend = []
    if story.order:
        legend.append(f'<font color="{PREFIX}">━━ prefix</font>')
    if story.cycle_edges:
        cyc = ("cycle: a run of ¬φ, forever" if story.cycle_colour == VIOLATION else
               "cycle, repeated forever")
        legend.append(f'<font color="{story.cycle_colour}">━━ {cyc}</font>')
    if any(prod.accepting[k] for k in drawn):
        legend.append("double border: accepting")
    if story.bad_head:
        legend.append(f'<font color="{VIOLATION}">✗ the offending step</font>')
    hidden = ""
    if n > len(drawn):
        hidden = (f"the product has {n} states: the {len(drawn)} of this run are drawn, "
                  f"{n - len(drawn)} more states are not")
    key = f"{qname}: state of the automaton of {'φ' if which == 'phi' else '¬φ'}"
    if show_levels:
        key += ", L: its progress level"
    lines = [
        "digraph product {",
        "  rankdir=LR",
        f'  node [shape=ellipse, fontname="{FONT}", fontsize=10]',
        f'  edge [fontname="{FONT}", fontsize=9]',
        f'  fontname="{FONT}"',
        f'  label=<<b>{_html(head)}</b><br/><font point-size="10">{"   ".join(legend)}<br/>'
        f'{_html(key)}; edges: the letter read{"<br/>" + _html(hidden) if hidden else ""}</font><br/>>',
        "  labelloc=t",
        '  I [label="", style=invis, width=0]',
    ]
    for k in prod.initial:
        if k in on:
            lines.append(f"  I -> p{k}")

    def colour_of(k: int) -> str | None:
        if k in story.bad_nodes:
            return VIOLATION
        if k in story.cycle_nodes:
            return story.cycle_colour
        if k in hl:
            return PREFIX
        return None

    for k in drawn:
        x, q = prod.xs[k], prod.qs[k]
        rows = [f"{name} ({r},{c})" for name, (r, c) in
                zip(world.agent_names, world.positions(system.cells[x]), strict=True)]
        state = f"{qname}={q}"
        if show_levels:
            lv = levels.get(q)
            state += f", L={'dead' if lv is None else lv}"
        rows.append(state)
        if k in story.bad_nodes:
            rows = [story.bad_head, *story.bad_note.split("\n"), *rows]
        attrs = [f'label="{_esc(chr(10).join(rows))}"']
        if prod.accepting[k]:
            attrs.append("peripheries=2")
        colour = colour_of(k)
        if colour is not None:
            attrs.append(f'penwidth=2.5, color="{colour}"')
            if k in story.bad_nodes:
                attrs.append(f'fontcolor="{VIOLATION}", shape=box, style=rounded')
        lines.append(f"  p{k} [{', '.join(attrs)}]")

    order_names = [f"p{k}" for k in story.order if k in on]
    if story.bad_from and any(k in on for k in story.bad_from):
        text = _esc(story.bad_head + "\n" + story.bad_note)
        lines.append(f'  {_BAD} [label="{text}", shape=box, style="rounded,bold", color="{VIOLATION}", '
                     f'fontcolor="{VIOLATION}", penwidth=2.5]')
        order_names.append(_BAD)
    layout, wrapped = _wrap_rows(order_names, per_row)
    row_of = {name: i for i, row in enumerate(layout) for name in row}
    breaks = {(layout[i][-1], layout[i + 1][0]) for i in range(len(layout) - 1)}

    def edge_line(src: str, dst: str, attrs: list[str]) -> str:
        if wrapped and (src, dst) in breaks:
            attrs = ["constraint=false", *attrs]
        return f"  {src} -> {dst} [{', '.join(attrs)}]"

    for k in drawn:
        x = prod.xs[k]
        for k2 in prod.adj[k]:
            if k2 not in on:
                continue
            attrs = [f'label="{_esc(letter_text(world.label_set(_label(system, x, prod.xs[k2]))))}"']
            e = (k, k2)
            colour = (VIOLATION if e in story.bad_edges else story.cycle_colour if e in story.cycle_edges
                      else PREFIX if e in story.prefix_edges else None)
            if colour is not None:
                attrs.append(f'penwidth=2.5, color="{colour}", fontcolor="{colour}"')
            lines.append(edge_line(f"p{k}", f"p{k2}", attrs))
    for k in story.bad_from:
        if k in on:
            lines.append(edge_line(f"p{k}", _BAD, [f'label="{_esc(story.bad_letter)}"', "penwidth=2.5",
                                                   f'color="{VIOLATION}"', f'fontcolor="{VIOLATION}"']))
    if wrapped:
        lines[1] = "  rankdir=TB"
        lines.insert(2, "  nodesep=0.5")
        for i, row in enumerate(layout):
            head_i = "I " if i == 0 and row_of.get(f"p{prod.initial[0]}") == 0 else ""
            lines.append("  {rank=same; " + head_i + " ".join(row) + "}")
            if i:  # stack the rows, first state under first state; the real edge between rows bends
                lines.append(f"  {layout[i - 1][0]} -> {row[0]} [style=invis, weight=100]")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _label(system: object, x: int, x2: int) -> int:
    for w, bits, _p in system.succ[x]:  # type: ignore[attr-defined]
        if w == x2:
            return int(bits)
    return 0


#: Induced chains above this many states are drawn truncated (the highlighted run first, then
#: breadth-first order), with a "…" node standing for the rest.
MAX_CHAIN_NODES = 30

_FILL_GOOD = "#CCEBDD"  # light bluish green: a bottom component where the task holds with probability 1
_FILL_BAD = "#F6D2BD"  # light vermillion: one where it fails with probability 1
_FILL_MIXED = "#E6E6E6"  # grey: it depends on what happened before


def chain_to_dot(cert: Certificate, *, max_nodes: int = MAX_CHAIN_NODES, title: str | None = None) -> str:
    """The induced Markov chain of ``cert`` as DOT text: edges with probabilities, bottom components coloured.

    A state reads one line per robot and ``m=…`` (the policy's memory). Edges carry their probability and
    the letter read (when not empty). The chain's bottom strongly connected components are filled
    bluish green when the task and the invariants hold there with probability 1, vermillion when they
    fail with probability 1, grey when it depends on the run before (a formula that is not
    prefix-independent). The most probable violating run (the counterexample of a probabilistic verdict)
    is drawn in vermillion. A chain of more than ``max_nodes`` states is truncated: the run first, then
    breadth-first order, the rest stands behind one "…" node. Deterministic output.

    Examples
    --------
    >>> from ltlrl.verify.check import _doctest_certificate
    >>> dot = chain_to_dot(_doctest_certificate())
    >>> dot.startswith("digraph chain {") and 'label="1"' in dot
    True
    """
    if cert._views is None:
        raise ValueError("this certificate holds no chain (it was read back from JSON); re-run the verifier")
    if max_nodes < 1:
        raise ValueError(f"max_nodes must be at least 1, got {max_nodes}")
    from ltlrl._graphs import scc_ids

    system = cert._views["system"]
    world = system.world
    n = system.n_states
    solved = (cert._views.get("probability") or {}).get("both")
    classes = solved.chain_classes(n).tolist() if solved is not None else [-1] * n
    adj = [[w for w, _b, _p in s] for s in system.succ]
    comp = scc_ids(adj)
    bottom = {c: True for c in comp}
    for v, out in enumerate(adj):
        for w in out:
            if comp[w] != comp[v]:
                bottom[comp[v]] = False
    verdict_of: dict[int, int] = {}
    for v in range(n):
        if bottom[comp[v]]:
            c = comp[v]
            verdict_of[c] = classes[v] if c not in verdict_of or verdict_of[c] == classes[v] else -1
    cex = cert.counterexample
    run: list[int] = []
    if cex is not None and cex.probability is not None:
        run = run_nodes(system, cex.steps)
    drawn = list(dict.fromkeys([*run, *range(n)]))[: max(max_nodes, len(run))]
    on = set(drawn)
    run_edges = set(itertools.pairwise(run))
    pr = cert.probability
    head = title if title is not None else (
        f"{cert.formula}  —  {cert.verdict}" + (f", P(task and safe) = {pr['both']:.6g}" if pr else ""))
    legend = [f'<font color="{CYCLE}">■ bottom: holds with probability 1</font>',
              f'<font color="{VIOLATION}">■ bottom: fails with probability 1</font>']
    if run:
        legend.append(f'<font color="{VIOLATION}">━━ most probable violating run</font>')
    hidden = f"<br/>the chain has {n} states: {len(drawn)} are drawn" if n > len(drawn) else ""
    lines = [
        "digraph chain {",
        "  rankdir=LR",
        f'  node [shape=ellipse, fontname="{FONT}", fontsize=10]',
        f'  edge [fontname="{FONT}", fontsize=9]',
        f'  fontname="{FONT}"',
        f'  label=<<b>{_html(head)}</b><br/><font point-size="10">{"   ".join(legend)}<br/>'
        f"m: the policy's memory; edges: probability, letter read{hidden}</font><br/>>",
        "  labelloc=t",
        '  I [label="", style=invis, width=0]',
        "  I -> s0",
    ]
    for v in drawn:
        rows = [f"{name} ({r},{c})" for name, (r, c) in
                zip(world.agent_names, world.positions(system.cells[v]), strict=True)]
        rows.append(f"m={system.memory[v]}")
        attrs = [f'label="{_esc(chr(10).join(rows))}"']
        if bottom[comp[v]]:
            fill = {1: _FILL_GOOD, 0: _FILL_BAD}.get(verdict_of[comp[v]], _FILL_MIXED)
            attrs.append(f'style=filled, fillcolor="{fill}"')
        if v in run:
            attrs.append(f'penwidth=2.5, color="{VIOLATION}"')
        lines.append(f"  s{v} [{', '.join(attrs)}]")
    more = False
    for v in drawn:
        for w, bits, p in system.succ[v]:
            if w not in on:
                more = True
                continue
            letter = world.label_set(bits)
            text = f"{p:.3g}" + (f" {letter_text(letter)}" if letter else "")
            attrs = [f'label="{_esc(text)}"']
            if (v, w) in run_edges:
                attrs.append(f'penwidth=2.5, color="{VIOLATION}", fontcolor="{VIOLATION}"')
            lines.append(f"  s{v} -> s{w} [{', '.join(attrs)}]")
    if more:
        lines.append('  more [label="…", shape=plaintext]')
        for v in drawn:
            if any(w not in on for w, _b, _p in system.succ[v]):
                lines.append(f"  s{v} -> more [style=dashed]")
    lines.append("}")
    return "\n".join(lines) + "\n"
