"""The shaping API: factory, validation messages, dead states, scalar and vectorized calls agree."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ltlrl.config import SHAPINGS, LearnConfig
from ltlrl.learning.shaping import (
    NoShaping,
    PaperShaping,
    PotentialShaping,
    Shaping,
    dead_states,
    make_shaping,
    potential_from_distance,
    potential_from_levels,
    shaping_from_config,
)

LEVELS = {0: 0, 1: 1, 2: 2, 3: None}


def test_factory_builds_each_kind() -> None:
    kinds = {kind: make_shaping(kind, LEVELS, gamma=0.9, scale=50.0) for kind in SHAPINGS}
    assert isinstance(kinds["potential"], PotentialShaping)
    assert isinstance(kinds["paper"], PaperShaping)
    assert isinstance(kinds["none"], NoShaping)
    assert all(isinstance(s, Shaping) for s in kinds.values())
    pot = kinds["potential"]
    assert isinstance(pot, PotentialShaping)
    assert pot.potential == (0.0, 50.0, 100.0, 0.0) and pot.dead == {3} and pot.gamma == 0.9


def test_unknown_kind_lists_choices_with_did_you_mean() -> None:
    with pytest.raises(ValueError, match=r"unknown shaping 'papr' \(did you mean 'paper'\?\); "
                                         r"expected one of: potential, paper, none"):
        make_shaping("papr", LEVELS, gamma=0.9, scale=1.0)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"levels": {0: 0, 2: 1}}, r"states 0\.\.1 as keys, got \[0, 2\] \(missing \[1\]\)"),
    ({"levels": {}}, "levels is empty"),
    ({"levels": {0: -1}}, r"levels\[0\] must be a non-negative integer or None"),
    ({"levels": {0: 1.5}}, r"levels\[0\] must be a non-negative integer"),
    ({"gamma": 1.0}, r"gamma must be a number in \(0, 1\), got 1\.0"),
    ({"gamma": 0}, r"gamma must be a number in \(0, 1\)"),
    ({"scale": float("nan")}, "scale must be a finite number"),
])
@pytest.mark.parametrize("kind", ["potential", "paper"])
def test_bad_settings_say_what_was_given(kind: str, kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = {"levels": LEVELS, "gamma": 0.9, "scale": 1.0} | kwargs
    with pytest.raises(ValueError, match=message):
        make_shaping(kind, **args)  # type: ignore[arg-type]


def test_bad_calls_are_rejected() -> None:
    sh = make_shaping("potential", LEVELS, gamma=0.9, scale=1.0)
    with pytest.raises(ValueError, match=r"q_next = 4 is not an automaton state \(expected 0\.\.3\)"):
        sh.reward(0, 4)
    with pytest.raises(ValueError, match=r"q = -1 is not an automaton state"):
        sh.reward(-1, 0)
    with pytest.raises(ValueError, match=r"k \(the duration of the transition\) must be >= 1, got 0"):
        sh.reward(0, 1, 0)
    with pytest.raises(ValueError, match="q_next holds values outside"):
        sh.rewards([0, 1], [1, 7])
    with pytest.raises(ValueError, match="must be >= 1"):
        sh.rewards([0, 1], [1, 2], [1, 0])
    with pytest.raises(ValueError, match=r"dead state = 5 is not an automaton state"):
        PotentialShaping(potential=(0.0, 1.0), gamma=0.9, dead=frozenset({5}))
    with pytest.raises(ValueError, match=r"potential\[1\] = inf is not finite"):
        PotentialShaping(potential=(0.0, float("inf")), gamma=0.9)
    with pytest.raises(ValueError, match="distance has 2 automaton states, levels has 4"):
        make_shaping("potential", LEVELS, gamma=0.9, scale=1.0, distance={0: 1, 1: 0})


def test_dead_states_follow_the_terminal_convention() -> None:
    pot = make_shaping("potential", LEVELS, gamma=0.9, scale=10.0)
    assert pot.reward(2, 3) == pytest.approx(-20.0)  # -Phi(q): Phi(dead) = 0, whatever k
    assert pot.reward(2, 3, 5) == pytest.approx(-20.0)
    assert pot.reward(1, 2, terminal=True) == pytest.approx(-10.0)
    paper = make_shaping("paper", LEVELS, gamma=0.9, scale=10.0)
    assert paper.reward(2, 3) == 0.0  # the dead penalty is the learner's business
    assert dead_states(LEVELS) == {3}
    # the stored potential of a dead state is ignored
    sh = PotentialShaping(potential=(1.0, 7.0), gamma=0.5, dead=frozenset({1}))
    assert sh.reward(0, 1) == -1.0 and sh.phi.tolist() == [1.0, 0.0]


def test_distance_potential() -> None:
    distance = {0: 2, 1: 1, 2: 0, 3: None}
    assert potential_from_distance(distance, scale=2.0) == (-4.0, -2.0, -0.0, 0.0)
    sh = make_shaping("potential", LEVELS, gamma=0.5, scale=2.0, distance=distance)
    assert isinstance(sh, PotentialShaping)
    assert sh.reward(0, 1) == pytest.approx(0.5 * -2.0 + 4.0)
    assert sh.dead == {3}
    assert potential_from_levels(LEVELS, scale=2.0) == (0.0, 2.0, 4.0, 0.0)


def test_from_config_and_immutability() -> None:
    sh = shaping_from_config(LearnConfig(), {0: 0, 1: 1})
    assert sh == PotentialShaping(potential=(0.0, 1.0), gamma=0.95)
    assert hash(sh) == hash(PotentialShaping(potential=(0.0, 1.0), gamma=0.95))
    with pytest.raises(dataclasses.FrozenInstanceError):
        sh.gamma = 0.5  # type: ignore[misc]
    assert not sh.phi.flags.writeable
    assert shaping_from_config(LearnConfig(shaping="none"), {0: 0}) == NoShaping()


@st.composite
def cases(draw: st.DrawFn) -> tuple[dict[int, int | None], list[tuple[int, int, int, bool]], float, float]:
    n = draw(st.integers(1, 6))
    levels = {q: draw(st.one_of(st.none(), st.integers(0, 5))) for q in range(n)}
    q = st.integers(0, n - 1)
    batch = draw(st.lists(st.tuples(q, q, st.integers(1, 20), st.booleans()), min_size=0, max_size=20))
    return levels, batch, draw(st.floats(0.01, 0.99)), draw(st.floats(-100.0, 100.0))


@given(cases())
def test_vectorized_equals_scalar(case: tuple[dict[int, int | None], list[tuple[int, int, int, bool]],
                                              float, float]) -> None:
    levels, batch, gamma, scale = case
    cols = [np.array([t[i] for t in batch], dtype=np.int64) for i in range(3)]
    terminal = np.array([t[3] for t in batch], dtype=bool)
    for kind in SHAPINGS:
        sh = make_shaping(kind, levels, gamma=gamma, scale=scale)
        got = sh.rewards(*cols, terminal=terminal)
        want = [sh.reward(q, q2, k, terminal=term) for q, q2, k, term in batch]
        assert got.shape == (len(batch),) and got.dtype == np.float64
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@given(cases())
def test_potential_rewards_telescope(case: tuple[dict[int, int | None], list[tuple[int, int, int, bool]],
                                                 float, float]) -> None:
    """Along any chain q0 -k1-> q1 -k2-> ... the discounted shaping sum is gamma^T Phi(q_T) - Phi(q_0)."""
    levels, batch, gamma, scale = case
    sh = make_shaping("potential", levels, gamma=gamma, scale=scale)
    assert isinstance(sh, PotentialShaping)
    chain = [batch[0][0], *[t[1] for t in batch]] if batch else [0]
    ks = [t[2] for t in batch]
    total, elapsed = 0.0, 0
    for q, q2, k in zip(chain, chain[1:], ks, strict=False):
        total += gamma ** elapsed * sh.reward(q, q2, k)
        elapsed += k
    assert total == pytest.approx(gamma ** elapsed * sh.phi[chain[-1]] - sh.phi[chain[0]], abs=1e-9)


def test_docs_examples_run() -> None:
    """The examples in docs/shaping.md are doctests too."""
    import doctest
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "docs" / "shaping.md"
    result = doctest.testfile(str(path), module_relative=False, optionflags=doctest.ELLIPSIS)
    assert result.attempted >= 5 and result.failed == 0
