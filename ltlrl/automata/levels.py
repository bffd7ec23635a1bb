"""SCCs of an automaton, progress levels (longest path in the live condensation) and distance to acceptance.

The learner shapes rewards with a potential that must never go downhill along the automaton's edges. The
paper's Algorithm 2 annotates states breadth-first, giving each state the level at which it is *first*
reached. That is not monotone: with edges A→B, A→C, C→D, D→B, breadth-first first-reach gives B level 1
(reached from A) but D level 2, so the edge D→B goes downhill. Re-annotating a state whenever a longer
path reaches it — i.e. the longest path in the DAG of strongly connected components — fixes it: B gets 3.
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING

from ltlrl.automata.buchi import BuchiAutomaton, _reach, _reverse

if TYPE_CHECKING:  # networkx is imported on first use: it costs ~0.2 s at CLI start-up
    import networkx as nx

__all__ = ["accepting_sccs", "distance_to_acceptance", "live_states", "progress_levels", "sccs",
           "state_graph"]


def state_graph(aut: BuchiAutomaton) -> nx.DiGraph:
    """The automaton's state graph: an edge ``p → q`` when some letter leads from ``p`` to ``q``."""
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(range(aut.n_states))
    g.add_edges_from((p, q) for p, ds in enumerate(aut.graph()) for q in ds)
    return g


def sccs(aut: BuchiAutomaton) -> tuple[frozenset[int], ...]:
    """The strongly connected components, in a topological order of the condensation (sources first).

    Ties are broken by the smallest state, so the order is deterministic.

    Examples
    --------
    >>> from ltlrl.ltl.formula import TRUE
    >>> aut = BuchiAutomaton((), 3, 0, {2}, [(0, TRUE, 1), (1, TRUE, 0), (1, TRUE, 2), (2, TRUE, 2)])
    >>> sccs(aut)
    (frozenset({0, 1}), frozenset({2}))
    """
    import networkx as nx

    g = state_graph(aut)
    comps = [frozenset(c) for c in nx.strongly_connected_components(g)]
    cond = nx.condensation(g, scc=comps)
    order = nx.lexicographical_topological_sort(cond, key=lambda c: min(comps[c]))
    return tuple(comps[c] for c in order)


def _component_has_edge(aut: BuchiAutomaton, comp: frozenset[int]) -> bool:
    graph = aut.graph()
    return any(d in comp for q in comp for d in graph[q])


def accepting_sccs(aut: BuchiAutomaton) -> tuple[frozenset[int], ...]:
    """The SCCs that contain an accepting state and at least one edge (so an accepting cycle)."""
    return tuple(c for c in sccs(aut) if c & aut.accepting and _component_has_edge(aut, c))


def live_states(aut: BuchiAutomaton) -> frozenset[int]:
    """States from which an accepting cycle is reachable; the others are *dead*."""
    seeds = [q for c in accepting_sccs(aut) for q in c]
    return frozenset(_reach(_reverse(aut.graph()), seeds))


def progress_levels(aut: BuchiAutomaton) -> dict[int, int | None]:
    """Progress level of every state: the longest path in the condensation of the live states.

    Dead states (no accepting cycle reachable) get ``None``. A live state reachable from the initial state
    gets the length of the longest path, counted in SCC boundaries crossed, from the initial state's SCC
    (level 0) to its SCC, using live states only. Live states not reachable from the initial state (absent
    from trimmed automata) get the longest path from any source of the remaining live condensation.

    Levels are equal inside an SCC, strictly increase across SCC boundaries and so never decrease along an
    edge between live states reachable from the initial state. See the module docstring for why
    breadth-first *first-reach* levels (the paper's Algorithm 2) are not monotone.

    Examples
    --------
    The counterexample to first-reach annotation: A=0, B=1, C=2, D=3 with A→B, A→C→D→B, B accepting.

    >>> from ltlrl.ltl.formula import TRUE
    >>> aut = BuchiAutomaton((), 4, 0, {1}, [(0, TRUE, 1), (0, TRUE, 2), (2, TRUE, 3), (3, TRUE, 1),
    ...                                      (1, TRUE, 1)])
    >>> progress_levels(aut)
    {0: 0, 1: 3, 2: 1, 3: 2}
    """
    live = live_states(aut)
    comps = [c for c in sccs(aut) if c & live]  # topological order; an SCC is all-live or all-dead
    comp_of = {q: k for k, c in enumerate(comps) for q in c}
    graph = aut.graph()
    succ: list[set[int]] = [set() for _ in comps]
    for k, c in enumerate(comps):
        for q in c:
            for d in graph[q]:
                j = comp_of.get(d)
                if j is not None and j != k:
                    succ[k].add(j)
    reach = _reach(graph, [aut.initial])
    level: list[int | None] = [None] * len(comps)
    start = comp_of.get(aut.initial)
    if start is not None:
        level[start] = 0
        for k in range(len(comps)):  # topological order: relax longest paths from the start
            lk = level[k]
            if lk is None or not comps[k] & reach:
                continue
            for j in succ[k]:
                lj = level[j]
                if lj is None or lj < lk + 1:
                    level[j] = lk + 1
    # live SCCs unreachable from the initial state: longest path from the sources among them
    rest = [k for k, c in enumerate(comps) if not c & reach]
    rest_set = set(rest)
    unreached_level: dict[int, int] = {}
    for k in rest:
        unreached_level.setdefault(k, 0)
        for j in succ[k]:
            if j in rest_set:
                unreached_level[j] = max(unreached_level.get(j, 0), unreached_level[k] + 1)
    for k, v in unreached_level.items():
        level[k] = v
    out: dict[int, int | None] = {}
    for q in range(aut.n_states):
        ci = comp_of.get(q)
        out[q] = None if ci is None else level[ci]
    return out


def distance_to_acceptance(aut: BuchiAutomaton) -> dict[int, int | None]:
    """Fewest edges from each state to a state on an accepting cycle (0 on one; ``None`` when dead).

    Examples
    --------
    >>> from ltlrl.ltl.formula import TRUE
    >>> aut = BuchiAutomaton((), 4, 0, {1}, [(0, TRUE, 1), (0, TRUE, 2), (2, TRUE, 3), (3, TRUE, 1),
    ...                                      (1, TRUE, 1)])
    >>> distance_to_acceptance(aut)
    {0: 1, 1: 0, 2: 2, 3: 1}
    """
    rev = _reverse(aut.graph())
    dist: dict[int, int] = {q: 0 for c in accepting_sccs(aut) for q in c}
    queue = deque(sorted(dist))
    while queue:
        q = queue.popleft()
        for p in rev[q]:
            if p not in dist:
                dist[p] = dist[q] + 1
                queue.append(p)
    return {q: dist.get(q) for q in range(aut.n_states)}
