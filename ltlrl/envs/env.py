"""One episode in a compiled gridworld: joint options that persist until they terminate, Gymnasium-style."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ltlrl.envs.world import GridWorld, make_rng
from ltlrl.errors import LtlrlError

__all__ = ["GridEnv"]


class GridEnv:
    """Episode state over a :class:`~ltlrl.envs.GridWorld` (the only mutable thing in ``ltlrl.envs``).

    Each :meth:`step` is one time step. Agents whose option has terminated (idle, ``active[i] is None``)
    start the option given for them, which must be initiable in their cell; busy agents keep theirs
    (pass their active option or None). Then every agent takes its option's primitive action (all at
    once, slipping with probability ``world.slip``), the label of the step is computed on the joint state
    after the move, and options whose termination holds in the new cell end.

    The environment knows no task: ``reward`` is always 0.0 and ``terminated`` False; the learner reads
    ``info["label"]``. ``truncated`` becomes True after ``max_steps`` steps.

    Examples
    --------
    >>> from ltlrl.envs import load_scenario
    >>> import ltlrl, pathlib
    >>> ex = pathlib.Path(ltlrl.__file__).resolve().parent.parent / "examples"
    >>> env = GridEnv(GridWorld.from_scenario(load_scenario(ex / "single_agent_3x3.toml")))
    >>> obs, info = env.reset(seed=0)
    >>> info["positions"], info["props"]
    (((0, 0),), frozenset())
    >>> obs, reward, terminated, truncated, info = env.step((env.world.option_index(0, "go_to(G)"),))
    >>> info["positions"], info["active"]
    (((0, 1),), (5,))
    """

    def __init__(self, world: GridWorld, *, max_steps: int | None = None,
                 seed: int | np.random.Generator | None = None) -> None:
        self.world = world
        self.max_steps = max_steps
        self.rng = make_rng(seed)
        self.cells: tuple[int, ...] = world.start
        self.active: tuple[int | None, ...] = (None,) * world.n_agents
        self.t = 0
        self._act = [world.option_action(i) for i in range(world.n_agents)]
        self._init = [world.option_initiation(i) for i in range(world.n_agents)]
        self._term = [world.option_terminates(i) for i in range(world.n_agents)]

    def reset(self, *, seed: int | np.random.Generator | None = None,
              options: dict[str, Any] | None = None) -> tuple[int, dict[str, Any]]:
        """Start an episode at the scenario's start (or ``options={"positions": [[r, c], ...]}``)."""
        if seed is not None:
            self.rng = make_rng(seed)
        cells = self.world.start
        if options and "positions" in options:
            cells = self.world.cells_of(options["positions"])
        elif options and "cells" in options:
            cells = tuple(int(c) for c in options["cells"])
        self.cells = cells
        self.active = (None,) * self.world.n_agents
        self.t = 0
        bits = self.world.label(cells, cells)
        return self.world.encode(cells), self._info(bits, (None,) * self.world.n_agents)

    def _info(self, bits: int, ran: Sequence[int | None]) -> dict[str, Any]:
        return {"cells": self.cells, "positions": self.world.positions(self.cells), "label": bits,
                "props": self.world.label_set(bits), "active": self.active, "options": tuple(ran),
                "t": self.t}

    def permissible(self) -> list[tuple[int, ...]]:
        """The joint options that :meth:`step` accepts now."""
        return self.world.permissible_joint_options(self.cells, self.active)

    def step(self, joint_option: Sequence[int | None]) -> tuple[int, float, bool, bool, dict[str, Any]]:
        """Advance one time step; returns ``(obs, reward, terminated, truncated, info)``."""
        w = self.world
        if len(joint_option) != w.n_agents:
            raise LtlrlError(f"a joint option has one entry per agent ({w.n_agents}), "
                             f"got {len(joint_option)}")
        run: list[int] = []
        actions: list[int] = []
        for i, (c, a, o) in enumerate(zip(self.cells, self.active, joint_option, strict=True)):
            if a is not None:
                if o is not None and o != a:
                    raise LtlrlError(f"agent {w.agent_names[i]!r} is busy with option "
                                     f"{w.options[i][a].name!r}; it cannot start {o!r} before it terminates")
                o = a
            elif o is None or not 0 <= o < len(w.options[i]) or not self._init[i][c, o]:
                names = [w.options[i][k].name for k in w.initiable(i, c)]
                raise LtlrlError(f"agent {w.agent_names[i]!r} in cell {list(w.cells[c])} cannot start option "
                                 f"{o!r}; initiable here: {', '.join(names)}")
            run.append(int(o))
            actions.append(int(self._act[i][c, o]))
        prev = self.cells
        self.cells = w.step(prev, actions, self.rng)
        self.active = tuple(None if self._term[i][c, o] else o for i, (c, o) in enumerate(zip(self.cells, run,
                                                                                               strict=True)))
        self.t += 1
        bits = w.label(prev, self.cells)
        truncated = self.max_steps is not None and self.t >= self.max_steps
        return w.encode(self.cells), 0.0, False, truncated, self._info(bits, run)
