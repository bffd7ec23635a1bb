"""Stateful Hypothesis tests of GridEnv: step/reset invariants on random maps and on the examples."""

from __future__ import annotations

from pathlib import Path

from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

from ltlrl.envs import GridEnv, GridWorld, load_scenario, parse_scenario
from ltlrl.errors import ScenarioError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FIXED = ["reach_avoid_3x3", "reach_avoid_5x5", "warehouse", "three_agents", "patrol_two"]


@st.composite
def random_scenario_text(draw: st.DrawFn) -> str:
    h, w = draw(st.integers(2, 5)), draw(st.integers(2, 5))
    cells = [(r, c) for r in range(h) for c in range(w)]
    chars = {cell: draw(st.sampled_from("....#o")) for cell in cells}
    n_agents = draw(st.integers(1, 3))
    special = draw(
        st.lists(st.sampled_from(cells), min_size=n_agents + 1, max_size=n_agents + 1, unique=True)
    )
    goal, starts = special[0], special[1:]
    chars[goal] = "G"
    for k, s in enumerate(starts):
        chars[s] = str(k + 1)
    rows = ["".join(chars[(r, c)] for c in range(w)) for r in range(h)]
    slip = draw(st.sampled_from([0.0, 0.0, 0.2]))
    quoted = ", ".join(f'"{r}"' for r in rows)
    text = f'task = "true"\nslip = {slip}\nmap = [{quoted}]\n'
    for k in range(n_agents):
        opts = '["go_to(G)", "avoid_obstacle"]' if draw(st.booleans()) else '["avoid_obstacle"]'
        text += f'[[agents]]\nname = "a{k}"\noptions = {opts}\n'
    text += '[propositions]\ng0 = { agent = "a0", region = "G" }\nanyg = "G"\n'
    return text


class EnvMachine(RuleBasedStateMachine):
    """Random walks of joint options, checked against an independent recomputation of everything."""

    world: GridWorld
    env: GridEnv

    def __init__(self) -> None:
        super().__init__()
        self.ready = False
        self.prev: tuple[int, ...] = ()
        self.before_active: tuple[int | None, ...] = ()
        self.info: dict[str, object] = {}

    @initialize(data=st.data())
    def setup(self, data: st.DataObject) -> None:
        if data.draw(st.booleans(), label="use example"):
            sc = load_scenario(EXAMPLES / f"{data.draw(st.sampled_from(FIXED), label='example')}.toml")
        else:
            text = data.draw(random_scenario_text(), label="scenario")
            try:
                sc = parse_scenario(text)
            except ScenarioError:  # e.g. go_to(G) unreachable, start on an obstacle: use primitives only
                text = text.replace('"go_to(G)", ', "")
                try:
                    sc = parse_scenario(text)
                except ScenarioError:
                    sc = load_scenario(EXAMPLES / "reach_avoid_3x3.toml")
        self.world = GridWorld.from_scenario(sc, use_options=data.draw(st.booleans(), label="options"))
        self.env = GridEnv(self.world, seed=data.draw(st.integers(0, 2**16), label="seed"))
        _, self.info = self.env.reset()
        self.prev = self.env.cells
        self.ready = True

    @rule(seed=st.integers(0, 2**16))
    def reset(self, seed: int) -> None:
        obs, self.info = self.env.reset(seed=seed)
        assert obs == self.world.encode(self.world.start)
        assert self.env.active == (None,) * self.world.n_agents
        self.prev = self.env.cells
        self.check_label(self.prev, self.env.cells, self.info["props"])  # type: ignore[arg-type]

    @precondition(lambda self: self.ready)
    @rule(data=st.data())
    def step(self, data: st.DataObject) -> None:
        w = self.world
        joint = self.env.permissible()
        assert joint, "there is always a permissible joint option (primitives are always initiable)"
        for jo in joint:  # only initiable options are offered to idle agents; busy ones keep theirs
            for i, o in enumerate(jo):
                if self.env.active[i] is None:
                    assert w.options[i][o].initiation[self.env.cells[i]]
                else:
                    assert o == self.env.active[i]
        choice = data.draw(st.sampled_from(joint), label="joint option")
        prev, before = self.env.cells, self.env.active
        obs, reward, terminated, _truncated, info = self.env.step(choice)
        assert (reward, terminated) == (0.0, False) and obs == w.encode(self.env.cells)
        for i, c in enumerate(self.env.cells):
            # a busy agent ran its option; it stays active exactly until termination holds on arrival
            ran = info["options"][i]
            if before[i] is not None:
                assert ran == before[i]
            term = bool(w.options[i][ran].terminates[c])
            assert (self.env.active[i] is None) == term
            # the move is one of the outcomes with positive probability
            a = int(w.options[i][ran].action[prev[i]])
            assert c in {n for _, n in w.agent_outcomes(prev[i], a)}
        self.check_label(prev, self.env.cells, info["props"])
        self.prev = prev

    def check_label(self, prev: tuple[int, ...], cur: tuple[int, ...], props: frozenset[str]) -> None:
        w = self.world
        sc = w.scenario
        assert sc is not None
        pos = [w.cells[c] for c in cur]
        ppos = [w.cells[c] for c in prev]
        expected = set()
        if any(p in sc.grid.obstacles for p in pos):
            expected.add("obs")
        n = len(pos)
        if any(
            pos[i] == pos[j] or (pos[i] == ppos[j] and pos[j] == ppos[i])
            for i in range(n)
            for j in range(i + 1, n)
        ):
            expected.add("collision")
        for p in sc.propositions:
            if p.kind == "region":
                who = range(n) if p.agent is None else [sc.agent_names.index(p.agent)]
                if any(pos[i] in sc.grid.regions[p.region] for i in who):  # type: ignore[index]
                    expected.add(p.name)
        assert props == expected, (props, expected, pos)

    @invariant()
    def agents_never_in_walls(self) -> None:
        if not self.ready:
            return
        for c in self.env.cells:
            r, col = self.world.cells[c]
            assert self.world.grid.in_bounds((r, col)) and (r, col) not in self.world.grid.walls
            assert self.world.grid.rows[r][col] != "#"


TestEnvMachine = EnvMachine.TestCase
# fewer, longer runs than the profile's default keep this file at a few seconds
TestEnvMachine.settings = settings(max_examples=60, stateful_step_count=30)
