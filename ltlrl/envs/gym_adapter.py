"""Gymnasium adapter (optional extra ``ltlrl[gym]``): one centralized agent choosing joint options.

The observation is the joint state index (``Discrete(C**n)``), the action a joint option index
(``Discrete(O_1 * ... * O_n)``, mixed radix, agent 0 least significant). One Gymnasium step runs the chosen
joint option until the first agent's option terminates (the others are interrupted), so the observation
alone is Markov. A component that is not initiable in its agent's cell is replaced by ``stay`` (reported
in ``info["invalid"]``); ``info["action_mask"]`` marks the fully initiable joint options.

The environment knows no task: the reward is ``reward_fn(label_bits)`` summed over the time steps (0 by
default), and the episode terminates when a proposition of ``terminate_on`` (default: the scenario's
forbidden ones) holds.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ltlrl.envs.scenario import Scenario
from ltlrl.envs.world import GridWorld
from ltlrl.errors import DependencyNotInstalled

__all__ = ["GYM_ID", "gym_env", "joint_option_index", "joint_option_of", "make_from_file", "register"]

#: The id under which :func:`register` makes the adapter available to ``gymnasium.make``.
GYM_ID = "ltlrl/GridWorld-v0"

_INSTALL = "the Gymnasium adapter needs gymnasium: pip install 'ltlrl[gym]'"


def joint_option_index(world: GridWorld, joint: Sequence[int]) -> int:
    """Mixed-radix index of a joint option (agent 0 least significant)."""
    s, m = 0, 1
    for i, o in enumerate(joint):
        s += int(o) * m
        m *= len(world.options[i])
    return s


def joint_option_of(world: GridWorld, index: int) -> tuple[int, ...]:
    """Inverse of :func:`joint_option_index`."""
    out = []
    index = int(index)
    for i in range(world.n_agents):
        index, o = divmod(index, len(world.options[i]))
        out.append(o)
    return tuple(out)


def _stay_or_first(world: GridWorld, agent: int, cell: int) -> int:
    names = world.option_names(agent)
    return names.index("stay") if "stay" in names else world.initiable(agent, cell)[0]


@functools.cache
def _env_class() -> type:
    try:
        import gymnasium
        from gymnasium import spaces
    except ImportError:
        raise DependencyNotInstalled(_INSTALL) from None

    class LtlrlGridEnv(gymnasium.Env):
        """Centralized Gymnasium view of a :class:`~ltlrl.envs.GridWorld` (see the module docstring)."""

        metadata = {"render_modes": ["ansi"], "render_fps": 4}  # noqa: RUF012 (gymnasium's convention)

        def __init__(self, world: GridWorld, *, max_steps: int = 200, render_mode: str | None = None,
                     reward_fn: Callable[[int], float] | None = None,
                     terminate_on: Sequence[str] | None = None) -> None:
            self.world = world
            self.max_steps = max_steps
            self.render_mode = render_mode
            self.reward_fn = reward_fn
            forb = terminate_on if terminate_on is not None else (
                world.scenario.forbidden if world.scenario is not None else ())
            self.stop_bits = world.label_bits(forb)
            self.n_joint_options = int(np.prod([len(o) for o in world.options]))
            self.observation_space = spaces.Discrete(world.n_joint)
            self.action_space = spaces.Discrete(self.n_joint_options)
            self.cells = world.start
            self.t = 0

        def _mask(self) -> np.ndarray:
            mask = np.zeros(self.n_joint_options, dtype=np.int8)
            for jo in self.world.permissible_joint_options(self.cells):
                mask[joint_option_index(self.world, jo)] = 1
            return mask

        def _info(self, bits: int, **extra: Any) -> dict[str, Any]:
            return {"label": bits, "props": sorted(self.world.label_set(bits)),
                    "positions": self.world.positions(self.cells), "action_mask": self._mask(), **extra}

        def reset(self, *, seed: int | None = None,
                  options: dict[str, Any] | None = None) -> tuple[int, dict[str, Any]]:
            super().reset(seed=seed)
            self.cells = self.world.start
            if options and "positions" in options:
                self.cells = self.world.cells_of(options["positions"])
            self.t = 0
            bits = self.world.label(self.cells, self.cells)
            return self.world.encode(self.cells), self._info(bits)

        def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
            w = self.world
            joint = list(joint_option_of(w, int(action)))
            invalid = []
            for i, c in enumerate(self.cells):
                if not w.options[i][joint[i]].initiation[c]:
                    invalid.append(w.agent_names[i])
                    joint[i] = _stay_or_first(w, i, c)
            reward, bits, steps = 0.0, 0, 0
            terminated = truncated = False
            while True:
                acts = [int(w.option_action(i)[c, o]) for i, (c, o) in enumerate(zip(self.cells, joint,
                                                                                      strict=True))]
                prev = self.cells
                self.cells = w.step(prev, acts, self.np_random)
                self.t += 1
                steps += 1
                bits = w.label(prev, self.cells)
                if self.reward_fn is not None:
                    reward += float(self.reward_fn(bits))
                terminated = bool(bits & self.stop_bits)
                truncated = self.t >= self.max_steps
                done = any(bool(w.option_terminates(i)[c, o]) for i, (c, o) in
                           enumerate(zip(self.cells, joint, strict=True)))
                if done or terminated or truncated:
                    break
            names = [w.options[i][o].name for i, o in enumerate(joint)]
            info = self._info(bits, steps=steps, invalid=invalid, options=names)
            return w.encode(self.cells), reward, terminated, truncated and not terminated, info

        def render(self) -> str | None:
            if self.render_mode != "ansi":
                return None
            from ltlrl.envs.ascii import to_ascii

            return to_ascii(self.world, [list(p) for p in self.world.positions(self.cells)])

    return LtlrlGridEnv


def gym_env(world_or_scenario: GridWorld | Scenario, *, max_steps: int = 200, render_mode: str | None = None,
            reward_fn: Callable[[int], float] | None = None, terminate_on: Sequence[str] | None = None,
            use_options: bool = True) -> Any:
    """A ``gymnasium.Env`` over the scenario (see the module docstring).

    Raises
    ------
    DependencyNotInstalled
        When gymnasium is missing (``pip install 'ltlrl[gym]'``).
    """
    world = (world_or_scenario if isinstance(world_or_scenario, GridWorld)
             else GridWorld.from_scenario(world_or_scenario, use_options=use_options))
    return _env_class()(world, max_steps=max_steps, render_mode=render_mode, reward_fn=reward_fn,
                        terminate_on=terminate_on)


def make_from_file(scenario: str | os.PathLike[str], **kwargs: Any) -> Any:
    """Entry point of :data:`GYM_ID`: ``gymnasium.make(GYM_ID, scenario="x.toml", max_steps=...)``."""
    from ltlrl.envs.scenario import load_scenario

    return gym_env(load_scenario(scenario), **kwargs)


def register() -> str:
    """Register :data:`GYM_ID` with Gymnasium (idempotent); returns the id.

    Then ``gymnasium.make("ltlrl/GridWorld-v0", scenario="examples/reach_avoid_5x5.toml")`` works.
    """
    try:
        import gymnasium
    except ImportError:
        raise DependencyNotInstalled(_INSTALL) from None
    if GYM_ID not in gymnasium.registry:
        gymnasium.register(id=GYM_ID, entry_point="ltlrl.envs.gym_adapter:make_from_file")
    return GYM_ID
