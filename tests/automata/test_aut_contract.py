"""One contract, run against every translation backend (Spot's cases skip when it is not installed)."""

from __future__ import annotations

import itertools
import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import lasso_words
from test_aut_buchi import eval_guard

from ltlrl.automata import (
    BACKENDS,
    BuchiAutomaton,
    UnknownBackendError,
    available_backends,
    progress_levels,
    translate,
)
from ltlrl.errors import BackendUnavailable, FormulaSyntaxError, LtlrlError
from ltlrl.ltl import atoms, evaluate, parse

FORMULAS = [
    "true", "false", "a", "!a", "X a", "F a", "G a", "G F a", "F G a", "a U b", "a R b", "a W b", "a M b",
    "G (a -> F b)", "F a & F b", "G !a | F b", "(a U b) U c", "X X a | G b", "F pick & F drop & G !obs",
    "G F a & G F b", "a xor X a", "a <-> F b",
]

BACKEND_PARAMS = [
    pytest.param(b, marks=pytest.mark.skipif(b not in available_backends(), reason=f"{b} not installed"))
    for b in BACKENDS
]


def small_lassos(aps: tuple[str, ...]) -> list[tuple[list[frozenset[str]], list[frozenset[str]]]]:
    """Every lasso with prefix length <= 1 and cycle length <= 2 over ``aps``."""
    letters = [frozenset(c) for r in range(len(aps) + 1) for c in itertools.combinations(aps, r)]
    out = []
    for plen in (0, 1):
        for clen in (1, 2):
            for pre in itertools.product(letters, repeat=plen):
                for cyc in itertools.product(letters, repeat=clen):
                    out.append((list(pre), list(cyc)))
    return out


@pytest.mark.parametrize("backend", BACKEND_PARAMS)
@pytest.mark.parametrize("text", FORMULAS)
def test_accepts_agrees_with_the_semantics(backend: str, text: str) -> None:
    f = parse(text)
    aut = translate(f, backend=backend)
    assert aut.aps == tuple(sorted(atoms(f)))
    words = small_lassos(aut.aps) if len(aut.aps) <= 2 else small_lassos(aut.aps)[:200]
    for prefix, cycle in words:
        assert aut.accepts(prefix, cycle) == evaluate(f, prefix, cycle), (text, prefix, cycle)


@pytest.mark.parametrize("backend", BACKEND_PARAMS)
@settings(max_examples=50)
@given(word=lasso_words(("a", "b", "c")), text=st.sampled_from(FORMULAS))
def test_accepts_agrees_on_random_words(backend: str, word: tuple[list[frozenset[str]],
                                                                 list[frozenset[str]]], text: str) -> None:
    prefix, cycle = word
    aut = translate(text, backend=backend)
    assert aut.accepts(prefix, cycle) == evaluate(parse(text), prefix, cycle)


@pytest.mark.parametrize("backend", BACKEND_PARAMS)
@pytest.mark.parametrize("text", FORMULAS)
def test_json_schema_hoa_round_trip_and_flags(backend: str, text: str) -> None:
    aut = translate(text, backend=backend)
    data = json.loads(json.dumps(aut.to_json()))
    assert set(data) == {"aps", "states", "initial", "accepting", "edges", "deterministic"}
    assert data["aps"] == sorted(data["aps"]) and isinstance(data["states"], int)
    assert all(isinstance(s, int) and isinstance(g, str) and isinstance(d, int) for s, g, d in data["edges"])
    back = BuchiAutomaton.from_json(data)
    assert back.succ_table == aut.succ_table and back.accepting == aut.accepting
    hoa = BuchiAutomaton.from_hoa(aut.to_hoa())
    assert hoa.succ_table == aut.succ_table and hoa.accepting == aut.accepting and hoa.initial == aut.initial
    # the determinism flag, checked by brute force over every state and letter
    letters = [aut.letter_set(k) for k in range(aut.n_letters)]
    brute = all(len({d for s, g, d in aut.edges if s == q and eval_guard(g, x)}) <= 1
                for q in range(aut.n_states) for x in letters)
    assert data["deterministic"] == aut.is_deterministic() == brute
    assert aut.name == text or parse(aut.name) == parse(text)
    lv = progress_levels(aut)
    if not aut.is_empty():
        assert lv[aut.initial] == 0


@pytest.mark.parametrize("backend", BACKEND_PARAMS)
def test_string_and_formula_inputs_agree(backend: str) -> None:
    assert translate("G F a", backend=backend) == translate(parse("G F a"), backend=backend)


def test_auto_backend_and_errors() -> None:
    assert "builtin" in available_backends()
    auto = translate("F a")
    assert auto.accepts([], [{"a"}])
    with pytest.raises(UnknownBackendError, match="expected one of: auto, builtin, spot") as info:
        translate("F a", backend="spott")
    assert "did you mean 'spot'" in str(info.value)
    assert isinstance(info.value, LtlrlError) and isinstance(info.value, ValueError)
    with pytest.raises(FormulaSyntaxError):
        translate("F (a")


@pytest.mark.skipif("spot" in available_backends(), reason="Spot is installed here")
def test_spot_missing_raises_backend_unavailable_with_instructions() -> None:
    with pytest.raises(BackendUnavailable, match="conda install -c conda-forge spot"):
        translate("F a", backend="spot")
