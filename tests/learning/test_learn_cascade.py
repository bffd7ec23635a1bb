"""The cascade (a backward sweep over the episode) and the tie-breaking of the behaviour policy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ltlrl.automata import translate
from ltlrl.config import LearnConfig
from ltlrl.envs import GridWorld, load_scenario, parse_scenario
from ltlrl.learning import learn
from ltlrl.learning._model import compile_model
from ltlrl.learning.lcgmql import _Learner, resolved_modes
from ltlrl.policy import policy_to_json

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CORRIDOR = ('task = "F g"\nmap = ["1.....G"]\n[[agents]]\nname = "r"\n'
            '[propositions]\ng = { region = "G" }\n')


def _corridor_learner() -> tuple[_Learner, int, int, float]:
    """A learner holding the six transitions of walking right along a corridor to the goal, in order."""
    sc = parse_scenario(CORRIDOR)
    model = compile_model(GridWorld.from_scenario(sc, use_options=False), translate(sc.formula))
    cfg = LearnConfig(use_options=False)
    L = _Learner(model, cfg, np.random.default_rng(0))
    right = [model.option_name(0, o) for o in range(model.n_opts[0])].index("right")
    nq = model.n_q
    cells = [0]
    s = model.world.encode(cells)
    q = model.succ[model.aut.initial][model.letter(model.label(s, cells, s, cells))][0]
    start_row = L.row(s * nq + q)
    row = start_row
    while not model.accepting[q]:
        cells2 = [model.next_cell[0][right][cells[0]]]
        s2 = model.world.encode(cells2)
        q2 = model.succ[q][model.letter(model.label(s, cells, s2, cells2))][0]
        row2 = L.row(s2 * nq + q2)
        reward = cfg.accept_reward if model.accepting[q2] else cfg.step_cost
        L.store(row, right, reward, cfg.gamma, (row2,), L.mask(s2 * model.n_act, cells2, [-1]))
        cells, s, q, row = cells2, s2, q2, row2
    return L, start_row, right, cfg.gamma


def test_one_backward_sweep_propagates_the_reward_to_the_start() -> None:
    L, start, right, gamma = _corridor_learner()
    n = L.r_count
    assert n == 6
    L.sweep(0)
    assert L.updates == n
    # The exact discounted return of walking right: five step costs, then the acceptance reward.
    expected = sum(-0.01 * gamma**k for k in range(5)) + gamma**5 * 1.0
    assert L.Q[start, right] == pytest.approx(expected)
    assert L.Q[start, right] > 0.0


def test_one_forward_pass_does_not_propagate() -> None:
    L, start, right, _ = _corridor_learner()
    for c in range(L.r_count):  # oldest first: each update sees its successor's *old* value
        L._update(np.array([c], dtype=np.int64))
    assert L.Q[start, right] == pytest.approx(-0.01)


def test_sweep_skips_transitions_already_overwritten() -> None:
    L, start, right, _ = _corridor_learner()
    L.sweep(L.r_count - 2)  # only the last two transitions
    assert L.updates == 2
    assert L.Q[start, right] == 0.0  # untouched


def test_automatic_modes() -> None:
    assert resolved_modes(LearnConfig()) == (False, False)
    assert resolved_modes(LearnConfig(use_options=False)) == (True, True)
    assert resolved_modes(LearnConfig(use_options=False, cascade=False, tie_break="first")) == (False, False)
    assert resolved_modes(LearnConfig(cascade=True, tie_break="random")) == (True, True)
    with pytest.raises(ValueError, match="tie_break must be one of"):
        LearnConfig(tie_break="lowest")


def test_no_options_8x8_certifies_and_is_deterministic() -> None:
    sc = load_scenario(EXAMPLES / "reach_avoid_8x8.toml")
    cfg = sc.learning.replace(use_options=False)
    a = learn(sc, config=cfg, seed=0)
    b = learn(sc, config=cfg, seed=0)
    assert a.certified, a.reason
    assert policy_to_json(a.policy) == policy_to_json(b.policy)
    assert a.stats.env_steps == b.stats.env_steps and a.stats.updates == b.stats.updates
    assert a.plan_cost is not None and sum(a.plan_cost) >= 16  # the exact optimum is 16
    verify = pytest.importorskip("ltlrl.verify")
    assert verify.verify_policy(sc, a.policy).verdict == "certified"
