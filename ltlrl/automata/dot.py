"""DOT drawings of Büchi automata in Spot's visual conventions, optionally with SCC clusters and levels."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from ltlrl._style import FONT, VIOLATION
from ltlrl.automata.buchi import BuchiAutomaton
from ltlrl.ltl.formula import TRUE, Formula

__all__ = [
    "FACTOR_MIN_APS",
    "MAX_DRAWN_STATES",
    "SCC_COLORS",
    "common_literals",
    "compact_guard_text",
    "guard_text",
    "to_dot",
]

#: Drawings above this many states are truncated (BFS order from the initial state) with a "…" node.
MAX_DRAWN_STATES = 50

#: Cluster fill colours: accepting SCC, rejecting SCC (live but without an accepting cycle), dead SCC.
SCC_COLORS = {"accepting": "#c1f1c1", "rejecting": "#f1c1c1", "dead": "#e0e0e0"}
HIGHLIGHT = VIOLATION

#: From this many propositions on, the literals every edge requires (``!obs``, ``!collision`` of a task's
#: ``G !p`` parts) are printed once, under the title, instead of on every edge.
FACTOR_MIN_APS = 3


def guard_text(guard: Formula) -> str:
    """How a guard is written in every output (pictures, ``translate``, ``explain``, the page).

    Examples
    --------
    >>> from ltlrl.ltl import parse
    >>> guard_text(parse("a & !b"))
    'a & !b'
    """
    from ltlrl.ltl import to_string

    return to_string(guard)


def common_literals(aut: BuchiAutomaton, edges: Iterable[tuple[int, Formula, int]] | None = None,
                    ) -> tuple[Formula, list[Formula]]:
    """The literals every edge's guard implies, and each guard without them (Spot-style minimal DNF).

    Returns ``(common, guards)``: ``common`` is the conjunction of the literals (``TRUE`` when there are
    none; then ``guards`` are the edges' own guards, unchanged), and ``guards[k]`` is edge ``k``'s guard
    with those literals set to the value they must have, printed compactly — ``common & guards[k]`` is
    the edge's guard again. ``edges`` defaults to all of ``aut.edges``.

    Examples
    --------
    >>> from ltlrl.automata import translate
    >>> common, guards = common_literals(translate("F goal & G !obs", backend="builtin"))
    >>> str(common), [str(g) for g in guards]
    ('!obs', ['!goal', 'goal', 'true'])
    """
    from ltlrl.automata._bdd import algebra
    from ltlrl.automata._guards import term_formula

    todo = list(aut.edges if edges is None else edges)
    originals = [guard for _src, guard, _dst in todo]
    if not todo:
        return TRUE, originals
    alg = algebra()
    index = {ap: j for j, ap in enumerate(aut.aps)}
    bdds = [alg.from_formula(guard, index) for guard in originals]
    value = care = 0
    for j in range(len(aut.aps)):
        for positive in (True, False):
            lit = alg.lit(j, positive)
            if all(alg.implies(u, lit) for u in bdds):
                care |= 1 << j
                value |= (1 << j) if positive else 0
    if not care:
        return TRUE, originals
    names = [f"v{j}" for j in range(len(aut.aps)) if care >> j & 1]
    return term_formula(aut.aps, (value, care)), [alg.to_formula(alg.exist(names, u), aut.aps) for u in bdds]


def _flat(f: Formula, op: type) -> list[Formula]:
    return [*_flat(f.left, op), *_flat(f.right, op)] if isinstance(f, op) else [f]  # type: ignore[attr-defined]


def compact_guard_text(aps: tuple[str, ...], guard: Formula) -> str:
    """The shorter of the guard's minimal sum of products and its minimal product of sums, as text.

    ``(!a | b) & (!c | d)`` reads better than the four terms of its sum of products; a conjunction of
    literals stays one. (The pictures use this; the text outputs print :func:`guard_text`.)

    Examples
    --------
    >>> from ltlrl.ltl import parse
    >>> compact_guard_text(("a", "b", "c", "d"), parse("(!a | b) & (!c | d)"))
    '(!a | b) & (!c | d)'
    >>> compact_guard_text(("a", "b"), parse("a & !b | b & a"))
    'a'
    """
    from ltlrl.automata._bdd import algebra
    from ltlrl.ltl.formula import And, Not, Or

    alg = algebra()
    u = alg.from_formula(guard, {ap: j for j, ap in enumerate(aps)})
    dnf = guard_text(alg.to_formula(u, aps))
    if alg.is_true(u) or alg.is_false(u):
        return dnf
    clauses = []
    for term in _flat(alg.to_formula(~u, aps), Or):  # De Morgan: not (t1 | t2) = !t1 & !t2
        lits = [lit.arg if isinstance(lit, Not) else Not(lit) for lit in _flat(term, And)]
        text = " | ".join(guard_text(lit) for lit in lits)
        clauses.append(f"({text})" if len(lits) > 1 else text)
    cnf = " & ".join(clauses)
    return cnf if len(cnf) < len(dnf) else dnf


def _esc(s: str) -> str:
    """Escape text for a double-quoted DOT string (``\\n`` sequences in ``s`` stay line breaks)."""
    return s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")


def _draw_order(aut: BuchiAutomaton) -> list[int]:
    graph = aut.graph()
    order = [aut.initial]
    seen = {aut.initial}
    k = 0
    while k < len(order):
        for d in graph[order[k]]:
            if d not in seen:
                seen.add(d)
                order.append(d)
        k += 1
    order += [q for q in range(aut.n_states) if q not in seen]
    return order


def to_dot(aut: BuchiAutomaton, *, title: str | None = None, highlight_states: Iterable[int] = (),
           highlight_edges: Iterable[tuple[int, int]] = (),
           levels: Mapping[int, int | None] | None = None, id_prefix: str | None = None,
           factor: bool | None = None) -> str:
    """The automaton as DOT text, drawn like Spot draws automata.

    ``rankdir=LR``; an invisible point ``I`` points at the initial state; states are circles, accepting
    ones double circles; edge labels are guards in LTL syntax. ``highlight_states`` and
    ``highlight_edges`` (pairs ``(src, dst)``) are drawn bold red. With ``levels`` (state → level or None,
    e.g. from :func:`~ltlrl.automata.levels.progress_levels`) every SCC becomes a ``cluster`` filled green
    (accepting SCC), red (rejecting) or grey (dead), and states read ``q\\nL=k`` (``dead`` for None).
    Above :data:`MAX_DRAWN_STATES` states, the first ones in BFS order are drawn and a ``…`` node marks
    the rest. With ``id_prefix`` (e.g. ``"aut-"``) the SVG elements get ids the step-through page uses:
    ``{prefix}q{state}`` for states and ``{prefix}e{k}`` for ``aut.edges[k]``. The output is deterministic.

    Automata over many propositions stay readable: with ``factor`` (by default when the automaton has at
    least :data:`FACTOR_MIN_APS` propositions) the literals every drawn edge requires
    (:func:`common_literals`: typically ``!collision & !obs``) are said once under the title, "every edge
    also requires …", and each edge shows only the rest of its guard, as the shorter of its minimal sum
    of products and product of sums (:func:`compact_guard_text`).

    Examples
    --------
    >>> from ltlrl.ltl.formula import Atom, TRUE
    >>> aut = BuchiAutomaton(("a",), 2, 0, {1}, [(0, TRUE, 0), (0, Atom("a"), 1), (1, TRUE, 1)])
    >>> text = to_dot(aut, title="F G a")
    >>> "rankdir=LR" in text and '1 [label="1", shape=doublecircle]' in text and 'I -> 0' in text
    True
    """
    hs = set(highlight_states)
    he = set(highlight_edges)
    order = _draw_order(aut)
    truncated = len(order) > MAX_DRAWN_STATES
    drawn = order[:MAX_DRAWN_STATES]
    drawn_set = set(drawn)
    shown = [k for k, (src, _g, dst) in enumerate(aut.edges) if src in drawn_set and dst in drawn_set]
    texts = {k: guard_text(aut.edges[k][1]) for k in shown}
    if factor is None:
        factor = len(aut.aps) >= FACTOR_MIN_APS
    if factor and shown:
        common, rest = common_literals(aut, [aut.edges[k] for k in shown]) if len(shown) > 1 else (TRUE, [])
        if common != TRUE:
            note = f"every edge also requires {guard_text(common)}"
            title = note if title is None else f"{title}\n{note}"
        else:
            rest = [aut.edges[k][1] for k in shown]
        texts = {k: compact_guard_text(aut.aps, g) for k, g in zip(shown, rest, strict=True)}
    lines = ["digraph G {", "  rankdir=LR", f'  node [shape=circle, fontname="{FONT}"]',
             f'  edge [fontname="{FONT}"]', f'  fontname="{FONT}"']
    if id_prefix is not None:
        lines.append(f'  id="{_esc(id_prefix)}graph"')
    if title is not None:
        lines += [f'  label="{_esc(title)}"', "  labelloc=t"]
    lines.append('  I [label="", style=invis, width=0]')
    lines.append(f"  I -> {aut.initial}")

    def node_line(q: int, indent: str) -> str:
        label = str(q)
        if levels is not None:
            lv = levels.get(q)
            label += "\nL=" + ("dead" if lv is None else str(lv))
        attrs = [f'label="{_esc(label)}"']
        if id_prefix is not None:
            attrs.append(f'id="{_esc(id_prefix)}q{q}"')
        if q in aut.accepting:
            attrs.append("shape=doublecircle")
        if q in hs:
            attrs.append(f'penwidth=3, color="{HIGHLIGHT}"')
        return f"{indent}{q} [{', '.join(attrs)}]"

    if levels is not None:
        from ltlrl.automata.levels import accepting_sccs, sccs

        acc_comps = set(accepting_sccs(aut))
        for k, comp in enumerate(sccs(aut)):
            members = sorted(q for q in comp if q in drawn_set)
            if not members:
                continue
            if comp in acc_comps:
                kind = "accepting"
            elif all(levels.get(q) is None for q in comp):
                kind = "dead"
            else:
                kind = "rejecting"
            lines.append(f"  subgraph cluster_{k} {{")
            lines.append(f'    style=filled; color="{SCC_COLORS[kind]}"; fillcolor="{SCC_COLORS[kind]}"; '
                         f'label=""')
            lines += [node_line(q, "    ") for q in members]
            lines.append("  }")
    else:
        lines += [node_line(q, "  ") for q in drawn]

    by_pair: dict[tuple[int, int], list[tuple[int, str]]] = {}
    for k in shown:
        src, _guard, dst = aut.edges[k]
        by_pair.setdefault((src, dst), []).append((k, texts[k]))
    pos = {q: i for i, q in enumerate(drawn)}
    for (src, dst) in sorted(by_pair, key=lambda e: (pos[e[0]], pos[e[1]])):
        for k, label in sorted(by_pair[(src, dst)], key=lambda e: e[1]):
            attrs = [f'label="{_esc(label)}"']
            if id_prefix is not None:
                attrs.append(f'id="{_esc(id_prefix)}e{k}"')
            if (src, dst) in he:
                attrs.append(f'penwidth=3, color="{HIGHLIGHT}", fontcolor="{HIGHLIGHT}"')
            lines.append(f"  {src} -> {dst} [{', '.join(attrs)}]")
    if truncated:
        hidden = len(order) - len(drawn)
        lines.append(f'  more [label="…\\n({hidden} more states)", shape=plaintext]')
        cut = sorted({src for src, _g, dst in aut.edges if src in drawn_set and dst not in drawn_set},
                     key=lambda q: pos[q])
        lines += [f"  {src} -> more [style=dashed]" for src in cut]
    lines.append("}")
    return "\n".join(lines) + "\n"
