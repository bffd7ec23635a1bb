"""The learner at scale: optimal certified plans, the learner's check agreeing with the verifier, anytime.

Properties on random scenarios (hazard regions forbidden although the task never mentions them, collisions,
recurrence tasks, options or not, one to three robots):

* a plan that passes the learner's check is certified by the independent verifier, with the same cost;
* a learned plan never costs less than the exact optimum, the learned lower bound never exceeds it, and a
  plan reported "proven optimal" costs exactly the optimum.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ltlrl.learning.lcgmql as lcgmql
from ltlrl.envs import GridWorld, load_scenario, parse_scenario
from ltlrl.errors import LtlrlError, ScenarioError
from ltlrl.learning import learn
from ltlrl.plan import optimal_cost
from ltlrl.verify import verify_policy

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

TASKS_1 = ["F g1", "F g1 & G !obs", "F (g1 & F g2)", "G F g1 & G F g2", "!g2 U g1", "F G g1",
           "G (g1 -> X g2) & F g1", "F g1 & G !g2", "F (g1 & X g2)"]
TASKS_N = ["F g1 & F g2", "G F g1 & G F g2", "F (g1 & g2)", "F g1 & G !g2", "F (g1 & F g2) & G !obs"]
FORBIDDEN = ["", "forbidden = []", 'forbidden = ["collision"]', 'forbidden = ["hazard"]',
             'forbidden = ["hazard", "collision", "obs"]']
OPTIONS = [[], ["go_to(G1)"], ["go_to(G2)", "avoid_obstacle"]]
ACTIONS = ["", 'actions = ["up", "down", "left", "right"]']


@st.composite
def scenario_texts(draw: Any, max_agents: int = 3) -> str:
    """A small random scenario: walls, obstacles, goal regions G1/G2 and a hazard region H."""
    h, w = draw(st.integers(1, 4)), draw(st.integers(2, 4))
    n = draw(st.integers(1, max_agents))
    cells = [(r, c) for r in range(h) for c in range(w)]
    kinds = draw(st.lists(st.sampled_from(".......#o"), min_size=len(cells), max_size=len(cells)))
    rows = [["."] * w for _ in range(h)]
    for (r, c), k in zip(cells, kinds, strict=True):
        rows[r][c] = k
    free = [(r, c) for r, c in cells if rows[r][c] == "."]
    if len(free) < n + 1:
        rows = [["."] * w for _ in range(h)]
        free = cells
    if len(free) < n + 1:
        return draw(scenario_texts(max_agents=max_agents))
    starts = draw(st.permutations(free))[:n]
    region = st.lists(st.sampled_from(free), min_size=1, max_size=2, unique=True)
    g1, g2, hz = draw(region), draw(region), draw(region)
    task = draw(st.sampled_from(TASKS_1 if n == 1 else TASKS_N))
    text = (f'task = "{task}"\n{draw(st.sampled_from(FORBIDDEN))}\n'
            f"{draw(st.sampled_from(ACTIONS))}\n"
            "map = [" + ", ".join('"' + "".join(r) + '"' for r in rows) + "]\n"
            f"[regions]\nG1 = {[list(c) for c in g1]}\nG2 = {[list(c) for c in g2]}\n"
            f"H = {[list(c) for c in hz]}\n")
    for i in range(n):
        text += f'[[agents]]\nname = "r{i + 1}"\nstart = {list(starts[i])}\n'
        opts = draw(st.sampled_from(OPTIONS))
        if opts:
            text += "options = [" + ", ".join(f'"{o}"' for o in opts) + "]\n"
    owner = ', agent = "r1"' if draw(st.booleans()) else ""
    text += (f'[propositions]\ng1 = {{ region = "G1"{owner} }}\ng2 = {{ region = "G2" }}\n'
             'hazard = { region = "H" }\n')
    return text


def _parse(text: str) -> Any:
    try:
        return parse_scenario(text)
    except ScenarioError:  # e.g. an option whose region is walled off: the loader refuses it
        return None


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario_texts(), st.sampled_from(["cost", "discounted"]), st.booleans())
def test_learner_check_implies_verifier_certified(text: str, objective: str, options: bool) -> None:
    sc = _parse(text)
    if sc is None:
        return
    cfg = sc.learning.replace(objective=objective, use_options=options, max_steps=1500, patience=800,
                              check_every=100)
    res = learn(sc, config=cfg, seed=0)
    cert = verify_policy(sc, res.policy)
    if res.certified:
        assert cert.verdict == "certified", (text, cert.explain())
        assert tuple(cert.plan_cost) == res.plan_cost
    opt = optimal_cost(sc)
    if res.certified:
        assert opt is not None and sum(res.plan_cost) >= sum(opt)
    if res.lower_bound is not None:
        assert opt is None or res.lower_bound <= sum(opt)
    if res.proven_optimal:
        assert opt is not None and sum(res.plan_cost) == sum(opt)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario_texts(max_agents=2))
def test_learner_check_with_slip_implies_verifier_certified(text: str) -> None:
    # the paper's discounted objective with slip: its check must still be the verifier's judgement
    sc = _parse(text.replace("map = [", "slip = 0.1\nmap = [", 1))
    if sc is None:
        return
    cfg = sc.learning.replace(max_steps=600, check_every=100, objective="discounted")
    res = learn(sc, config=cfg, seed=1)
    assert res.objective == "discounted"
    if res.certified:
        assert verify_policy(sc, res.policy).verdict == "certified", text


HAZARD = '''
task = "F goal"
map = ["1HHG",
       "....",
       "...."]
[regions]
HZ = "H"
[[agents]]
name = "r"
[propositions]
goal = { region = "G" }
hazard = { region = "HZ" }
'''


@pytest.mark.parametrize("objective", ["cost", "discounted"])
def test_forbidden_region_the_task_never_mentions_is_avoided(objective: str) -> None:
    sc = parse_scenario(HAZARD.replace('task = "F goal"', 'task = "F goal"\nforbidden = ["hazard"]'))
    assert sc.forbidden == ("hazard",) and "hazard" not in sc.task
    res = learn(sc, config=sc.learning.replace(objective=objective), seed=0)
    assert res.certified, res.reason
    assert verify_policy(sc, res.policy).verdict == "certified"
    cells = {tuple(p) for s in res.plan_steps for p in s["positions"]}
    assert not cells & {(0, 1), (0, 2)}
    if objective == "cost":
        assert sum(res.plan_cost) == 6 and res.proven_optimal  # around the hazard: 5 moves, then stay
        # without the invariant the short way through the hazard is the optimum
        free = parse_scenario(HAZARD.replace('task = "F goal"', 'task = "F goal"\nforbidden = []'))
        assert sum(learn(free, seed=0).plan_cost) == 4


def test_collision_forbidden_by_default_although_the_task_omits_it() -> None:
    # the two robots must swap ends of a corridor with one bay; "G !collision" is not in the task, but
    # collision is forbidden by default: the plan must use the bay
    sc = parse_scenario('task = "F g1 & F g2"\nmap = ["1...2", ".#.#."]\n[[agents]]\nname = "r1"\n'
                        '[[agents]]\nname = "r2"\n[regions]\nA = [[0, 4]]\nB = [[0, 0]]\n'
                        '[propositions]\ng1 = { agent = "r1", region = "A" }\n'
                        'g2 = { agent = "r2", region = "B" }\n')
    assert "collision" in sc.forbidden and "collision" not in sc.task
    res = learn(sc, seed=0)
    assert res.certified and verify_policy(sc, res.policy).verdict == "certified"
    assert res.proven_optimal and res.plan_cost == optimal_cost(sc)


def test_check_rejects_a_plan_through_a_forbidden_region() -> None:
    from ltlrl.automata import translate
    from ltlrl.learning._model import compile_model
    from ltlrl.learning.extract import FixedChoices, greedy_plan

    sc = parse_scenario(HAZARD.replace('task = "F goal"', 'task = "F goal"\nforbidden = ["hazard"]'))
    world = GridWorld.from_scenario(sc, use_options=False)
    model = compile_model(world, translate(sc.formula))
    right = world.option_index(0, "right")
    s = world.encode(world.start)
    q = model.successors(model.aut.initial, model.label(s, list(world.start), s, list(world.start)))[0]
    chk = greedy_plan(model, FixedChoices(model, {(s, q, 0): model.joint([right])}, {}))
    assert not chk.accepted and "forbidden proposition hazard" in chk.reason


# ------------------------------------------------------------------------------------------ anytime
def _record_checks(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    seen: list[Any] = []
    real = lcgmql.greedy_plan

    def spy(*args: Any, **kwargs: Any) -> Any:
        chk = real(*args, **kwargs)
        seen.append(chk)
        return chk

    monkeypatch.setattr(lcgmql, "greedy_plan", spy)
    return seen


def _best(checks: list[Any]) -> tuple[int, int] | None:
    ok = [c.cost for c in checks if c.accepted and c.cost is not None]
    return min(ok, key=lambda c: (sum(c), c[1])) if ok else None


@pytest.mark.parametrize(("name", "objective", "steps"), [
    ("single_agent_64x64", "discounted", 5_000),   # the discounted learner loses its checked plan later
    ("warehouse", "discounted", 6_000),
    ("warehouse", "cost", None),
    ("patrol_two", "cost", None),
])
def test_run_returns_its_best_checked_plan(monkeypatch: pytest.MonkeyPatch, name: str, objective: str,
                                           steps: int | None) -> None:
    sc = load_scenario(EXAMPLES / f"{name}.toml")
    checks = _record_checks(monkeypatch)
    cfg = sc.learning.replace(objective=objective)
    if steps is not None:
        cfg = cfg.replace(max_steps=steps)
    res = learn(sc, config=cfg, seed=0)
    best = _best(checks)
    assert best is not None and res.certified
    assert res.plan_cost == best  # never a worse plan than one the run already checked
    assert res.history and (res.history[-1].prefix, res.history[-1].cycle) == best
    costs = [h.cost for h in res.history]
    assert costs == sorted(costs, reverse=True) and len(set(costs)) == len(costs)  # strict improvements
    assert all(a.env_step <= b.env_step for a, b in zip(res.history, res.history[1:], strict=False))
    assert res.plan_env_step == res.history[-1].env_step
    assert verify_policy(sc, res.policy).verdict == "certified"
    if name == "single_agent_64x64":
        # the situation the anytime rule is for: the last greedy policy is worse than the best checked one
        last = checks[-1]
        assert not last.accepted or sum(last.cost) > sum(best)


# --------------------------------------------------------------------------------------- regressions
@pytest.mark.parametrize(("path", "cost"), [
    ("bench/scenarios/four_agents.toml", 8),          # four robots, 6x6: the planner's optimum
    ("examples/single_agent_64x64.toml", 127),        # a goal 126 steps away: the gamma effect is gone
    ("bench/scenarios/two_agents_64x64.toml", 127),   # two robots crossing, beyond the planner
    ("examples/four_agents_12x12.toml", 23),          # four robots through one gap, beyond the planner
    ("examples/five_agents_8x8.toml", 15),            # five robots, 7^5 joint options
])
def test_seeded_regression_at_scale(path: str, cost: int) -> None:
    sc = load_scenario(ROOT / path)
    res = learn(sc, seed=0)
    assert res.certified and res.objective == "cost"
    assert sum(res.plan_cost) == cost and res.lower_bound == cost and res.proven_optimal
    assert res.stop_reason == "proven optimal"
    assert verify_policy(sc, res.policy).verdict == "certified"


@pytest.mark.parametrize("name", ["reach_avoid_8x8", "reach_avoid_12x12"])
def test_no_options_paper_protocol_is_optimal(name: str) -> None:
    # the paper's protocol without options (12 000 steps, 32 replays): 0/5 certified on 12x12 before
    sc = load_scenario(EXAMPLES / f"{name}.toml")
    cfg = sc.learning.replace(use_options=False, fixed_steps=12_000, batch_size=32, gamma=0.9)
    res = learn(sc, config=cfg, seed=0)
    assert res.stats.env_steps == 12_000 and res.certified and res.proven_optimal
    assert sum(res.plan_cost) == sum(optimal_cost(sc))


def test_cost_objective_needs_a_deterministic_scenario() -> None:
    sc = parse_scenario('task = "F g"\nslip = 0.1\nmap = ["1.G"]\n[[agents]]\nname = "r"\n'
                        '[propositions]\ng = { region = "G" }\n')
    with pytest.raises(LtlrlError, match="slip = 0"):
        learn(sc, config=sc.learning.replace(objective="cost"))
    with pytest.raises(LtlrlError, match="sweep"):
        learn(sc, config=sc.learning.replace(replay="sweep"))
    with pytest.raises(LtlrlError, match="tie_break 'options'"):
        learn(sc, config=sc.learning.replace(tie_break="options"))
    assert learn(sc, config=sc.learning.replace(max_steps=400), seed=0).objective == "probability"


# ------------------------------------------------------------------------------- joint options at scale
#: A random five-robot map (two one-cell gaps in the obstacle band) on which committing the robots to
#: their go_to options first led into collision dead ends found one joint commitment per episode: no plan
#: within 60 000 steps. Primitive moves first (the default) and the first-step lookahead solve it at once.
FIVE_CROWDED = '''
task = "F goal1 & F goal2 & F goal3 & F goal4 & F goal5 & G !obs & G !collision"
map = ["..o.2o5.", "......41", ".....o..", "........", ".......3", "o.ooo.oo", ".E...CD.", "A.Booo.."]
[regions]
G1 = "A"
G2 = "B"
G3 = "C"
G4 = "D"
G5 = "E"
''' + "".join(f'[[agents]]\nname = "r{i}"\noptions = ["go_to(G{i})", "avoid_obstacle"]\n'
             for i in range(1, 6)) + \
    "[propositions]\n" + "".join(f'goal{i} = {{ agent = "r{i}", region = "G{i}" }}\n' for i in range(1, 6))


def test_five_crowded_robots_are_solved_without_trying_collisions() -> None:
    sc = parse_scenario(FIVE_CROWDED)
    res = learn(sc, seed=0)
    assert res.certified and res.proven_optimal and sum(res.plan_cost) == 14
    assert res.stats.rejected == 0  # collisions are ruled out by the first-step lookahead, never tried
    assert verify_policy(sc, res.policy).verdict == "certified"


def test_learned_plan_is_said_with_the_options_that_reproduce_it() -> None:
    # learned with primitive moves first, the plan is expressed like the planner's: go_to where it fits
    sc = load_scenario(EXAMPLES / "reach_avoid_5x5.toml")
    res = learn(sc, seed=0)
    assert res.plan_cost == (12, 1) and res.proven_optimal
    r1 = [s["options"][0] for s in res.plan_steps]
    r2 = [s["options"][1] for s in res.plan_steps]
    assert r1[:6] == ["go_to(G1)"] * 6 and r2[:12] == ["go_to(G2)"] * 12
    assert verify_policy(sc, res.policy).verdict == "certified"
    decided = {ch for ch in res.policy.decisions.values()}
    assert ("go_to(G1)", "go_to(G2)") in decided
    # without options: primitive moves only, an equally good plan
    bare = learn(sc, config=sc.learning.replace(use_options=False), seed=0)
    assert bare.plan_cost == res.plan_cost and bare.proven_optimal
    assert {o for s in bare.plan_steps for o in s["options"]} <= {"up", "down", "left", "right", "stay"}
