"""Gymnasium and PettingZoo adapters pass their libraries' checkers (skipped without the extras)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from ltlrl.envs import GridWorld, load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("name", ["reach_avoid_5x5", "single_agent_3x3"])
def test_gymnasium_env_checker(name: str) -> None:
    pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    from ltlrl.envs.gym_adapter import gym_env

    env = gym_env(load_scenario(EXAMPLES / f"{name}.toml"), max_steps=50, render_mode="ansi")
    with warnings.catch_warnings():  # only about environments made without gymnasium.make
        warnings.filterwarnings("ignore", message=".*not having a spec.*")
        check_env(env, skip_render_check=False)
    assert isinstance(env.render(), str)


def test_gymnasium_semantics() -> None:
    pytest.importorskip("gymnasium")
    from ltlrl.envs.gym_adapter import gym_env, joint_option_index, joint_option_of

    w = GridWorld.from_scenario(load_scenario(EXAMPLES / "single_agent_5x5.toml"))
    env = gym_env(w, max_steps=100)
    obs, info = env.reset(seed=3)
    assert obs == w.encode(w.start) and info["action_mask"].sum() == len(w.initiable(0, w.start[0]))
    g = w.option_index(0, "go_to(G)")
    a = joint_option_index(w, (g,))
    assert joint_option_of(w, a) == (g,)
    obs, reward, terminated, truncated, info = env.step(a)
    assert info["steps"] == 8 and "goal" in info["props"]  # the whole option ran: 8 steps to the goal
    assert (reward, terminated, truncated) == (0.0, False, False)
    # a non-initiable choice (go_to inside the goal) becomes "stay"
    _, _, _, _, info = env.step(a)
    assert info["invalid"] == ["r1"] and info["options"] == ["stay"]
    # terminates when a forbidden proposition holds
    env.reset(options={"positions": [[1, 0]]})
    _, _, terminated, _, info = env.step(joint_option_index(w, (w.option_index(0, "down"),)))
    assert terminated and "obs" in info["props"]


def test_pettingzoo_parallel_api() -> None:
    pytest.importorskip("pettingzoo")
    from pettingzoo.test import parallel_api_test

    from ltlrl.envs.pettingzoo_adapter import parallel_env

    for name in ("reach_avoid_5x5", "three_agents"):
        env = parallel_env(load_scenario(EXAMPLES / f"{name}.toml"), max_steps=40)
        parallel_api_test(env, num_cycles=200)


def test_pettingzoo_semantics() -> None:
    pytest.importorskip("pettingzoo")
    from ltlrl.envs.pettingzoo_adapter import parallel_env

    w = GridWorld.from_scenario(load_scenario(EXAMPLES / "reach_avoid_8x8.toml"))
    env = parallel_env(w, max_steps=100)
    obs, infos = env.reset(seed=0)
    assert set(obs) == {"r1", "r2"} and obs["r1"] == w.encode(w.start)
    g1, g2 = w.option_index(0, "go_to(G1)"), w.option_index(1, "go_to(G2)")
    _, rewards, terms, truncs, infos = env.step({"r1": g1, "r2": g2})
    assert infos["r1"]["active"] == g1 and infos["r2"]["active"] == g2
    assert infos["r1"]["action_mask"].tolist() == [int(k == g1) for k in range(len(w.options[0]))]
    # busy agents ignore their actions
    _, _, _, _, infos = env.step({"r1": 0, "r2": 0})
    assert infos["r1"]["active"] == g1
    assert not any(terms.values()) and not any(truncs.values()) and set(rewards.values()) == {0.0}


def test_adapters_seeded_with_slip_are_reproducible() -> None:
    pytest.importorskip("gymnasium")
    import dataclasses

    from ltlrl.envs.gym_adapter import gym_env

    sc = dataclasses.replace(load_scenario(EXAMPLES / "reach_avoid_5x5.toml"), slip=0.3)
    runs = []
    for _ in range(2):
        env = gym_env(sc, max_steps=30)
        _, info = env.reset(seed=11)
        rng = np.random.default_rng(5)
        trace = []
        for _ in range(10):
            a = int(rng.choice(np.flatnonzero(info["action_mask"])))
            obs, _, term, trunc, info = env.step(a)
            trace.append(obs)
            if term or trunc:
                break
        runs.append(trace)
    assert runs[0] == runs[1]


def test_gymnasium_make_after_register() -> None:
    gymnasium = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    from ltlrl.envs.gym_adapter import register

    env_id = register()
    assert register() == env_id  # idempotent
    env = gymnasium.make(env_id, scenario=str(EXAMPLES / "patrol.toml"), max_steps=30)
    check_env(env.unwrapped)
    obs, _ = env.reset(seed=0)
    assert obs == env.unwrapped.world.encode(env.unwrapped.world.start)
