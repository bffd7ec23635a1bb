"""The integer product tables agree with the gridworld's reference step and label functions."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from ltlrl.automata import translate
from ltlrl.envs import GridWorld, load_scenario, parse_scenario
from ltlrl.errors import UnknownPropositionError
from ltlrl.plan._product import build_product_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def models():
    for name in ("single_agent_5x5", "reach_avoid_5x5", "patrol_two", "three_agents", "warehouse"):
        path = EXAMPLES / f"{name}.toml"
        if path.is_file():
            sc = load_scenario(path)
            w = GridWorld.from_scenario(sc)
            yield name, sc, build_product_model(w, translate(sc.formula), forbidden=sc.forbidden)


@pytest.mark.parametrize("name,sc,model", list(models()), ids=lambda v: v if isinstance(v, str) else "")
def test_factorised_expansion_matches_reference(name, sc, model):
    rng = np.random.default_rng(7)
    xs = np.unique(rng.integers(0, model.n_states, 300))
    src, dst = model.expand_batch(xs)
    got = sorted(zip((xs[src]).tolist(), dst.tolist(), strict=True))
    # reference: GridWorld.step + GridWorld.labels, successor table of the automaton
    w, aut = model.world, model.automaton
    forb = w.label_bits(sc.forbidden)
    acts = [w.ACTIONS.index(a) for a in w.actions]
    want = []
    for x in xs.tolist():
        s, q = divmod(x, model.n_q)
        cells = w.decode(s)
        for joint in itertools.product(acts, repeat=w.n_agents):
            nxt = w.step(cells, joint)
            bits = w.label(cells, nxt)
            if bits & forb:
                continue
            for q2 in aut.successors(q, w.label_set(bits)):
                want.append((x, w.encode(nxt) * model.n_q + q2))
    assert got == sorted(want), name


def test_joint_move_order_agent0_fastest():
    sc = load_scenario(EXAMPLES / "reach_avoid_3x3.toml")
    model = build_product_model(GridWorld.from_scenario(sc), translate(sc.formula))
    w = model.world
    s = w.encode(w.start)
    _, nxt = model.joint_next(np.array([s]))
    k = len(model.actions)
    for a in range(model.n_moves):
        joint = [int(model.actions[(a // k ** i) % k]) for i in range(w.n_agents)]
        assert nxt[0, a] == w.encode(w.step(w.start, joint))


def test_moves_between_and_initial_states():
    sc = parse_scenario('task = "F goal"\nmap = ["1.G"]\n[[agents]]\nname = "r1"\n'
                        '[propositions]\ngoal = { agent = "r1", region = "G" }\n')
    aut = translate(sc.formula)
    model = build_product_model(GridWorld.from_scenario(sc), aut)
    (x0,) = model.initial_states().tolist()
    assert divmod(x0, model.n_q)[0] == 0
    (y,) = [d for _, d in zip(*model.expand_batch(np.array([x0])), strict=True) if d // model.n_q == 1]
    assert model.moves_between(x0, y) == [(3,)]  # "right"


def test_unknown_proposition_is_reported():
    sc = parse_scenario('task = "F goal"\nmap = ["1.G"]\n[[agents]]\nname = "r1"\n'
                        '[propositions]\ngoal = { agent = "r1", region = "G" }\n')
    with pytest.raises(UnknownPropositionError, match="did you mean 'goal'"):
        build_product_model(GridWorld.from_scenario(sc), translate("F gaol"))
