"""Mutation tests: over hundreds of mutated policies the verifier agrees with an automaton-free referee.

The referee simulates the policy step by step (the execution semantics of docs/architecture.md, written
here again without the verifier's code), finds the lasso, and decides it with ``ltlrl.ltl.evaluate`` plus
the invariant check on its labels. Base policies: shortest lassos by brute-force BFS (verify/bfs_policy.py)
filled with random decisions elsewhere, and the hand-written option policies of the suite.
"""

from __future__ import annotations

import importlib.util
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ltlrl.envs import GridWorld, Scenario, load_scenario
from ltlrl.ltl import evaluate
from ltlrl.policy import Policy, read_policy
from ltlrl.verify import verify_policy

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("bfs_policy", ROOT / "verify" / "bfs_policy.py")
assert _spec is not None and _spec.loader is not None
bfs_policy = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bfs_policy)

MOVES = {"up": (-1, 0), "down": (1, 0), "left": (0, -1), "right": (0, 1), "stay": (0, 0)}


def referee(scenario: Scenario, world: GridWorld, policy: Policy) -> tuple[bool, dict[str, object]]:
    """(certified, details) by direct simulation; slip must be 0."""
    n = world.n_agents
    names = [world.option_names(i) for i in range(n)]
    cells = tuple(world.start)
    active: tuple[str | None, ...] = (None,) * n
    l0 = world.label_set(world.label(cells, cells))
    m = policy.memory_next(world.positions(cells), active, policy.automaton.initial, l0)
    if m is None:
        return False, {"problem": "stuck at start"}
    labels = [l0]
    seen: dict[tuple, int] = {}
    t = 0
    while True:
        state = (cells, active, m)
        if state in seen:
            t0 = seen[state]
            prefix, cycle = labels[: t0 + 1], labels[t0 + 1 :]
            break
        seen[state] = t
        if None in active:
            choose = policy.decide(world.positions(cells), m, active)
            if choose is None:
                return False, {"problem": "incomplete", "t": t}
            for i in range(n):
                if active[i] is None:
                    o = names[i].index(choose[i])
                    if not world.option_initiation(i)[cells[i], o]:
                        return False, {"problem": "not initiable", "t": t}
            running = tuple(choose)
        else:
            running = tuple(a for a in active if a is not None)
        idx = [names[i].index(running[i]) for i in range(n)]
        acts = [int(world.option_action(i)[cells[i], idx[i]]) for i in range(n)]
        new = tuple(int(world.move[cells[i], acts[i]]) for i in range(n))
        lab = world.label_set(world.label(cells, new))
        nact = tuple(None if world.option_terminates(i)[new[i], idx[i]] else running[i] for i in range(n))
        m2 = policy.memory_next(world.positions(new), nact, m, lab)
        if m2 is None:
            return False, {"problem": "memory stuck", "t": t}
        cells, active, m = new, nact, m2
        labels.append(lab)
        t += 1
    task = evaluate(scenario.formula, prefix, cycle)
    forbidden = set(scenario.forbidden)
    inv = {f"!{p}": all(p not in lab for lab in prefix + cycle) for p in sorted(forbidden)}
    return task and all(inv.values()), {"task": task, "invariants": inv, "complete": True}


def run_keys(world: GridWorld, policy: Policy, steps: int = 200) -> list[tuple]:
    """The decision keys the policy's own run uses (simulated, slip 0)."""
    n = world.n_agents
    names = [world.option_names(i) for i in range(n)]
    cells = tuple(world.start)
    active: tuple[str | None, ...] = (None,) * n
    l0 = world.label_set(world.label(cells, cells))
    m = policy.memory_next(world.positions(cells), active, policy.automaton.initial, l0)
    out: list[tuple] = []
    for _ in range(steps):
        if m is None:
            break
        running: tuple[str, ...]
        if None in active:
            key = (world.positions(cells), m, active)
            choose = policy.decisions.get(key)
            if choose is None:
                break
            if key not in out:
                out.append(key)
            running = choose
        else:
            running = tuple(a for a in active if a is not None)
        idx = [names[i].index(running[i]) for i in range(n)]
        new = tuple(
            int(world.move[cells[i], int(world.option_action(i)[cells[i], idx[i]])]) for i in range(n)
        )
        lab = world.label_set(world.label(cells, new))
        nact = tuple(None if world.option_terminates(i)[new[i], idx[i]] else running[i] for i in range(n))
        m = policy.memory_next(world.positions(new), nact, m, lab)
        cells, active = new, nact
    return out


def _filled(scenario: Scenario, policy: Policy, rng: np.random.Generator) -> Policy:
    """Add random decisions at every idle joint state the policy leaves open (one memory state per m)."""
    world = GridWorld.from_scenario(scenario)
    n = world.n_agents
    decisions = dict(policy.decisions)
    idle = (None,) * n
    for s in range(world.n_joint):
        cells = world.decode(s)
        if len(set(cells)) < n:
            continue
        pos = world.positions(cells)
        for m in range(policy.automaton.n_states):
            if (pos, m, idle) not in decisions:
                decisions[(pos, m, idle)] = tuple(
                    str(
                        rng.choice(
                            [
                                o
                                for o in policy.options[i]
                                if world.option_initiation(i)[cells[i], world.option_names(i).index(o)]
                            ]
                        )
                    )
                    for i in range(n)
                )
    return replace(policy, decisions=decisions)


def _move_towards(a: tuple[int, int], b: tuple[int, int]) -> str:
    dr, dc = b[0] - a[0], b[1] - a[1]
    if abs(dr) >= abs(dc) and dr:
        return "down" if dr > 0 else "up"
    return "right" if dc > 0 else "left" if dc < 0 else "stay"


def mutants(scenario: Scenario, policy: Policy, rng: np.random.Generator, k: int) -> list[tuple[str, Policy]]:
    """``k`` mutants: random choices, into obstacles, into the other agent, dead loops, deletions."""
    world = GridWorld.from_scenario(scenario)
    obstacles = world.grid.obstacles
    keys = sorted(policy.decisions, key=repr)
    on_run = run_keys(world, policy)
    out: list[tuple[str, Policy]] = []
    kinds = ["random", "obstacle", "collision", "loop", "delete"]
    tries = 0
    while len(out) < k and tries < 50 * k:
        tries += 1
        kind = kinds[tries % len(kinds)]
        pool = on_run if on_run and rng.random() < 0.8 else keys  # mostly where it matters
        key = pool[int(rng.integers(len(pool)))]
        pos, _m, active = key
        choose = list(policy.decisions[key])
        idle = [i for i in range(len(active)) if active[i] is None]
        i = int(rng.choice(idle))
        decisions = dict(policy.decisions)
        if kind == "delete":
            del decisions[key]
        elif kind == "random":
            choose[i] = str(rng.choice(policy.options[i]))
        elif kind == "obstacle":
            near = [a for a, (dr, dc) in MOVES.items() if (pos[i][0] + dr, pos[i][1] + dc) in obstacles]
            near = [a for a in near if a in policy.options[i]]
            if not near:
                continue
            choose[i] = near[0]
        elif kind == "collision":
            if len(pos) < 2:
                continue
            j = (i + 1) % len(pos)
            a = _move_towards(pos[i], pos[j])
            if a not in policy.options[i]:
                continue
            choose[i] = a
        elif kind == "loop":
            if "stay" not in policy.options[i]:
                continue
            choose = [c if active[x] is not None else "stay" for x, c in enumerate(choose)]
        if kind != "delete":
            if tuple(choose) == policy.decisions[key]:
                continue
            decisions[key] = tuple(choose)
        out.append((f"{kind}@{key}", replace(policy, decisions=decisions)))
    return out


def _bases() -> list[tuple[str, Scenario, Policy]]:
    rng = np.random.default_rng(20261213)
    out = []
    for name in ("single_agent_3x3", "reach_avoid_3x3", "single_agent_5x5", "reach_avoid_5x5"):
        sc = load_scenario(ROOT / "examples" / f"{name}.toml")
        pol, _, _ = bfs_policy.shortest_lasso_policy(sc)
        out.append((name, sc, _filled(sc, pol, rng)))
        out.append((name + "_lasso_only", sc, pol))
    for case in ("patrol_ok", "shelf_ok", "tiny_options_ok", "two_ok", "tiny_memory_resolved"):
        d = ROOT / "verify" / "cases" / case
        sc = load_scenario(d / "scenario.toml")
        out.append((case, sc, read_policy(d / "policy.json")))
    return out


BASES = _bases()


@pytest.mark.parametrize(("name", "scenario", "policy"), BASES, ids=[b[0] for b in BASES])
def test_base_policies_are_certified(name: str, scenario: Scenario, policy: Policy) -> None:
    cert = verify_policy(scenario, policy, backend="builtin")
    ok, details = referee(scenario, GridWorld.from_scenario(scenario), policy)
    assert ok, details
    assert cert.verdict == "certified", cert.explain()


def test_mutants_agree_with_the_referee() -> None:
    rng = np.random.default_rng(7)
    total = 0
    verdicts = {"certified": 0, "violated": 0}
    kinds: dict[str, int] = {}
    for name, sc, pol in BASES:
        world = GridWorld.from_scenario(sc)
        for label, mutant in mutants(sc, pol, rng, 20):
            ok, details = referee(sc, world, mutant)
            cert = verify_policy(sc, mutant, backend="builtin")
            assert cert.certified == ok, (
                f"{name} {label}: verifier {cert.verdict}, referee {details}\n{cert.explain()}"
            )
            if details.get("complete"):
                assert cert.complete
                assert cert.accepts == details["task"], f"{name} {label}"
                assert dict(cert.invariants) == details["invariants"], f"{name} {label}"
            else:
                assert not cert.complete and cert.counterexample is not None
            if cert.counterexample is not None:
                kinds[cert.counterexample.kind] = kinds.get(cert.counterexample.kind, 0) + 1
            verdicts[cert.verdict] += 1
            total += 1
    assert total >= 200
    # the mutants are not all of one kind
    assert verdicts["certified"] >= 10 and verdicts["violated"] >= 100, verdicts
    assert {"task", "invariant", "incomplete"} <= set(kinds), kinds


_TWO = load_scenario(ROOT / "verify" / "cases" / "two_ok" / "scenario.toml")
_TWO_WORLD = GridWorld.from_scenario(_TWO)
_TWO_BASE = read_policy(ROOT / "verify" / "cases" / "two_ok" / "policy.json")
_TWO_KEYS = [(_TWO_WORLD.positions(_TWO_WORLD.decode(s)), 0, (None, None)) for s in range(_TWO_WORLD.n_joint)]
_MOVES = ("up", "down", "left", "right", "stay")


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from(_MOVES), min_size=2 * len(_TWO_KEYS), max_size=2 * len(_TWO_KEYS)))
def test_random_complete_policies_agree_with_the_referee(moves: list[str]) -> None:
    """Random memoryless primitive policies on a 3x3 two-robot room: any mix of verdicts, all agreeing."""
    decisions = {k: (moves[2 * j], moves[2 * j + 1]) for j, k in enumerate(_TWO_KEYS)}
    policy = replace(_TWO_BASE, decisions=decisions)
    ok, details = referee(_TWO, _TWO_WORLD, policy)
    cert = verify_policy(_TWO, policy, backend="builtin")
    assert cert.certified == ok, details
    assert cert.complete and details["complete"]
    assert cert.accepts == details["task"] and dict(cert.invariants) == details["invariants"]
