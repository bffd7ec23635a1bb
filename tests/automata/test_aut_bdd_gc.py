"""BDD guards survive Python's cyclic garbage collector (a CUDD reference-count race, issue #18).

``dd.cudd`` wraps the result of every BDD operation in a new Python object *before* it takes a CUDD
reference on the result. If that allocation starts a cyclic collection that frees the last Python wrapper of
the very same node (held in a reference cycle), the node is dereferenced to zero (its children with it) and
then referenced again: a live node with dead children, which CUDD later frees under it (abort or
segfault). ltlrl therefore (1) keeps BDDs out of reference cycles and (2) runs every BDD computation with the
cyclic collector paused. The stress runs in a subprocess, so a crash fails this test instead of the suite.
"""

from __future__ import annotations

import gc
import subprocess
import sys
import textwrap

import pytest

from ltlrl.automata._bdd import algebra, available_bdd_backends, no_cycle_gc
from ltlrl.automata._builtin import translate_builtin
from ltlrl.ltl import parse

STRESS = textwrap.dedent("""
    import gc, random, sys
    from ltlrl.automata._bdd import algebra

    g = algebra(sys.argv[1])
    n = 16
    var = [g.var(j) for j in range(n)]

    def guard(rng):
        u = g.false
        for _ in range(rng.randint(3, 6)):
            c = g.true
            for j in rng.sample(range(n), rng.randint(2, 4)):
                c = c & (var[j] if rng.random() < 0.5 else ~var[j])
            u = u | c
        return u

    for seed in (1, 3, 5):
        rng = random.Random(seed)
        for _ in range(10):
            u = guard(rng)
            for k in range(1, 150):
                g.isop(u)  # the guard printer's sum of products (guards over more than 8 propositions)
                # a cyclic collection fires after k more allocations: somewhere inside the next call
                gc.set_threshold(gc.get_count()[0] + k)
                g.isop(u)  # recomputes the very nodes the previous call made
                g.min_letter(u, fewest=True)
                gc.set_threshold(700)
                g.clear_caches()
                if sys.argv[1] == "cudd":
                    g.mgr.assert_consistent()  # Cudd_DebugCheck: e.g. no live node with dead children
    print("ok")
""")




@pytest.mark.skipif("cudd" not in available_bdd_backends(), reason="dd.cudd not built here")
def test_cyclic_gc_pressure_does_not_corrupt_cudd() -> None:
    res = subprocess.run([sys.executable, "-c", STRESS, "cudd"], capture_output=True, text=True, timeout=170,
                         check=False)
    assert res.returncode == 0 and res.stdout.strip() == "ok", (
        f"exit {res.returncode} (negative: killed by a signal)\n{res.stdout[-2000:]}\n{res.stderr[-2000:]}")


def test_no_cyclic_collection_runs_inside_bdd_work() -> None:
    from ltlrl.automata._bdd import _CollectorPause

    inside: list[int] = []
    outside: list[int] = []

    def watch(phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            (inside if _CollectorPause.depth else outside).append(info["generation"])

    f = parse("G(p1 -> F q1) & G(p2 -> F q2) & F(p3 | p4 | p5 | p6 | p7 | p8 | p9 | p10)")
    old = gc.get_threshold()
    gc.callbacks.append(watch)
    try:
        gc.set_threshold(1)
        aut = translate_builtin(f)
        aut.to_hoa()
        aut.is_deterministic()
        aut.max_branching()
        aut.accepting_lasso()
    finally:
        gc.callbacks.remove(watch)
        gc.set_threshold(*old)
    assert not inside, f"{len(inside)} cyclic collections ran during BDD work"
    assert outside  # the collector kept running between BDD computations
    assert gc.isenabled()


def test_no_cycle_gc_nests_and_restores_the_collector_state() -> None:
    assert gc.isenabled()
    with no_cycle_gc():
        assert not gc.isenabled()
        with no_cycle_gc():
            assert not gc.isenabled()
        assert not gc.isenabled()
    assert gc.isenabled()
    gc.disable()
    try:
        with no_cycle_gc():
            pass
        assert not gc.isenabled()  # a caller's own gc.disable() is respected
    finally:
        gc.enable()
    with pytest.raises(ZeroDivisionError), no_cycle_gc():
        _ = 1 / 0
    assert gc.isenabled()


def test_printing_leaves_no_bdd_in_a_reference_cycle() -> None:
    g = algebra()
    var = [g.var(j) for j in range(12)]
    u = g.false
    for j in range(0, 12, 2):
        u = u | (var[j] & ~var[j + 1])
    gc.collect()
    gc.set_debug(gc.DEBUG_SAVEALL)  # what a collection finds goes to gc.garbage instead of being freed
    try:
        g.clear_caches()
        g.isop(u)
        g.min_letter(u, fewest=True)
        g.to_formula(u, tuple(f"p{j}" for j in range(12)))
        translate_builtin(parse("F p1 & G(p1 | p2 | p3 | p4 | p5 | p6 | p7 | p8 | p9 | p10)")).to_hoa()
        gc.collect()
        in_cycles = [x for x in gc.garbage if type(x).__module__.startswith("dd.")]
        in_cycles += [x for x in gc.garbage if isinstance(x, dict | list | tuple)
                      and any(type(y).__module__.startswith("dd.") for y in
                              (x.values() if isinstance(x, dict) else x))]
    finally:
        gc.set_debug(0)
        gc.garbage.clear()
    assert not in_cycles, in_cycles[:3]
