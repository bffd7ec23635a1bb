"""Run the peer tool LCRL (tabular Q-learning) on one reach-avoid grid; print one JSON line per seed.

This script runs INSIDE a separate virtual environment that has LCRL installed (LCRL pulls TensorFlow),
and it does not import ltlrl: the harness (``ltlrl bench``) passes it the grid as JSON. Set up once:

    python3 -m venv /tmp/lcrl-venv && /tmp/lcrl-venv/bin/pip install lcrl dill

Run by hand:

    /tmp/lcrl-venv/bin/python bench/peer_lcrl.py --grid '{"name": "g3", "shape": [3, 3], "start": [0, 0],
        "goal": [[2, 2]], "obstacles": [[1, 0], [1, 1]], "walls": []}' --seeds 0 1

The task is ``F goal & G !obs``. Obstacle cells are enterable (entering one violates the task): they are
labelled ``unsafe``, the label LCRL's own example automata send to the rejecting sink ``-1`` (LCRL's
SlipperyGrid treats the label ``obstacle`` as a *wall*, which is what our ``#`` cells become). The LDBA is
written in LCRL's style (an ``LDBA`` object whose ``step`` is overridden), ``slip_probability = 0``.

Learning calls ``lcrl.core.lcrl_core.LCRL(...).train_ql`` directly with the defaults of ``lcrl.train.train``
(discount 0.95, learning rate 0.9 not decaying, epsilon 0.1, 2500 episodes of at most 4000 iterations);
``train()`` itself is not used because it shows plots and writes result folders. The evaluation mirrors
``train()``'s test: 100 greedy rollouts (ties broken at random, as LCRL does), success = the automaton
accepts (goal reached, no unsafe cell) within the iteration limit; the path length is the number of moves
of a successful rollout, compared with the BFS shortest path.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import random
import sys
import time
from collections import deque
from importlib import metadata
from typing import Any

import numpy as np

__all__ = ["main"]

MOVES = {"right": (0, 1), "up": (-1, 0), "left": (0, -1), "down": (1, 0), "stay": (0, 0)}


def _shortest_path(grid: dict[str, Any]) -> int | None:
    """Moves of the shortest path from start to a goal cell through free (non-obstacle, non-wall) cells."""
    rows, cols = grid["shape"]
    blocked = {tuple(c) for c in grid["obstacles"]} | {tuple(c) for c in grid["walls"]}
    goals = {tuple(c) for c in grid["goal"]}
    start = tuple(grid["start"])
    dist = {start: 0}
    todo = deque([start])
    while todo:
        cell = todo.popleft()
        if cell in goals:
            return dist[cell]
        for dr, dc in list(MOVES.values())[:4]:
            nxt = (cell[0] + dr, cell[1] + dc)
            if 0 <= nxt[0] < rows and 0 <= nxt[1] < cols and nxt not in blocked and nxt not in dist:
                dist[nxt] = dist[cell] + 1
                todo.append(nxt)
    return None


def _build(grid: dict[str, Any], *, slip: float = 0.0, slip_model: str = "ltlrl",
           until: bool = False) -> tuple[Any, Any]:
    """The LCRL MDP (a step-counting SlipperyGrid) and the LDBA of ``F goal & G !unsafe`` (``until``:
    ``!unsafe U goal``, whose accepting state stays accepting whatever comes after the goal).

    ``slip_model = "lcrl"`` is SlipperyGrid's own: with probability ``slip`` a uniformly random action of
    the five (``stay`` included); ``"ltlrl"`` is the model ``ltlrl verify`` checks against: a random one of
    the four moves."""
    from lcrl.automata.ldba import LDBA
    from lcrl.environments.SlipperyGrid import SlipperyGrid

    class CountingGrid(SlipperyGrid):
        """SlipperyGrid that counts environment steps."""

        steps = 0

        def step(self, action: str) -> Any:
            self.steps += 1
            if slip_model == "ltlrl" and slip > 0.0:
                if random.random() < slip:
                    action = random.choice(self.action_space[:4])
                saved, self.slip_probability = self.slip_probability, 0.0
                try:
                    return super().step(action)
                finally:
                    self.slip_probability = saved
            return super().step(action)

    mdp = CountingGrid(
        shape=list(grid["shape"]), initial_state=list(grid["start"]), slip_probability=slip, sink_states=[]
    )
    labels = np.empty(tuple(grid["shape"]), dtype=object)
    labels.fill("safe")
    for r, c in grid["obstacles"]:
        labels[r, c] = "unsafe"
    for r, c in grid["walls"]:
        labels[r, c] = "obstacle"
    for r, c in grid["goal"]:
        labels[r, c] = "goal"
    mdp.labels = labels

    ldba = LDBA(accepting_sets=[[1]])

    def step(self: Any, label: str) -> int:
        # state 0: waiting for the goal; 1: accepting (goal seen); -1: LCRL's rejecting sink
        if self.automaton_state == 0:
            if "unsafe" in label:
                self.automaton_state = -1
            elif "goal" in label:
                self.automaton_state = 1
        elif self.automaton_state == 1 and "unsafe" in label and not until:
            self.automaton_state = -1
        return int(self.automaton_state)

    ldba.step = step.__get__(ldba, LDBA)
    return mdp, ldba


def _test(task: Any, mdp: Any, ldba: Any, iterations: int, n_tests: int) -> tuple[int, list[int]]:
    """LCRL's own greedy test (as in ``lcrl.train.train``): successes and the move counts of successes."""
    successes = 0
    lengths: list[int] = []
    actions = mdp.action_space
    for _ in range(n_tests):
        mdp.reset()
        ldba.reset()
        moves = 0
        while ldba.accepting_frontier_set and moves < iterations and ldba.automaton_state != -1:
            moves += 1
            state = str([*mdp.current_state, ldba.automaton_state])
            qs = [task.Q[state][a] for a in actions] if state in task.Q else [0.0] * len(actions)
            best = random.choice(np.where(np.asarray(qs) == np.max(qs))[0])
            nxt = mdp.step(actions[best])
            ldba.accepting_frontier_function(ldba.step(mdp.state_label(nxt)))
        if not ldba.accepting_frontier_set:
            successes += 1
            lengths.append(moves)
    return successes, lengths


def _write_greedy(task: Any, mdp: Any, grid: dict[str, Any], seed: int, folder: str) -> None:
    """The greedy action of LCRL's Q table per (row, column, automaton state) as JSON (ties to the first
    action, LCRL's order; a state LCRL never visited: ``null``), for ``bench/lcrl_policy.py``."""
    rows, cols = grid["shape"]
    actions = mdp.action_space
    table = {}
    for r in range(rows):
        for c in range(cols):
            for q in (0, 1):
                key = str([r, c, q])
                if key in task.Q:
                    qs = [task.Q[key][a] for a in actions]
                    table[f"{r},{c},{q}"] = actions[int(np.argmax(qs))]
                else:
                    table[f"{r},{c},{q}"] = None
    path = os.path.join(folder, f"{grid.get('name', 'grid')}_seed{seed}.json")
    with open(path, "w", encoding="utf-8") as fh:
        json.dump({"grid": grid, "seed": seed, "actions": actions, "greedy": table}, fh)


def run_seed(
    grid: dict[str, Any],
    seed: int,
    *,
    episodes: int,
    iterations: int,
    discount: float,
    learning_rate: float,
    epsilon: float,
    n_tests: int,
    decay: bool = False,
    slip: float = 0.0,
    slip_model: str = "ltlrl",
    until: bool = False,
    policy_out: str | None = None,
) -> dict[str, Any]:
    """Train LCRL's tabular Q-learning with one seed and evaluate it; a JSON-ready row."""
    from lcrl.core.lcrl_core import LCRL

    # LCRL draws from the global `random` module (and numpy's): seeding them is the only way in.
    random.seed(seed)
    np.random.seed(seed)
    mdp, ldba = _build(grid, slip=slip, slip_model=slip_model, until=until)
    task = LCRL(mdp, ldba, discount, learning_rate, decaying_learning_rate=decay, epsilon=epsilon)
    t0, c0 = time.perf_counter(), time.process_time()
    with open(os.devnull, "w") as sink, contextlib.redirect_stdout(sink):  # LCRL prints every episode
        task.train_ql(episodes, iterations)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    env_steps = mdp.steps
    successes, lengths = _test(task, mdp, ldba, iterations, n_tests)
    if policy_out is not None:
        _write_greedy(task, mdp, grid, seed, policy_out)
    return {
        "scenario": grid.get("name", "grid"),
        "seed": seed,
        "wall_s": round(wall, 4),
        "cpu_s": round(cpu, 4),
        "env_steps": env_steps,
        "episodes": episodes,
        "success_rate": successes / n_tests,
        "success": successes == n_tests,
        "path_length": int(np.median(lengths)) if lengths else None,
        "shortest_path": _shortest_path(grid),
        "q_states": len(task.Q),
        "settings": {
            "discount_factor": discount,
            "learning_rate": learning_rate,
            "decaying_learning_rate": decay,
            "epsilon": epsilon,
            "episode_num": episodes,
            "iteration_num_max": iterations,
            "tests": n_tests,
            "slip_probability": slip,
            "slip_model": slip_model,
            "task": "!unsafe U goal" if until else "F goal & G !unsafe",
        },
        "lcrl_version": metadata.version("lcrl"),
    }


def main(argv: list[str] | None = None) -> int:
    """Command line: one JSON line per seed on stdout."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--grid", required=True, help="the grid as JSON text (shape, start, goal, obstacles, walls)"
    )
    p.add_argument("--seeds", type=int, nargs="+", default=[0])
    p.add_argument("--episodes", type=int, default=2500, help="episode_num (LCRL's default 2500)")
    p.add_argument("--iterations", type=int, default=4000, help="iteration_num_max (LCRL's default 4000)")
    p.add_argument("--discount", type=float, default=0.95)
    p.add_argument("--learning-rate", type=float, default=0.9)
    p.add_argument("--epsilon", type=float, default=0.1)
    p.add_argument("--decaying-learning-rate", action="store_true",
                   help="anneal the learning rate to 0.1 (LCRL's class default; train() turns it off)")
    p.add_argument("--tests", type=int, default=100, help="greedy test rollouts (LCRL's train() uses 100)")
    p.add_argument("--slip", type=float, default=0.0, help="slip probability (SlipperyGrid's default: 0.15)")
    p.add_argument("--slip-model", choices=("ltlrl", "lcrl"), default="ltlrl",
                   help="ltlrl: a slip is a random one of the four moves (what ltlrl verifies against); "
                        "lcrl: SlipperyGrid's own, a random one of the five actions")
    p.add_argument("--until", action="store_true",
                   help="the task !unsafe U goal instead of F goal & G !unsafe")
    p.add_argument("--policy-out", metavar="DIR", default=None,
                   help="write the greedy table per seed to DIR/<name>_seed<S>.json (bench/lcrl_policy.py)")
    args = p.parse_args(argv)
    try:
        grid = json.loads(args.grid)
    except json.JSONDecodeError as exc:
        print(f"peer_lcrl.py: error: --grid is not valid JSON: {exc}", file=sys.stderr)
        return 2
    try:
        import lcrl  # noqa: F401
    except ImportError:
        print(
            "peer_lcrl.py: error: lcrl is not installed in this Python "
            "(python3 -m venv /tmp/lcrl-venv && /tmp/lcrl-venv/bin/pip install lcrl dill)",
            file=sys.stderr,
        )
        return 2
    for seed in args.seeds:
        row = run_seed(
            grid,
            seed,
            episodes=args.episodes,
            iterations=args.iterations,
            discount=args.discount,
            learning_rate=args.learning_rate,
            epsilon=args.epsilon,
            n_tests=args.tests,
            decay=args.decaying_learning_rate,
            slip=args.slip,
            slip_model=args.slip_model,
            until=args.until,
            policy_out=args.policy_out,
        )
        print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
