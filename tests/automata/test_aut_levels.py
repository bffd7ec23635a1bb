"""SCCs, progress levels and distance to acceptance: properties over random and translated automata."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_aut_buchi import automata, brute_accepts_guard

from ltlrl.automata import BuchiAutomaton, distance_to_acceptance, progress_levels, reachable_states, sccs
from ltlrl.automata.levels import accepting_sccs, live_states
from ltlrl.ltl.formula import TRUE, Formula


def brute_live(aut: BuchiAutomaton) -> set[int]:
    """States that can reach an accepting state lying on a cycle: fixpoints over the raw edge list."""
    all_letters = [frozenset(ap for j, ap in enumerate(aut.aps) if k >> j & 1) for k in range(aut.n_letters)]
    usable = {(s, d) for s, g, d in aut.edges if any(brute_accepts_guard(g, x) for x in all_letters)}

    def reach(q: int) -> set[int]:  # reachable in >= 1 step
        out: set[int] = set()
        frontier = {q}
        while frontier:
            nxt = {d for s, d in usable if s in frontier}
            frontier = nxt - out
            out |= nxt
        return out

    reach_of = {q: reach(q) for q in range(aut.n_states)}
    on_acc_cycle = {f for f in aut.accepting if f in reach_of[f]}
    return {q for q in range(aut.n_states) if q in on_acc_cycle or reach_of[q] & on_acc_cycle}


def check_level_properties(aut: BuchiAutomaton) -> None:
    lv = progress_levels(aut)
    assert set(lv) == set(range(aut.n_states))
    live = brute_live(aut)
    # dead <=> cannot reach an accepting cycle
    assert {q for q, v in lv.items() if v is not None} == live == set(live_states(aut))
    if aut.initial in live:
        assert lv[aut.initial] == 0
    comps = sccs(aut)
    assert sorted(q for c in comps for q in c) == list(range(aut.n_states))
    comp_of = {q: k for k, c in enumerate(comps) for q in c}
    for c in comps:  # exactly equal within an SCC
        assert len({lv[q] for q in c}) == 1
    reach = reachable_states(aut)
    graph = aut.graph()
    for p in range(aut.n_states):
        for q in graph[p]:
            assert comp_of[p] <= comp_of[q]  # topological order of the SCC list
            if lv[p] is None or lv[q] is None:
                continue
            if p in reach:  # monotone along edges of the reachable part; strict across SCCs
                assert lv[q] >= lv[p]  # type: ignore[operator]
                if comp_of[p] != comp_of[q]:
                    assert lv[q] > lv[p]  # type: ignore[operator]
            elif q not in reach:
                assert lv[q] >= lv[p]  # type: ignore[operator]
    dist = distance_to_acceptance(aut)
    for q in range(aut.n_states):
        assert (dist[q] is None) == (lv[q] is None)
    acc_cycle_states = {q for c in accepting_sccs(aut) for q in c}
    for q in range(aut.n_states):
        d = dist[q]
        if d is None:
            continue
        if d == 0:
            assert q in acc_cycle_states
        else:  # some successor is one step closer, none is more than one step closer
            succ_d = [dist[s] for s in graph[q] if dist[s] is not None]
            assert min(succ_d) == d - 1  # type: ignore[type-var]


@settings(max_examples=150)
@given(automata())
def test_level_properties_on_random_automata(aut: BuchiAutomaton) -> None:
    check_level_properties(aut)


@settings(max_examples=100)
@given(automata())
def test_level_properties_on_trimmed_automata(aut: BuchiAutomaton) -> None:
    t = aut.trim()
    check_level_properties(t)
    lv = progress_levels(t)
    if not t.is_empty():
        assert all(v is not None for v in lv.values())


def _translate_available() -> bool:
    try:
        import ltlrl.automata._builtin  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.skipif(not _translate_available(), reason="the built-in translator is not there yet")
@settings(max_examples=60)
@given(st.data())
def test_level_properties_on_translated_formulas(data: st.DataObject) -> None:
    from strategies import formulas

    from ltlrl.automata import translate

    f: Formula = data.draw(formulas())
    check_level_properties(translate(f, backend="builtin"))


def diamond() -> BuchiAutomaton:
    # A=0, B=1, C=2, D=3: A→B, A→C→D→B, B accepting with a self-loop
    return BuchiAutomaton((), 4, 0, frozenset({1}),
                          ((0, TRUE, 1), (0, TRUE, 2), (2, TRUE, 3), (3, TRUE, 1), (1, TRUE, 1)))


def test_first_reach_counterexample() -> None:
    aut = diamond()
    # breadth-first first-reach would give B level 1 but D level 2: D→B downhill. Longest path fixes it.
    assert progress_levels(aut) == {0: 0, 1: 3, 2: 1, 3: 2}
    assert distance_to_acceptance(aut) == {0: 1, 1: 0, 2: 2, 3: 1}


def test_dead_and_unreachable_states() -> None:
    # 0 → 1 (accepting loop), 0 → 2 (dead sink loop), 3 unreachable but live (3 → 1), 4 isolated
    aut = BuchiAutomaton((), 5, 0, frozenset({1}),
                         ((0, TRUE, 1), (1, TRUE, 1), (0, TRUE, 2), (2, TRUE, 2), (3, TRUE, 1)))
    lv = progress_levels(aut)
    assert lv[0] == 0 and lv[1] == 1 and lv[2] is None and lv[4] is None
    assert lv[3] == 0  # unreachable live state: longest path from the sources of the unreached part
    assert distance_to_acceptance(aut) == {0: 1, 1: 0, 2: None, 3: 1, 4: None}


def test_accepting_state_without_cycle_is_dead() -> None:
    aut = BuchiAutomaton((), 2, 0, frozenset({0}), ((0, TRUE, 1), (1, TRUE, 1)))
    assert progress_levels(aut) == {0: None, 1: None}
    assert accepting_sccs(aut) == ()


def test_sccs_order_is_topological_and_deterministic() -> None:
    aut = BuchiAutomaton((), 4, 0, frozenset({3}),
                         ((0, TRUE, 2), (2, TRUE, 0), (0, TRUE, 1), (2, TRUE, 3), (1, TRUE, 3), (3, TRUE, 3)))
    assert sccs(aut) == (frozenset({0, 2}), frozenset({1}), frozenset({3}))
    assert progress_levels(aut) == {0: 0, 1: 1, 2: 0, 3: 2}
