"""LearnConfig: documented defaults, range and type validation, the scenario loader's helpers."""

from __future__ import annotations

import dataclasses

import pytest

from ltlrl.config import LearnConfig
from ltlrl.envs import parse_scenario
from ltlrl.errors import ScenarioError
from ltlrl.learning.lcgmql import effective_alpha


def test_every_field_is_documented() -> None:
    doc = LearnConfig.__doc__ or ""
    for f in dataclasses.fields(LearnConfig):
        assert f"    {f.name} :" in doc, f.name


@pytest.mark.parametrize(("changes", "needle"), [
    ({"gamma": 1.0}, "gamma"), ({"alpha": 0.0}, "alpha"), ({"batch_size": 0}, "batch_size"),
    ({"update_every": 0}, "update_every"), ({"shaping": "potentail"}, "shaping"),
    ({"use_options": "no"}, "use_options must be bool"), ({"max_steps": 2.5}, "max_steps must be int"),
    ({"fixed_steps": 0}, "fixed_steps"), ({"optimal_budget": -1}, "optimal_budget"),
    ({"objective": "costs"}, "objective must be one of auto, cost, probability, discounted"),
    ({"heuristic": "manhattan"}, "heuristic must be one of distance, automaton, none"),
    ({"replay": "prioritised"}, "replay must be one of auto, sweep, uniform, none"),
    ({"patience": 0}, "patience must be a positive integer"), ({"episode_length": 0}, "episode_length"),
    ({"epsilon": 1.5}, "epsilon must be in"), ({"tie_break": "options?"}, "tie_break must be one of"),
])
def test_bad_values_rejected(changes: dict[str, object], needle: str) -> None:
    with pytest.raises(ValueError, match=needle):
        LearnConfig(**changes)  # type: ignore[arg-type]


def test_alpha_auto() -> None:
    assert effective_alpha(LearnConfig(), 0.0) == 1.0
    assert effective_alpha(LearnConfig(), 0.2) == 0.5
    assert effective_alpha(LearnConfig(alpha=0.3), 0.0) == 0.3


def test_scenario_learning_table() -> None:
    text = 'task = "F g"\nmap = ["1.G"]\n[[agents]]\nname = "r"\n[propositions]\ng = { region = "G" }\n'
    sc = parse_scenario(text + "[learning]\nalpha = 1\nmove_cost = 0\nupdate_every = 2\n")
    assert sc.learning.alpha == 1.0 and sc.learning.move_cost == 0.0 and sc.learning.update_every == 2
    with pytest.raises(ScenarioError, match="update_every"):
        parse_scenario(text + "[learning]\nupdate_every = 0\n")
    with pytest.raises(ScenarioError, match="did you mean"):
        parse_scenario(text + "[learning]\nmove_cots = 0.1\n")
