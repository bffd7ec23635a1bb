"""Write the golden cases of the suite: verify/cases/NAME/{scenario.toml, policy.json, expected.json}.

Each case folder is a run directory (``ltlrl verify verify/cases/NAME`` works). The policies are written by
hand below — the decisions, the memory automaton — except ``reach_avoid_5x5_ok``, made by the brute-force
BFS in verify/bfs_policy.py. Re-run after changing a case: ``python verify/make_cases.py``; the output is
byte-stable, and tests/verify/test_verify_suite.py checks the files are up to date.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from ltlrl._io import atomic_write_json, atomic_write_text
from ltlrl.automata import BuchiAutomaton
from ltlrl.envs import parse_scenario
from ltlrl.ltl import TRUE, Atom, Not
from ltlrl.policy import Policy, write_policy

HERE = Path(__file__).resolve().parent
CASES = HERE / "cases"
ROOT = HERE.parent

#: A memoryless policy's automaton: one state, accepting, a ``true`` self-loop.
NO_MEMORY = BuchiAutomaton((), 1, 0, frozenset({0}), ((0, TRUE, 0),))
PRIM = ("up", "down", "left", "right", "stay")

TINY = """\
# A 3x3 room: reach G, never touch the obstacle in the middle.
name = "tiny"
task = "F goal & G !obs"
map = [
  "1..",
  ".o.",
  "..G",
]

[[agents]]
name = "r1"
options = ["go_to(G)"]

[propositions]
goal = { agent = "r1", region = "G" }
"""

TWO = """\
# Two robots in a 3x3 room: r1 to A (bottom left), r2 to B (bottom right), never meeting.
name = "two"
task = "F goal1 & F goal2 & G !obs & G !collision"
map = [
  "1.2",
  "...",
  "A.B",
]

[[agents]]
name = "r1"

[[agents]]
name = "r2"

[propositions]
goal1 = { agent = "r1", region = "A" }
goal2 = { agent = "r2", region = "B" }
"""

SHELF = """\
# Pick then drop: the pick station P is on the left, the drop station D on the right.
name = "shelf"
task = "F (pick & F drop) & G !obs"
map = [
  "..1..",
  ".#o#.",
  "P...D",
]

[regions]
PICK = "P"
DROP = "D"

[[agents]]
name = "r1"
options = ["go_to(PICK)", "go_to(DROP)"]

[propositions]
pick = { agent = "r1", region = "PICK" }
drop = { agent = "r1", region = "DROP" }
"""

CORRIDOR_SLIP = """\
# A corridor with slippery floor (slip = 0.1): with slip, some run never reaches G (it keeps slipping).
name = "corridor_slip"
task = "F goal"
slip = 0.1
map = ["1.G"]

[[agents]]
name = "r1"

[propositions]
goal = { agent = "r1", region = "G" }
"""

LEDGE_SLIP = """\
# A ledge (slip = 0.1): the first step passes the obstacle, and a slip down lands in it. P(!obs U goal)
# = 1369/1407 ≈ 0.973 (by hand: a = 37/40 b + 1/20 a, b = 37/40 + 1/40 a + 1/20 b).
name = "ledge_slip"
task = "!obs U goal"
slip = 0.1
forbidden = []
map = [
  "1.",
  "oG",
]

[[agents]]
name = "r1"

[propositions]
goal = { agent = "r1", region = "G" }
"""

#: P(!obs U goal) of the ledge case's policy, solved by hand.
LEDGE_P = 1369 / 1407

WALLED_SLIP = """\
# Slippery floor, but the obstacle is behind a wall: the safety task holds on every path.
name = "walled_slip"
task = "G !obs"
slip = 0.2
map = [
  "1..",
  "###",
  "o..",
]

[[agents]]
name = "r1"
"""


def _example(name: str) -> str:
    return (ROOT / "examples" / f"{name}.toml").read_text(encoding="utf-8")


def _mem(aps: tuple[str, ...], n: int, acc: set[int], edges: list[tuple[int, Any, int]]) -> BuchiAutomaton:
    return BuchiAutomaton(aps, n, 0, frozenset(acc), tuple(edges))


def _policy(
    text: str,
    decisions: dict,
    *,
    options: tuple[tuple[str, ...], ...] | None = None,
    automaton: BuchiAutomaton = NO_MEMORY,
    memory: dict | None = None,
    note: str = "",
) -> Policy:
    sc = parse_scenario(text, source="scenario.toml")
    if options is None:
        from ltlrl.envs import GridWorld

        w = GridWorld.from_scenario(sc)
        options = tuple(w.option_names(i) for i in range(w.n_agents))
    full = {}
    for key, choose in decisions.items():
        pos, m, active = key if len(key) == 3 else (key, 0, (None,) * len(sc.agents))
        full[(tuple(pos), m, tuple(active))] = tuple(choose)
    return Policy(
        sc.sha256,
        sc.task,
        sc.agent_names,
        options,
        automaton,
        full,
        memory or {},
        {"source": "hand-written (verify/make_cases.py)", "note": note},
    )


def _one(*pos: tuple[int, int]) -> tuple[tuple[int, int], ...]:
    return tuple(pos)


def cases() -> dict[str, tuple[str, Policy, dict[str, Any]]]:
    """name -> (scenario text, policy, expected)."""
    out: dict[str, tuple[str, Policy, dict[str, Any]]] = {}
    idle = (None,)
    # ---- tiny: one agent, primitives
    walk = {
        _one((0, 0)): ["right"],
        _one((0, 1)): ["right"],
        _one((0, 2)): ["down"],
        _one((1, 2)): ["down"],
        _one((2, 2)): ["stay"],
    }
    out["tiny_ok"] = (
        TINY,
        _policy(TINY, walk, note="right, right, down, down, then stay at G"),
        {"verdict": "certified", "plan_cost": [4, 1]},
    )
    out["tiny_enters_obstacle"] = (
        TINY,
        _policy(
            TINY,
            {
                _one((0, 0)): ["right"],
                _one((0, 1)): ["down"],
                _one((1, 1)): ["down"],
                _one((2, 1)): ["right"],
                _one((2, 2)): ["stay"],
            },
            note="cuts through the obstacle",
        ),
        {
            "verdict": "violated",
            "kind": "invariant",
            "at": 2,
            "reason": "t=2: agent r1 enters obstacle at (1, 1)",
        },
    )
    out["tiny_loops_before_goal"] = (
        TINY,
        _policy(
            TINY,
            {_one((0, 0)): ["right"], _one((0, 1)): ["left"]},
            note="walks back and forth in the top row",
        ),
        {"verdict": "violated", "kind": "task", "reason": "agent r1 never reaches goal (region G)"},
    )
    incomplete = dict(walk)
    del incomplete[_one((1, 2))]
    out["tiny_incomplete"] = (
        TINY,
        _policy(TINY, incomplete, note="no decision at (1, 2)"),
        {
            "verdict": "violated",
            "kind": "incomplete",
            "at": 3,
            "reason": "t=3: policy incomplete at positions [(1, 2)]",
        },
    )
    out["tiny_options_ok"] = (
        TINY,
        _policy(
            TINY, {_one((0, 0)): ["go_to(G)"], _one((2, 2)): ["stay"]}, note="go_to(G) runs for four steps"
        ),
        {"verdict": "certified", "plan_cost": [4, 1]},
    )
    out["tiny_not_initiable"] = (
        TINY,
        _policy(
            TINY,
            {_one((0, 0)): ["go_to(G)"], _one((2, 2)): ["go_to(G)"]},
            note="go_to(G) cannot start inside G",
        ),
        {
            "verdict": "violated",
            "kind": "not_initiable",
            "at": 4,
            "reason": "the policy chooses 'go_to(G)' for agent r1 at (2, 2), where it cannot be started",
        },
    )
    g = Atom("goal")
    stuck = _mem(("goal",), 1, {0}, [(0, Not(g), 0)])
    out["tiny_memory_stuck"] = (
        TINY,
        _policy(TINY, walk, automaton=stuck, note="the memory automaton cannot read 'goal'"),
        {"verdict": "violated", "kind": "stuck", "at": 4, "reason": "the policy's memory is stuck"},
    )
    fg = _mem(("goal",), 2, {1}, [(0, TRUE, 0), (0, g, 1), (1, TRUE, 1)])
    walk_m = {(pos, m, idle): ch for pos, ch in walk.items() for m in (0, 1)}
    out["tiny_memory_ambiguous"] = (
        TINY,
        _policy(TINY, walk_m, automaton=fg, note="memory may stay in 0 or move to 1 on goal; no entry"),
        {"verdict": "violated", "kind": "ambiguous", "at": 4, "reason": "several successors of state 0"},
    )
    resolved = {(((2, 2),), idle, 0, frozenset({"goal"})): 1}
    out["tiny_memory_resolved"] = (
        TINY,
        _policy(TINY, walk_m, automaton=fg, memory=resolved, note="a memory entry resolves the choice"),
        {"verdict": "certified", "plan_cost": [4, 1]},
    )
    # ---- two agents
    two_ok = {
        ((0, 0), (0, 2)): ["down", "down"],
        ((1, 0), (1, 2)): ["down", "down"],
        ((2, 0), (2, 2)): ["stay", "stay"],
    }
    out["two_ok"] = (
        TWO,
        _policy(TWO, two_ok, note="both walk straight down"),
        {"verdict": "certified", "plan_cost": [2, 1]},
    )
    out["two_collide"] = (
        TWO,
        _policy(
            TWO,
            {((0, 0), (0, 2)): ["right", "left"], ((0, 1), (0, 1)): ["stay", "stay"]},
            note="both step to the middle",
        ),
        {
            "verdict": "violated",
            "kind": "invariant",
            "at": 1,
            "reason": "t=1: agents r1 and r2 collide at (0, 1)",
        },
    )
    out["two_swap"] = (
        TWO,
        _policy(
            TWO,
            {
                ((0, 0), (0, 2)): ["right", "stay"],
                ((0, 1), (0, 2)): ["right", "left"],
                ((0, 2), (0, 1)): ["stay", "stay"],
            },
            note="r1 and r2 swap cells",
        ),
        {
            "verdict": "violated",
            "kind": "invariant",
            "at": 2,
            "reason": "t=2: agents r1 and r2 swap cells (0, 1) and (0, 2)",
        },
    )
    out["two_one_goal"] = (
        TWO,
        _policy(
            TWO,
            {
                ((0, 0), (0, 2)): ["down", "stay"],
                ((1, 0), (0, 2)): ["down", "stay"],
                ((2, 0), (0, 2)): ["stay", "stay"],
            },
            note="r2 never moves",
        ),
        {"verdict": "violated", "kind": "task", "reason": "agent r2 never reaches goal2 (region B)"},
    )
    # ---- shipped examples
    ra = _example("reach_avoid_5x5")
    sys.path.insert(0, str(HERE))
    from bfs_policy import shortest_lasso_policy

    ra_policy, _, _ = shortest_lasso_policy(
        parse_scenario(ra, source="scenario.toml"), meta={"source": "verify/bfs_policy.py (shortest lasso)"}
    )
    out["reach_avoid_5x5_ok"] = (ra, ra_policy, {"verdict": "certified", "plan_cost": [12, 1]})
    ra_sc = parse_scenario(ra, source="scenario.toml")
    naive: dict = {
        (((0, 0), (0, 4)), 0, (None, None)): ["go_to(G1)", "go_to(G2)"],
        (((4, 2), (4, 4)), 0, (None, None)): ["stay", "stay"],
    }
    for cell in ra_sc.grid.free_cells():  # r1 waits at its goal while r2 is on its way
        naive[(((4, 2), cell), 0, (None, "go_to(G2)"))] = ["stay", "go_to(G2)"]
    out["reach_avoid_5x5_naive_options"] = (
        ra,
        _policy(ra, naive, note="both start their go_to at once; r2's shortest route runs through r1's goal"),
        {"verdict": "violated", "kind": "invariant", "reason": "agents r1 and r2 collide at (4, 2)"},
    )
    patrol = _example("patrol")
    a, b = Atom("a"), Atom("b")
    out["patrol_ok"] = (
        patrol,
        _policy(
            patrol,
            {_one((2, 2)): ["go_to(A)"], _one((0, 0)): ["go_to(B)"], _one((4, 4)): ["go_to(A)"]},
            note="memoryless: at A go to B, at B go to A",
        ),
        {"verdict": "certified"},
    )
    seen_b = _mem(("b",), 2, {1}, [(0, Not(b), 0), (0, b, 1), (1, TRUE, 1)])
    out["patrol_never_returns"] = (
        patrol,
        _policy(
            patrol,
            {
                (((2, 2),), 0, idle): ["go_to(A)"],
                (((0, 0),), 0, idle): ["go_to(B)"],
                (((4, 4),), 1, idle): ["go_to(A)"],
                (((0, 0),), 1, idle): ["stay"],
            },
            automaton=seen_b,
            note="finite memory 'seen b': after the first visit of B it returns to A and stays",
        ),
        {"verdict": "violated", "kind": "task", "reason": "b does not hold again and again"},
    )
    _ = a
    out["shelf_ok"] = (
        SHELF,
        _policy(
            SHELF,
            {_one((0, 2)): ["go_to(PICK)"], _one((2, 0)): ["go_to(DROP)"], _one((2, 4)): ["stay"]},
            note="pick, then drop",
        ),
        {"verdict": "certified"},
    )
    out["shelf_wrong_order"] = (
        SHELF,
        _policy(
            SHELF,
            {_one((0, 2)): ["go_to(DROP)"], _one((2, 4)): ["go_to(PICK)"], _one((2, 0)): ["stay"]},
            note="drop first, then pick",
        ),
        {"verdict": "violated", "kind": "task", "reason": "F(pick & F drop) does not hold on this run"},
    )
    # ---- slip: a Markov chain
    out["corridor_slip_violated"] = (
        CORRIDOR_SLIP,
        _policy(
            CORRIDOR_SLIP,
            {_one((0, 0)): ["right"], _one((0, 1)): ["right"], _one((0, 2)): ["stay"]},
            note="fine without slip; with slip a run may slip forever",
        ),
        {"verdict": "violated", "kind": "task", "reason": "some run of the Markov chain", "notion": "surely",
         "both": 1.0},
    )
    out["corridor_slip_almost_surely"] = (
        CORRIDOR_SLIP,
        out["corridor_slip_violated"][1],
        {"verdict": "certified", "notion": "almost-surely", "both": 1.0},
    )
    out["ledge_slip_likely"] = (
        LEDGE_SLIP,
        _policy(
            LEDGE_SLIP,
            {_one((0, 0)): ["right"], _one((0, 1)): ["down"], _one((1, 1)): ["stay"],
             _one((1, 0)): ["right"]},
            note="a slip down on the first step lands in the obstacle (complete: a run that stops fails)",
        ),
        {"verdict": "certified", "notion": "probability", "min_probability": 0.9, "both": LEDGE_P},
    )
    out["walled_slip_ok"] = (
        WALLED_SLIP,
        _policy(
            WALLED_SLIP,
            {_one((0, 0)): ["right"], _one((0, 1)): ["right"], _one((0, 2)): ["left"]},
            note="slips cannot cross the wall",
        ),
        {"verdict": "certified"},
    )
    return out


def write_cases(target: Path = CASES) -> list[str]:
    """Write every case under ``target``; returns the case names."""
    names = []
    for name, (text, policy, expected) in cases().items():
        d = target / name
        atomic_write_text(d / "scenario.toml", text)
        write_policy(d / "policy.json", policy)
        atomic_write_json(d / "expected.json", expected)
        names.append(name)
    return names


if __name__ == "__main__":
    written = write_cases()
    print(json.dumps({"written": len(written), "cases": written}, indent=1))
