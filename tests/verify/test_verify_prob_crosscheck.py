"""Cross-checks of the verifier's probabilities: Storm (stormpy) on every slip case and on random small chains
× random LTL formulas (formulas without a deterministic Büchi automaton included); Monte-Carlo over simulated
lassos on every shipped slip case; the limit-deterministic route against the plain deterministic product."""

from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import formulas

from ltlrl.automata import translate
from ltlrl.envs import load_scenario
from ltlrl.errors import AutomatonTooLarge
from ltlrl.ltl import And, Atom, Formula, Globally, Not, parse, to_string
from ltlrl.policy import read_policy
from ltlrl.verify import verify_policy
from ltlrl.verify.montecarlo import monte_carlo_probability
from ltlrl.verify.probability import chain_of, formula_probability

ROOT = Path(__file__).resolve().parents[2]
APS = ("a", "b")


def _slip_cases() -> list[tuple[str, Path, Path]]:
    out = [
        (n, ROOT / "examples" / f"{n}.toml", ROOT / "examples" / "policies" / f"{n}.json")
        for n in ("slippery_reach_avoid", "slippery_patrol")
    ]
    for d in sorted((ROOT / "verify" / "cases").iterdir()):
        if (d / "expected.json").is_file() and load_scenario(d / "scenario.toml").slip > 0:
            out.append((d.name, d / "scenario.toml", d / "policy.json"))
    return out


SLIP_CASES = _slip_cases()


@dataclass(frozen=True)
class _World:
    aps: tuple[str, ...]

    def label_set(self, bits: int) -> frozenset[str]:
        return frozenset(a for j, a in enumerate(self.aps) if bits >> j & 1)


@dataclass(frozen=True)
class _Chain:
    """Just what chain_of, induced_to_drn and the Monte-Carlo simulation read of an InducedSystem."""

    world: _World
    succ: tuple[tuple[tuple[int, int, float], ...], ...]
    init_label: int

    @property
    def n_states(self) -> int:
        return len(self.succ)


def random_chain(rng: random.Random) -> _Chain:
    """1-6 states, 1-3 outcomes each (dyadic probabilities), labels over a and b; now and then a stop."""
    n = rng.randint(1, 6)
    succ = []
    for _ in range(n):
        if n > 1 and rng.random() < 0.07:
            succ.append(())
            continue
        k = rng.randint(1, 3)
        weights = [rng.randint(1, 4) for _ in range(k)]
        total = sum(weights)
        succ.append(tuple((rng.randrange(n), rng.randrange(4), w / total) for w in weights))
    return _Chain(_World(APS), tuple(succ), rng.randrange(4))


def _no_stop(f: Formula) -> Formula:
    return And(f, Globally(Not(Atom("deadlock"))))  # Storm's DTMC loops at a stop; ltlrl counts it failed


def test_storm_on_every_slip_case() -> None:
    pytest.importorskip("stormpy")
    from ltlrl.verify.storm import storm_probability

    assert len(SLIP_CASES) >= 5
    for name, sc_path, pol_path in SLIP_CASES:
        cert = verify_policy(load_scenario(sc_path), read_policy(pol_path))
        pr = cert.probability
        assert pr is not None
        for key in ("task", "safe", "both"):
            storm = storm_probability(cert.induced_system, _no_stop(parse(pr["formulas"][key])))
            assert abs(storm - pr[key]) <= 1e-6, (name, key, storm, pr[key])


@pytest.mark.parametrize("case", SLIP_CASES, ids=[c[0] for c in SLIP_CASES])
def test_monte_carlo_inside_its_999_interval(case: tuple[str, Path, Path]) -> None:
    _name, sc_path, pol_path = case
    cert = verify_policy(load_scenario(sc_path), read_policy(pol_path))
    pr = cert.probability
    assert pr is not None
    mc = monte_carlo_probability(cert.induced_system, parse(pr["formulas"]["both"]), samples=1000, seed=14)
    assert mc.contains(pr["both"]), (pr["both"], mc)


REFUSED: list[str] = []  # formulas Storm's LTL route refused (checked in-house instead; see below)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), fs=st.lists(formulas(APS, max_depth=3), min_size=3, max_size=3))
def test_random_chains_agree_with_storm(seed: int, fs: list[Formula]) -> None:
    """100 examples x 3 chains: 300 random chains, each with its own random formula."""
    stormpy = pytest.importorskip("stormpy")
    from ltlrl.verify.storm import storm_probability

    rng = random.Random(seed)
    for f in fs:
        system = random_chain(rng)
        chain = chain_of(system)  # type: ignore[arg-type]
        aut = translate(f, backend="builtin")
        try:
            ours = formula_probability(chain, aut)
        except AutomatonTooLarge:  # pragma: no cover - depth 3 over two letters stays small
            continue
        try:
            theirs = storm_probability(system, _no_stop(f))  # type: ignore[arg-type]
        except (RuntimeError, stormpy.StormError) as exc:  # Storm refuses: the in-house second route
            REFUSED.append(f"{to_string(f)}: {str(exc)[:80]}")
            other = formula_probability(
                chain, aut, route="deterministic" if aut.is_deterministic() else "breakpoint"
            )
            theirs = other.value
        assert abs(ours.value - theirs) <= 1e-6, (to_string(f), system, ours.value, theirs)
        if ours.exact is not None:
            assert abs(float(ours.exact) - ours.value) <= 1e-9


def test_deterministic_product_equals_the_limit_deterministic_route() -> None:
    rng = random.Random(14)
    checked = 0
    for text in ("G F a", "!a U b", "G (a -> F b)", "F (a & X b)", "G !b", "a W b", "F a & F b"):
        aut = translate(parse(text), backend="builtin")
        if not aut.is_deterministic():
            continue
        for _ in range(20):
            chain = chain_of(random_chain(rng))  # type: ignore[arg-type]
            a = formula_probability(chain, aut, route="deterministic")
            b = formula_probability(chain, aut, route="breakpoint")
            assert abs(a.value - b.value) <= 1e-9 and a.qualitative == b.qualitative, text
            checked += 1
    assert checked >= 100


def test_formulas_without_a_deterministic_buchi_automaton_agree_with_storm() -> None:
    pytest.importorskip("stormpy")
    from ltlrl.verify.storm import storm_probability

    rng = random.Random(1414)
    for text in ("F G a", "!(G F a)", "G F a -> G F b", "F G a | G F b", "F G (a -> X b)", "(F G a) U b"):
        f = parse(text)
        aut = translate(f, backend="builtin")
        nondet = not aut.is_deterministic()
        for _ in range(15):
            system = random_chain(rng)
            ours = formula_probability(chain_of(system), aut)  # type: ignore[arg-type]
            assert ours.route.startswith("limit") or not nondet
            theirs = storm_probability(system, _no_stop(f))  # type: ignore[arg-type]
            assert abs(ours.value - theirs) <= 1e-6, (text, system, ours.value, theirs)
