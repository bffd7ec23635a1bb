"""The numpy explorer builds exactly the reference loop's induced system: node for node, edge for edge
(same probabilities, bit for bit), the same defects in the same order, the same refusal over the cap."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

from ltlrl.automata import translate
from ltlrl.envs import GridWorld, parse_scenario
from ltlrl.envs.scenario import load_scenario
from ltlrl.errors import LtlrlError, ScenarioError
from ltlrl.policy import Policy, read_policy
from ltlrl.verify.induced import InducedSystem, build_induced, build_reference
from ltlrl.verify.probability import chain_of

ROOT = Path(__file__).resolve().parents[2]
CASES = sorted(p for p in (ROOT / "verify" / "cases").iterdir() if (p / "policy.json").is_file())
EXAMPLES = sorted((ROOT / "examples" / "policies").glob("slippery_*.json"))
FIELDS = ("cells", "active", "memory", "chosen", "succ", "init_label", "parent", "defects")


def assert_same(world: GridWorld, policy: Policy) -> InducedSystem:
    a = build_induced(world, policy, method="arrays")
    b = build_reference(world, policy)
    for f in FIELDS:
        assert getattr(a, f) == getattr(b, f), f
    assert a.edges is not None
    ptr, dst, _bits, _prob = a.edges
    assert ptr[-1] == len(dst) == a.n_transitions
    ca, cb = chain_of(a), chain_of(b)  # from the arrays, from the edge lists
    for f in ("ptr", "dst", "bits", "prob"):
        assert (
            np.array_equal(getattr(ca, f), getattr(cb, f)) and getattr(ca, f).dtype == getattr(cb, f).dtype
        ), f
    if b.n_states > 1:  # the same refusal just under the size
        for build in (build_reference, lambda w, p, **k: build_induced(w, p, method="arrays", **k)):
            with pytest.raises(LtlrlError, match="more than"):
                build(world, policy, max_states=b.n_states - 1)
    return a


@pytest.mark.parametrize("case", CASES, ids=lambda p: p.name)
def test_suite_cases(case: Path) -> None:
    sc = load_scenario(case / "scenario.toml")
    assert_same(GridWorld.from_scenario(sc), read_policy(case / "policy.json"))


@pytest.mark.parametrize("policy", EXAMPLES, ids=lambda p: p.stem)
def test_shipped_slippery_examples(policy: Path) -> None:
    sc = load_scenario(ROOT / "examples" / f"{policy.stem}.toml")
    system = assert_same(GridWorld.from_scenario(sc), read_policy(policy))
    assert not system.deterministic


TASKS = ("F goal & G !obs", "G F goal", "F G goal", "!obs U goal", "G !collision", "F goal -> G F goal")


def _pick(rng: np.random.Generator, names: tuple[str, ...], initiable: tuple[int, ...]) -> str:
    """Mostly an option that can start here; sometimes any (a ``not_initiable`` defect)."""
    if rng.random() < 0.03 or not initiable:
        return str(rng.choice(names))
    return names[int(rng.choice(initiable))]


@st.composite
def scenario_and_policy(draw: st.DrawFn) -> tuple[GridWorld, Policy]:
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n_agents = draw(st.integers(1, 2))
    h, w = draw(st.sampled_from([(1, 3), (2, 2), (2, 3)]))
    cells = [str(rng.choice(list("..oA"))) for _ in range(h * w)]
    free = rng.permutation(h * w)
    cells[int(free[0])] = "A"
    for i in range(n_agents):
        cells[int(free[i + 1])] = str(i + 1)
    rows = ["".join(cells[r * w : (r + 1) * w]) for r in range(h)]
    opts = draw(st.sampled_from([[], ["go_to(A)"], ["go_to(A)", "avoid_obstacle"]]))
    agents = "".join(
        f'[[agents]]\nname = "r{i + 1}"\noptions = {opts!r}\n'.replace("'", '"') for i in range(n_agents)
    )
    text = (
        f'task = "{draw(st.sampled_from(TASKS))}"\nslip = {draw(st.sampled_from([0.0, 0.1, 0.5, 1.0]))}\n'
        f"forbidden = []\nmap = {rows!r}\n".replace("'", '"')
        + agents
        + '[propositions]\ngoal = { agent = "r1", region = "A" }\n'
    )
    try:
        sc = parse_scenario(text)
    except ScenarioError:  # e.g. the region cut off by obstacles
        assume(False)
        raise
    world = GridWorld.from_scenario(sc)
    aut = translate(sc.formula, backend="builtin")
    names = [world.option_names(i) for i in range(n_agents)]
    pos = world.cells
    gap = draw(st.sampled_from([0.0, 0.0, 0.02, 0.2]))
    decisions = {}
    for cs in itertools.product(range(world.n_cells), repeat=n_agents):
        for m in range(aut.n_states):
            for act in itertools.product(*[(None, *nm) for nm in names]):
                if None not in act or rng.random() < gap:
                    continue
                choose = tuple(
                    a if a is not None else _pick(rng, names[i], world.initiable(i, cs[i]))
                    for i, a in enumerate(act)
                )
                decisions[(tuple(pos[c] for c in cs), m, act)] = choose
    memory = {}
    letters = [frozenset(s) for k in range(len(aut.aps) + 1) for s in itertools.combinations(aut.aps, k)]
    for m in range(aut.n_states):
        for lab in letters:
            succ = aut.successors(m, aut.letter_index(lab))
            if len(succ) < 2:
                continue
            for cs in itertools.product(range(world.n_cells), repeat=n_agents):
                for act in itertools.product(*[(None, *nm) for nm in names]):
                    if rng.random() >= gap:
                        memory[(tuple(pos[c] for c in cs), act, m, lab)] = int(rng.choice(succ))
    policy = Policy(sc.sha256, sc.task, sc.agent_names, tuple(names), aut, decisions, memory)
    return world, policy


@settings(max_examples=80, deadline=None, derandomize=True)
@given(scenario_and_policy())
def test_random_small_policies(case: tuple[GridWorld, Policy]) -> None:
    system = assert_same(*case)
    event(f"defects: {sorted({d.kind for d in system.defects})}")
    event(f"states: {'1' if system.n_states == 1 else '2-50' if system.n_states <= 50 else '> 50'}")
