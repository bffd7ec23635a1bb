"""Determinism, --no-options, every shaping mode, slip, nondeterministic automata, the rejection rule."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ltlrl.automata import translate
from ltlrl.config import SHAPINGS
from ltlrl.envs import GridWorld, load_scenario, parse_scenario
from ltlrl.learning import learn
from ltlrl.learning._model import compile_model
from ltlrl.learning.lcgmql import _Learner
from ltlrl.policy import policy_to_json, write_policy

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _verify(scenario, policy, **kw):  # type: ignore[no-untyped-def]
    verify = pytest.importorskip("ltlrl.verify")
    return verify.verify_policy(scenario, policy, **kw)


def test_same_seed_same_policy_bytes(tmp_path: Path) -> None:
    sc = load_scenario(EXAMPLES / "reach_avoid_5x5.toml")
    a = learn(sc, seed=11)
    b = learn(sc, seed=11)
    write_policy(tmp_path / "a.json", a.policy)
    write_policy(tmp_path / "b.json", b.policy)
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    assert a.stats.env_steps == b.stats.env_steps
    assert np.array_equal(a.curve.episode_return, b.curve.episode_return)


def test_generator_seed_accepted() -> None:
    sc = load_scenario(EXAMPLES / "reach_avoid_3x3.toml")
    res = learn(sc, seed=np.random.default_rng(5))
    assert res.certified and res.seed is None


def test_no_options_uses_primitives_only() -> None:
    sc = load_scenario(EXAMPLES / "reach_avoid_3x3.toml")
    res = learn(sc, config=sc.learning.replace(use_options=False), seed=0)
    assert res.certified, res.reason
    primitives = {"up", "down", "left", "right", "stay"}
    for opts in res.policy.options:
        assert set(opts) <= primitives
    assert all(set(ch) <= primitives for ch in res.policy.decisions.values())
    assert _verify(sc, res.policy).verdict == "certified"


def test_intra_option_learning_runs() -> None:
    # intra-option learning belongs to the discounted objective (the cost objective has no use for it)
    sc = load_scenario(EXAMPLES / "reach_avoid_3x3.toml")
    disc = sc.learning.replace(objective="discounted")
    plain = learn(sc, config=disc.replace(fixed_steps=600), seed=0)
    intra = learn(sc, config=disc.replace(fixed_steps=600, intra_option=True), seed=0)
    assert intra.certified, intra.reason
    assert intra.stats.product_states >= 1 and intra.stats.env_steps == plain.stats.env_steps == 600
    assert intra.curve.episode_return.tolist() != plain.curve.episode_return.tolist()  # it changes learning


@pytest.mark.parametrize("shaping", SHAPINGS)
def test_each_shaping_mode_learns(shaping: str) -> None:
    sc = load_scenario(EXAMPLES / "reach_avoid_3x3.toml")
    res = learn(sc, config=sc.learning.replace(shaping=shaping), seed=2)
    assert res.config.shaping == shaping
    assert res.certified, res.reason
    assert _verify(sc, res.policy).verdict == "certified"


PATROL_FG = '''
task = "F G g & G !obs"
map = ["1.o", "...", "o.G"]
[[agents]]
name = "r"
options = ["go_to(G)"]
[propositions]
g = { region = "G" }
'''


def test_nondeterministic_automaton_choice_is_recorded() -> None:
    sc = parse_scenario(PATROL_FG)
    aut = translate(sc.formula)
    assert not aut.is_deterministic()
    res = learn(sc, seed=0)
    assert res.certified, res.reason
    assert res.policy.memory  # the automaton's choices are part of the policy
    data = policy_to_json(res.policy)
    assert data["memory"] and all(set(e) == {"positions", "active", "automaton", "label", "next"}
                                  for e in data["memory"])
    assert _verify(sc, res.policy).verdict == "certified"


SLIPPY = '''
task = "G !obs"
slip = 0.1
map = ["...", "...", "..."]
[[agents]]
name = "r"
start = [1, 1]
'''

SLIPPY_LIVE = '''
task = "G F a & G F b"
slip = 0.1
map = ["A..", "...", "..B"]
[[agents]]
name = "r"
start = [1, 1]
options = ["go_to(A)", "go_to(B)"]
[propositions]
a = { region = "A" }
b = { region = "B" }
'''


def test_slip_explores_every_outcome() -> None:
    sc = parse_scenario(SLIPPY)
    res = learn(sc, seed=0)
    assert res.certified, res.reason
    assert res.plan_cost is None  # not a single lasso
    # a decision for every reachable state: slips reach every cell
    every_cell = {((r, c),) for r in range(3) for c in range(3)}
    assert {cells for cells, _m, _a in res.policy.decisions} == every_cell
    assert _verify(sc, res.policy).verdict == "certified"


def test_slip_check_uses_every_run_semantics() -> None:
    # With slips an agent may bounce forever away from A and B (a run of probability 0): the learner's
    # check, like the verifier, requires *every* run to satisfy the task, so it cannot certify this one.
    sc = parse_scenario(SLIPPY_LIVE)
    res = learn(sc, config=sc.learning.replace(max_steps=3000, objective="discounted"), seed=0)
    assert not res.certified and "loop forever" in res.reason
    assert _verify(sc, res.policy, notion="surely").verdict != "certified"


TRAP = '''
task = "F g & G !obs"
map = ["o", "1", ".", "G"]
[[agents]]
name = "r"
[propositions]
g = { region = "G" }
'''


def test_rejected_option_never_chosen_by_greedy_policy() -> None:
    # "up" (the lowest joint-option index, so the greedy tie-break's favourite) walks onto the obstacle.
    sc = parse_scenario(TRAP)
    res = learn(sc, config=sc.learning.replace(objective="discounted"), seed=0)
    assert res.stats.rejected > 0
    assert res.certified, res.reason
    start = sc.agents[0].start
    chosen = [ch for (cells, _m, _act), ch in res.policy.decisions.items() if cells == (start,)]
    assert chosen and all(ch != ("up",) for ch in chosen)


def test_cost_objective_never_tries_a_move_its_bound_forbids() -> None:
    # The cost objective's optimistic start already knows "up" enters a forbidden obstacle (its bound is
    # infinite there), so it is neither tried nor chosen; the plan is the optimal one, with a proof.
    sc = parse_scenario(TRAP)
    res = learn(sc, seed=0)
    assert res.objective == "cost" and res.stats.rejected == 0
    assert res.certified and res.plan_cost == (2, 1) and res.proven_optimal
    start = sc.agents[0].start
    chosen = [ch for (cells, _m, _act), ch in res.policy.decisions.items() if cells == (start,)]
    assert chosen == [("down",)]


def test_learned_mask_overrides_q_values() -> None:
    sc = parse_scenario(TRAP)
    world = GridWorld.from_scenario(sc)
    model = compile_model(world, translate(sc.formula))
    lrn = _Learner(model, sc.learning, np.random.default_rng(0))
    cells = list(world.start)
    s = world.encode(cells)
    row = lrn.row(s * model.n_q + 0)
    up = model.joint([0])
    lrn.Q[row, :] = 0.0
    lrn.Q[row, up] = 100.0
    assert lrn.greedy_option(s, 0, cells, [-1]) == up
    lrn.reject(row, up)
    lrn.guard = True  # as with slip, where a stored (x, jo) may later be rejected by another outcome
    for _ in range(50):  # replayed updates never raise a rejected entry again
        lrn.store(row, up, 5.0, 0.0, (row,), 0)
        lrn.replay(8)
    assert lrn.greedy_option(s, 0, cells, [-1]) != up
    assert lrn.Q[row, up] == -np.inf


def test_dead_start_terminates_uncertified() -> None:
    # The task demands "a" at every other step, but region A is two steps away: every first move is
    # rejected, so the start is a dead end. Learning must stop (not spin) and report why.
    sc = parse_scenario('task = "!a & G (!a -> X a) & G (a -> X !a)"\nmap = ["1.A"]\n[[agents]]\n'
                        'name = "r"\n[propositions]\na = { region = "A" }\n')
    res = learn(sc, config=sc.learning.replace(max_steps=5000), seed=0)
    assert not res.certified and res.reason
    assert res.stats.env_steps <= 5  # one rejected try per primitive, then it gives up
