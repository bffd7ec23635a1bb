"""PettingZoo ``ParallelEnv`` adapter (optional extra ``ltlrl[gym]``): one policy per agent, dicts per agent.

Each parallel step is one time step with the options semantics of :class:`~ltlrl.envs.GridEnv`: an idle
agent starts the option it is given (``stay`` instead when that option is not initiable in its cell,
flagged in its info), a busy agent keeps its option and its action is ignored. Every agent observes the
joint state index (``Discrete(C**n)``); its action space is ``Discrete(O_i)``; ``infos[agent]`` holds
``action_mask`` (initiable options, or only the active one when busy), ``active`` and the step's label.
Rewards are ``reward_fn(label_bits)`` (0 by default), shared by all agents; the episode terminates for
everyone when a proposition of ``terminate_on`` (default: the scenario's forbidden ones) holds.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ltlrl.envs.scenario import Scenario
from ltlrl.envs.world import GridWorld, make_rng
from ltlrl.errors import DependencyNotInstalled

__all__ = ["parallel_env"]

_INSTALL = "the PettingZoo adapter needs pettingzoo: pip install 'ltlrl[gym]'"


@functools.cache
def _env_class() -> type:
    try:
        from gymnasium import spaces
        from pettingzoo import ParallelEnv
    except ImportError:
        raise DependencyNotInstalled(_INSTALL) from None

    class LtlrlParallelEnv(ParallelEnv):
        """Parallel multi-agent view of a :class:`~ltlrl.envs.GridWorld` (see the module docstring)."""

        metadata = {"render_modes": ["ansi"], "render_fps": 4, "name": "ltlrl_grid_v0",  # noqa: RUF012
                    "is_parallelizable": True}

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
            self.possible_agents = list(world.agent_names)
            self.agents: list[str] = []
            self._obs_spaces = {a: spaces.Discrete(world.n_joint) for a in self.possible_agents}
            self._act_spaces = {a: spaces.Discrete(len(world.options[i]))
                                for i, a in enumerate(self.possible_agents)}
            self.cells = world.start
            self.active: list[int | None] = [None] * world.n_agents
            self.t = 0
            self.rng = make_rng(None)

        def observation_space(self, agent: str) -> Any:
            return self._obs_spaces[agent]

        def action_space(self, agent: str) -> Any:
            return self._act_spaces[agent]

        def _infos(self, bits: int, invalid: Sequence[bool] | None = None) -> dict[str, dict[str, Any]]:
            w = self.world
            out = {}
            for i, a in enumerate(self.possible_agents):
                mask = np.zeros(len(w.options[i]), dtype=np.int8)
                if self.active[i] is None:
                    mask[list(w.initiable(i, self.cells[i]))] = 1
                else:
                    mask[self.active[i]] = 1
                out[a] = {"action_mask": mask, "active": self.active[i], "label": bits,
                          "props": sorted(w.label_set(bits)), "position": w.cells[self.cells[i]],
                          "invalid": bool(invalid[i]) if invalid is not None else False}
            return out

        def reset(self, seed: int | None = None,
                  options: dict[str, Any] | None = None) -> tuple[dict[str, int], dict[str, dict[str, Any]]]:
            if seed is not None:
                self.rng = make_rng(seed)
            self.agents = list(self.possible_agents)
            self.cells = self.world.start
            if options and "positions" in options:
                self.cells = self.world.cells_of(options["positions"])
            self.active = [None] * self.world.n_agents
            self.t = 0
            obs = self.world.encode(self.cells)
            return {a: obs for a in self.agents}, self._infos(self.world.label(self.cells, self.cells))

        def step(self, actions: dict[str, int]) -> tuple[dict[str, int], dict[str, float], dict[str, bool],
                                                         dict[str, bool], dict[str, dict[str, Any]]]:
            w = self.world
            run: list[int] = []
            invalid: list[bool] = []
            for i, a in enumerate(self.possible_agents):
                c = self.cells[i]
                busy = self.active[i]
                if busy is not None:
                    run.append(busy)
                    invalid.append(False)
                    continue
                o = int(actions.get(a, -1))
                ok = 0 <= o < len(w.options[i]) and bool(w.options[i][o].initiation[c])
                if not ok:
                    names = w.option_names(i)
                    o = names.index("stay") if "stay" in names else w.initiable(i, c)[0]
                run.append(o)
                invalid.append(not ok)
            acts = [int(w.option_action(i)[c, o])
                    for i, (c, o) in enumerate(zip(self.cells, run, strict=True))]
            prev = self.cells
            self.cells = w.step(prev, acts, self.rng)
            self.active = [None if w.option_terminates(i)[c, o] else o
                           for i, (c, o) in enumerate(zip(self.cells, run, strict=True))]
            self.t += 1
            bits = w.label(prev, self.cells)
            reward = float(self.reward_fn(bits)) if self.reward_fn is not None else 0.0
            terminated = bool(bits & self.stop_bits)
            truncated = self.t >= self.max_steps and not terminated
            obs = w.encode(self.cells)
            agents = self.agents
            infos = self._infos(bits, invalid)
            result = ({a: obs for a in agents}, {a: reward for a in agents}, {a: terminated for a in agents},
                      {a: truncated for a in agents}, {a: infos[a] for a in agents})
            if terminated or truncated:
                self.agents = []
            return result

        def render(self) -> str | None:
            if self.render_mode != "ansi":
                return None
            from ltlrl.envs.ascii import to_ascii

            return to_ascii(self.world, [list(p) for p in self.world.positions(self.cells)])

        def state(self) -> np.ndarray:
            return np.asarray(self.cells, dtype=np.int64)

        def close(self) -> None:
            return None

    return LtlrlParallelEnv


def parallel_env(world_or_scenario: GridWorld | Scenario, *, max_steps: int = 200,
                 render_mode: str | None = None, reward_fn: Callable[[int], float] | None = None,
                 terminate_on: Sequence[str] | None = None, use_options: bool = True) -> Any:
    """A ``pettingzoo.ParallelEnv`` over the scenario (see the module docstring).

    Raises
    ------
    DependencyNotInstalled
        When pettingzoo is missing (``pip install 'ltlrl[gym]'``).
    """
    world = (world_or_scenario if isinstance(world_or_scenario, GridWorld)
             else GridWorld.from_scenario(world_or_scenario, use_options=use_options))
    return _env_class()(world, max_steps=max_steps, render_mode=render_mode, reward_fn=reward_fn,
                        terminate_on=terminate_on)
