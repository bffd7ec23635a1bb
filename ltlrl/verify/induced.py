"""The transition system a policy induces on a gridworld (one lasso when deterministic, else a Markov chain).

It follows "Execution semantics of a policy" in docs/architecture.md exactly: system states
``(cells, active, m)``, the policy's decision where some agent is idle, the options' actions and
terminations, the policy's memory updates on the label of every step. Places where the policy cannot go
on (no decision, an option chosen outside its initiation set, a memory with no or an unresolved
successor) are recorded as :class:`Defect` s, not raised: they are violations of the task.
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ltlrl.envs.world import GridWorld
from ltlrl.errors import LtlrlError, PolicyError, did_you_mean
from ltlrl.policy import Policy

__all__ = [
    "DEFECT_KINDS",
    "MAX_INDUCED_STATES",
    "STUCK",
    "Defect",
    "InducedSystem",
    "build_induced",
    "build_reference",
    "check_policy_fits",
]

#: The memory value of a state the policy's memory could not follow into (stuck or ambiguous).
STUCK = -1

#: Exploration cap on the number of induced states (a clear error beyond it).
MAX_INDUCED_STATES = 5_000_000

#: ``incomplete``: no decision; ``not_initiable``: an option chosen where it cannot start;
#: ``stuck``: the memory automaton has no successor; ``ambiguous``: several and no memory entry.
DEFECT_KINDS = ("incomplete", "not_initiable", "stuck", "ambiguous")


@dataclass(frozen=True)
class Defect:
    """A place where the policy cannot continue.

    ``node`` is the induced state at which it happens. For ``stuck``/``ambiguous`` it is the state the
    failed memory update arrives in (its memory is :data:`STUCK`); ``cells_next`` and ``label`` describe
    that step, ``memory_before`` the memory state that could not move, ``successors`` its successors on
    the label. ``agents`` lists the agents concerned.
    """

    kind: str
    node: int
    agents: tuple[int, ...] = ()
    cells_next: tuple[int, ...] | None = None
    label: int = 0
    successors: tuple[int, ...] = ()
    memory_before: int = -1


@dataclass(frozen=True, eq=False)
class InducedSystem:
    """The explicit induced system, nodes numbered in breadth-first order from node 0 (the start).

    Attributes
    ----------
    cells, active, memory : per node, the agents' cell indices, running option indices (-1 = idle, before
        the decision) and the policy's memory state.
    chosen : per node, the joint option run in the step leaving it (None when the policy has no valid
        choice there).
    succ : per node, the outgoing transitions ``(node', label bits, probability)``.
    init_label : the label bits of the initial letter ``L_0 = label(s0, s0)``.
    parent : the BFS parent of each node (-1 for node 0).
    defects : every place where the policy cannot go on, in BFS order.
    """

    world: GridWorld
    cells: tuple[tuple[int, ...], ...]
    active: tuple[tuple[int, ...], ...]
    memory: tuple[int, ...]
    chosen: tuple[tuple[int, ...] | None, ...]
    succ: tuple[tuple[tuple[int, int, float], ...], ...]
    init_label: int
    parent: tuple[int, ...]
    defects: tuple[Defect, ...]
    #: The edges as CSR arrays ``(ptr, dst, bits, prob)`` in node order, when the builder made them.
    edges: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = field(default=None, repr=False)

    @property
    def n_states(self) -> int:
        """Number of reachable induced states."""
        return len(self.cells)

    @property
    def n_transitions(self) -> int:
        """Number of transitions (distinct outcomes) between reachable states."""
        return sum(len(s) for s in self.succ)

    @property
    def deterministic(self) -> bool:
        """Every state has at most one successor (true for slip = 0)."""
        return all(len(s) <= 1 for s in self.succ)

    @property
    def complete(self) -> bool:
        """No defect: the policy can always go on."""
        return not self.defects

    def depth(self, node: int) -> int:
        """Number of steps from the start to ``node`` along the BFS tree."""
        d = 0
        while self.parent[node] != -1:
            node = self.parent[node]
            d += 1
        return d


def check_policy_fits(world: GridWorld, policy: Policy, *, source: str = "policy.json") -> None:
    """Check that ``policy`` speaks about ``world``: agents, option names, cells and propositions.

    Raises
    ------
    PolicyError
        With a did-you-mean for misspelled names (bad input, not a violation).
    """
    if tuple(policy.agents) != tuple(world.agent_names):
        raise PolicyError(
            f"{source}: agents: the policy is for agents {list(policy.agents)}, the scenario has "
            f"{list(world.agent_names)}"
        )
    for i, names in enumerate(policy.options):
        known = world.option_names(i)
        for k, name in enumerate(names):
            if name not in known:
                raise PolicyError(
                    f"{source}: options[{i}][{k}]: agent {world.agent_names[i]} has no option "
                    f"{name!r} in the scenario{did_you_mean(name, known)} (its options: "
                    f"{', '.join(known)})"
                )
    for ap in policy.automaton.aps:
        if ap not in world.aps:
            raise PolicyError(
                f"{source}: automaton: proposition {ap!r} is not defined by the scenario"
                f"{did_you_mean(ap, world.aps)} (defined: {', '.join(world.aps)})"
            )
    free = world.cell_index
    for keys, what in ((policy.decisions, "decision"), (policy.memory, "memory entry")):
        for key in keys:
            for i, rc in enumerate(key[0]):
                if rc not in free:
                    raise PolicyError(
                        f"{source}: {what} at positions {[list(c) for c in key[0]]}: agent "
                        f"{world.agent_names[i]}'s cell {list(rc)} is a wall or off the "
                        f"{world.grid.height}x{world.grid.width} grid"
                    )


def build_induced(
    world: GridWorld, policy: Policy, *, max_states: int = MAX_INDUCED_STATES, method: str = "auto"
) -> InducedSystem:
    """Explore the system induced by ``policy`` on ``world`` from the start, all agents idle.

    ``method="arrays"`` explores a breadth-first level at a time with numpy (``ltlrl.verify._induced_np``),
    ``"loop"`` runs the reference loop :func:`build_reference`; ``"auto"`` takes the arrays unless the
    node keys do not fit in 62 bits. Both give the same system, node for node (a test compares them).

    Parameters
    ----------
    world : GridWorld
        The compiled scenario (``use_options=True``).
    policy : Policy
        A policy that fits ``world`` (see :func:`check_policy_fits`).
    max_states : int
        Exploration cap.
    method : {"auto", "arrays", "loop"}
        The explorer.

    Raises
    ------
    LtlrlError
        When more than ``max_states`` states are reachable.
    """
    if method not in ("auto", "arrays", "loop"):
        raise ValueError(f"method: expected 'auto', 'arrays' or 'loop', got {method!r}")
    if method != "loop":
        from ltlrl.verify._induced_np import build_induced_arrays

        arr = build_induced_arrays(world, policy, max_states=max_states)
        if arr is not None:
            return _from_arrays(world, arr)
        if method == "arrays":
            raise ValueError("method='arrays': the node keys of this system do not fit in 62 bits")
    return build_reference(world, policy, max_states=max_states)


def _from_arrays(world: GridWorld, arr: dict[str, Any]) -> InducedSystem:
    ptr, dst, bits, prob = arr["ptr"], arr["dst"], arr["bits"], arr["prob"]
    flat = list(zip(dst.tolist(), bits.tolist(), prob.tolist(), strict=True))
    bounds = ptr.tolist()
    succ = tuple(tuple(flat[a:b]) for a, b in itertools.pairwise(bounds))
    chosen_rows = arr["chosen"].tolist()
    has = arr["has_chosen"].tolist()
    chosen = tuple(tuple(c) if h else None for c, h in zip(chosen_rows, has, strict=True))
    return InducedSystem(
        world=world,
        cells=tuple(map(tuple, arr["cells"].tolist())),
        active=tuple(map(tuple, arr["active"].tolist())),
        memory=tuple(arr["memory"].tolist()),
        chosen=chosen,
        succ=succ,
        init_label=int(arr["init_label"]),
        parent=tuple(arr["parent"].tolist()),
        defects=tuple(Defect(*d) for d in arr["defects"]),
        edges=(ptr, dst, bits, prob),
    )


def build_reference(
    world: GridWorld, policy: Policy, *, max_states: int = MAX_INDUCED_STATES
) -> InducedSystem:
    """The reference explorer: a breadth-first loop over states and slip outcomes, in plain Python.

    Parameters
    ----------
    world : GridWorld
        The compiled scenario (``use_options=True``).
    policy : Policy
        A policy that fits ``world`` (see :func:`check_policy_fits`).
    max_states : int
        Exploration cap.

    Raises
    ------
    LtlrlError
        When more than ``max_states`` states are reachable.
    """
    n = world.n_agents
    opt_index = [{name: k for k, name in enumerate(world.option_names(i))} for i in range(n)]
    act_tab = [world.option_action(i).tolist() for i in range(n)]
    init_tab = [world.option_initiation(i).tolist() for i in range(n)]
    term_tab = [world.option_terminates(i).tolist() for i in range(n)]
    index = world.cell_index
    decisions: dict[tuple[tuple[int, ...], int, tuple[int, ...]], tuple[int, ...]] = {}
    for (pos, m_key, act_names), choose in policy.decisions.items():
        key_cells = tuple(index[rc] for rc in pos)
        acode = tuple(-1 if a is None else opt_index[i][a] for i, a in enumerate(act_names))
        decisions[(key_cells, m_key, acode)] = tuple(opt_index[i][o] for i, o in enumerate(choose))
    names = [world.option_names(i) for i in range(n)]
    aut = policy.automaton
    succ_table = aut.successor_rows()  # lazy: only the letters the system produces are evaluated
    letter_cache: dict[int, int] = {}

    def letter(bits: int) -> int:
        code = letter_cache.get(bits)
        if code is None:
            code = letter_cache[bits] = aut.letter_index(world.label_set(bits))
        return code

    mem_cache: dict[tuple[int, int], tuple[int, ...]] = {}

    def mem_next(
        cells: tuple[int, ...], act: tuple[int, ...], m: int, bits: int
    ) -> tuple[int | None, tuple[int, ...]]:
        succ = mem_cache.get((m, bits))
        if succ is None:
            succ = mem_cache[(m, bits)] = tuple(succ_table[m][letter(bits)])
        if len(succ) == 1:
            return succ[0], succ
        if not succ:
            return None, succ
        nxt = policy.memory_next(
            world.positions(cells),
            [None if a < 0 else names[i][a] for i, a in enumerate(act)],
            m,
            world.label_set(bits),
        )
        return nxt, succ

    move = world.move.tolist()
    slip = world.slip > 0.0
    label = world.label
    dist_cache: dict[tuple[tuple[int, ...], tuple[int, ...]], list[tuple[float, tuple[int, ...], int]]] = {}

    cells_l: list[tuple[int, ...]] = []
    active_l: list[tuple[int, ...]] = []
    memory_l: list[int] = []
    chosen_l: list[tuple[int, ...] | None] = []
    succ_l: list[tuple[tuple[int, int, float], ...]] = []
    parent_l: list[int] = []
    defects: list[Defect] = []
    ids: dict[tuple[tuple[int, ...], tuple[int, ...], int], int] = {}

    start = tuple(world.start)
    idle = (-1,) * n
    l0 = label(start, start)
    m0, succ0 = mem_next(start, idle, aut.initial, l0)

    def add(cells: tuple[int, ...], act: tuple[int, ...], m: int, par: int) -> int:
        key = (cells, act, m)
        v = ids.get(key)
        if v is None:
            v = ids[key] = len(cells_l)
            if v >= max_states:
                raise LtlrlError(
                    f"the policy induces more than {max_states} reachable states; the "
                    f"verifier explores at most that many (a smaller scenario, or slip = 0, helps)"
                )
            cells_l.append(cells)
            active_l.append(act)
            memory_l.append(m)
            parent_l.append(par)
            queue.append(v)
        return v

    queue: deque[int] = deque()
    if m0 is None:  # the memory cannot even read L_0
        add(start, idle, STUCK, -1)
        defects.append(Defect("ambiguous" if succ0 else "stuck", 0, (), start, l0, succ0, aut.initial))
    else:
        add(start, idle, m0, -1)
    while queue:
        v = queue.popleft()
        cells, act, m = cells_l[v], active_l[v], memory_l[v]
        if m == STUCK:  # arrived, but the memory could not follow: the run ends here
            chosen_l.append(None)
            succ_l.append(())
            continue
        joint: tuple[int, ...] | None
        if -1 in act:
            joint = decisions.get((cells, m, act))
            if joint is None:
                defects.append(Defect("incomplete", v, tuple(i for i in range(n) if act[i] < 0)))
                chosen_l.append(None)
                succ_l.append(())
                continue
            bad = tuple(i for i in range(n) if act[i] < 0 and not init_tab[i][cells[i]][joint[i]])
            if bad:
                defects.append(Defect("not_initiable", v, bad))
                chosen_l.append(joint)
                succ_l.append(())
                continue
        else:
            joint = act
        chosen_l.append(joint)
        actions = tuple(act_tab[i][cells[i]][joint[i]] for i in range(n))
        outcomes = dist_cache.get((cells, actions))
        if outcomes is None:  # the same cells and moves recur with other memory states and options
            if slip:
                raw = world.step_distribution(cells, actions)
            else:
                raw = [(1.0, tuple(move[cells[i]][actions[i]] for i in range(n)))]
            outcomes = []
            for p, nc_raw in raw:
                nc_t = tuple(int(c) for c in nc_raw)
                outcomes.append((p, nc_t, label(cells, nc_t)))
            if slip:  # a single lasso rarely repeats a (cells, moves) pair: keep its memory small
                dist_cache[(cells, actions)] = outcomes
        out: list[tuple[int, int, float]] = []
        for p, nc, bits in outcomes:
            nact = tuple(-1 if term_tab[i][nc[i]][joint[i]] else joint[i] for i in range(n))
            m2, succ = mem_next(nc, nact, m, bits)
            if m2 is None:
                before = len(cells_l)
                w = add(nc, nact, STUCK, v)
                if len(cells_l) > before:
                    defects.append(Defect("ambiguous" if succ else "stuck", w, (), nc, bits, succ, m))
                out.append((w, bits, p))
                continue
            out.append((add(nc, nact, m2, v), bits, p))
        succ_l.append(tuple(out))
    return InducedSystem(
        world=world,
        cells=tuple(cells_l),
        active=tuple(active_l),
        memory=tuple(memory_l),
        chosen=tuple(chosen_l),
        succ=tuple(succ_l),
        init_label=l0,
        parent=tuple(parent_l),
        defects=tuple(defects),
    )


def option_names(world: GridWorld, joint: Sequence[int] | None, active: Sequence[int]) -> list[str | None]:
    """Names of a joint option (falling back to the running options, None for idle, when no choice)."""
    src = joint if joint is not None else active
    return [None if o < 0 else world.option_names(i)[o] for i, o in enumerate(src)]
