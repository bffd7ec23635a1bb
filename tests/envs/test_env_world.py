"""The compiled GridWorld: moves, labels, options (policy and termination), slip distribution."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from ltlrl.envs import ACTIONS, GridEnv, GridWorld, parse_scenario
from ltlrl.errors import LtlrlError

UP, DOWN, LEFT, RIGHT, STAY = range(5)


def world(
    map_rows: list[str],
    *,
    agents: int = 1,
    options: str = '["go_to(G)", "avoid_obstacle"]',
    slip: float = 0.0,
    props: str = "",
) -> GridWorld:
    text = f'task = "true"\nslip = {slip}\nmap = {map_rows!r}\n'.replace("'", '"')
    for i in range(agents):
        text += f'[[agents]]\nname = "r{i + 1}"\noptions = {options}\n'
    if props:
        text += "[propositions]\n" + props
    return GridWorld.from_scenario(parse_scenario(text))


def run_option(w: GridWorld, agent: int, name: str, cell: int, limit: int = 100) -> list[int]:
    o = w.option_index(agent, name)
    path = [cell]
    for _ in range(limit):
        cell = int(w.move[cell, w.option_action(agent)[cell, o]])
        path.append(cell)
        if w.option_terminates(agent)[cell, o]:
            return path
    raise AssertionError("option did not terminate")


def test_moves_walls_and_borders() -> None:
    w = world(["1.#", "..G"], options="[]")
    c = w.cell_index
    assert w.n_cells == 5 and (0, 2) not in c
    assert w.move[c[(0, 0)], UP] == c[(0, 0)]  # border
    assert w.move[c[(0, 0)], LEFT] == c[(0, 0)]
    assert w.move[c[(0, 1)], RIGHT] == c[(0, 1)]  # wall
    assert w.move[c[(0, 1)], DOWN] == c[(1, 1)]
    assert w.move[c[(1, 2)], UP] == c[(1, 2)]  # wall above
    assert (w.move[:, STAY] == np.arange(w.n_cells)).all()


def test_obstacles_are_enterable() -> None:
    w = world(["1o.", "..G"], options="[]")
    c = w.cell_index
    assert w.move[c[(0, 0)], RIGHT] == c[(0, 1)]
    assert w.label_set(w.label((c[(0, 0)],), (c[(0, 1)],))) == {"obs"}


def test_primitive_options_first_in_actions_order() -> None:
    w = world(["1.", ".G"])
    names = w.option_names(0)
    assert names[:5] == ACTIONS and names[5:] == ("go_to(G)", "avoid_obstacle")
    for a in range(5):
        o = w.options[0][a]
        assert o.kind == "primitive" and o.initiation.all() and o.terminates.all() and (o.action == a).all()
    assert world(["1.", ".G"]).options[0][5].kind == "go_to"
    no_opts = GridWorld.from_scenario(world(["1.", ".G"]).scenario, use_options=False)  # type: ignore[arg-type]
    assert no_opts.option_names(0) == ACTIONS


def test_go_to_shortest_path_avoiding_obstacles() -> None:
    w = world(["1o.", "...", "..G"])
    c = w.cell_index
    path = run_option(w, 0, "go_to(G)", c[(0, 0)])
    assert len(path) - 1 == 4
    assert not any(w.obstacle[p] for p in path)
    assert w.cells[path[-1]] == (2, 2)
    o = w.options[0][w.option_index(0, "go_to(G)")]
    assert not o.initiation[c[(2, 2)]] and o.terminates[c[(2, 2)]]  # lasts >= 1 step
    assert o.initiation[c[(0, 0)]] and o.action[c[(2, 2)]] == STAY


def test_go_to_detour_around_obstacle_wall() -> None:
    w = world(["1....", "oooo.", "G...."])
    c = w.cell_index
    path = run_option(w, 0, "go_to(G)", c[(0, 0)])
    assert len(path) - 1 == 10 and not any(w.obstacle[p] for p in path)


def test_go_to_unreachable_cells_stay_and_terminate() -> None:
    # G is reachable from the start, but not from the cell (2, 0) enclosed by obstacles
    w = world(["1.G", "oo.", ".o."])
    c = w.cell_index
    o = w.options[0][w.option_index(0, "go_to(G)")]
    assert not o.initiation[c[(2, 0)]]
    assert o.action[c[(2, 0)]] == STAY and o.terminates[c[(2, 0)]]
    # an obstacle cell can start the walk and leave it
    assert o.initiation[c[(1, 1)]] and w.move[c[(1, 1)], o.action[c[(1, 1)]]] == c[(0, 1)]


def test_avoid_obstacle_definition() -> None:
    w = world(["1....", ".o...", ".....", "....G"])
    c = w.cell_index
    o = w.options[0][w.option_index(0, "avoid_obstacle")]
    adjacent = {c[(0, 1)], c[(1, 0)], c[(1, 2)], c[(2, 1)], c[(1, 1)]}
    assert set(np.flatnonzero(o.initiation)) == adjacent
    for cell in adjacent:
        path = run_option(w, 0, "avoid_obstacle", cell)
        end = w.cells[path[-1]]
        assert abs(end[0] - 1) + abs(end[1] - 1) >= 2  # no obstacle adjacent at the end
        assert not any(w.obstacle[p] for p in path[1:])
    # from (1, 2) both (0, 2) and (1, 3) are clear (distance 2 to the obstacle): ACTIONS order, up first
    assert w.cells[run_option(w, 0, "avoid_obstacle", c[(1, 2)])[-1]] == (0, 2)
    # on the obstacle itself it first leaves it, then reaches a diagonal neighbour (clear)
    assert w.cells[run_option(w, 0, "avoid_obstacle", c[(1, 1)])[-1]] in {(0, 0), (0, 2), (2, 0), (2, 2)}
    assert o.terminates[c[(3, 3)]] and not o.initiation[c[(3, 3)]]


def test_avoid_obstacle_without_obstacles_is_never_initiable() -> None:
    w = world(["1.", ".G"])
    o = w.options[0][w.option_index(0, "avoid_obstacle")]
    assert not o.initiation.any() and o.terminates.all()


def test_every_option_lasts_at_least_one_step() -> None:
    w = world(["1o..", "...o", "G..."])
    for o in w.options[0]:
        # termination is checked after a step, and no option is initiable where it would only "stay"
        # and stop: where initiable, a built-in option moves (or is a primitive)
        if o.kind != "primitive":
            assert (o.action[o.initiation] != STAY).all()
            assert not (o.initiation & o.terminates & (o.action == STAY)).any()


def test_labels_per_agent_shared_collision_and_swap() -> None:
    w = world(
        ["1.A", "o.2"], agents=2, options="[]", props='g1 = { agent = "r1", region = "A" }\nanyA = "A"\n'
    )
    c = w.cell_index
    a, b, o = c[(0, 2)], c[(1, 2)], c[(1, 0)]
    assert w.label_set(w.label((0, b), (a, b))) == {"g1", "anyA"}
    assert w.label_set(w.label((a, b), (b, a))) == {"anyA", "collision"}  # swap
    assert w.label_set(w.label((c[(0, 1)], b), (c[(0, 1)], c[(0, 1)]))) == {"collision"}
    assert w.label_set(w.label((o, b), (o, b))) == {"obs"}
    assert w.label(((a, o)), (a, o)) == w.label_bits({"g1", "anyA", "obs"})
    prev = np.array(list(itertools.product(range(w.n_cells), repeat=2)))
    rng = np.random.default_rng(0)
    cur = prev[rng.permutation(len(prev))]
    vec = w.labels(prev, cur)
    assert vec.tolist() == [w.label(tuple(p), tuple(q)) for p, q in zip(prev, cur, strict=True)]
    table = w.state_labels()
    assert table.shape == (w.n_joint,)
    assert all(table[w.encode(s)] == w.label(s, s) for s in map(tuple, prev))


def test_encode_decode_roundtrip() -> None:
    w = world(["1..", "..2", "3.G"], agents=3, options="[]")
    for s in range(w.n_joint):
        assert w.encode(w.decode(s)) == s
    every = np.arange(w.n_joint)
    assert (w.encode_batch(w.decode_batch(every)) == every).all()
    assert w.encode((1, 0, 0)) == 1 and w.encode((0, 1, 0)) == w.n_cells


@pytest.mark.parametrize("slip", [0.0, 0.1, 0.5, 1.0])
def test_slip_distribution_sums_to_one(slip: float) -> None:
    w = world(["1.#", "..2"], agents=2, options="[]", slip=slip)
    for cells in itertools.product(range(w.n_cells), repeat=2):
        for actions in itertools.product(range(5), repeat=2):
            dist = w.step_distribution(cells, actions)
            assert abs(sum(p for p, _ in dist) - 1.0) < 1e-12
            assert all(p > 0 for p, _ in dist)
            if slip == 0.0:
                assert dist == [(1.0, tuple(int(w.move[c, a]) for c, a in zip(cells, actions, strict=True)))]
            outcomes = {o for _, o in dist}
            for o in outcomes:  # every outcome is a neighbour (or the cell itself)
                for c, n in zip(cells, o, strict=True):
                    assert n in set(w.move[c].tolist())


def test_slip_distribution_values_and_sampling() -> None:
    w = world(["...", ".1.", "..G"], options="[]", slip=0.2)
    c = w.cell_index[(1, 1)]
    d = dict((cells[0], p) for p, cells in w.step_distribution((c,), (UP,)))
    assert d[w.cell_index[(0, 1)]] == pytest.approx(0.8 + 0.05)
    assert d[w.cell_index[(1, 0)]] == pytest.approx(0.05)
    rng = np.random.default_rng(1)
    samples = w.step_batch(np.full((20000, 1), c), np.full((20000, 1), UP), rng)[:, 0]
    freq = np.mean(samples == w.cell_index[(0, 1)])
    assert abs(freq - 0.85) < 0.02
    with pytest.raises(LtlrlError, match="rng"):
        w.step((c,), (UP,))


def test_permissible_joint_options_only_initiable() -> None:
    w = world(["1o.", "..2", "G.."], agents=2)
    cells = w.start
    joint = w.permissible_joint_options(cells, (None, None))
    for jo in joint:
        for i, o in enumerate(jo):
            assert w.options[i][o].initiation[cells[i]]
    assert len(joint) == len(w.initiable(0, cells[0])) * len(w.initiable(1, cells[1]))
    kept = w.permissible_joint_options(cells, (None, 5))
    assert {jo[1] for jo in kept} == {5}


def test_env_busy_agents_keep_options() -> None:
    w = world(["1....", ".....", "....G"])
    env = GridEnv(w, max_steps=3)
    env.reset(seed=0)
    g = w.option_index(0, "go_to(G)")
    _, _, _, truncated, info = env.step((g,))
    assert info["active"] == (g,) and not truncated
    with pytest.raises(LtlrlError, match="busy"):
        env.step((STAY,))
    env.step((None,))
    _, _, _, truncated, info = env.step((g,))
    assert truncated and info["t"] == 3
    with pytest.raises(LtlrlError, match="cannot start"):
        env.reset(options={"positions": [[2, 4]]})
        env.step((g,))
