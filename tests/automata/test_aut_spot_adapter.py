"""The Spot adapter, exercised with a tiny fake ``spot`` module (the real one is not installable here)."""

from __future__ import annotations

import sys
import types
from typing import Any

import pytest

from ltlrl.automata import available_backends, translate
from ltlrl.automata._spot import INSTALL_SPOT, translate_spot
from ltlrl.ltl import parse

# what `ltl2tgba -B 'a U b'` style output looks like: state-based Büchi, APs in Spot's order
A_U_B = """HOA: v1
name: "a U b"
States: 2
Start: 1
AP: 2 "b" "a"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels state-acc deterministic
--BODY--
State: 0 {0}
[t] 0
State: 1
[0] 0
[!0&1] 1
--END--
"""

TRIVIAL = """HOA: v1
name: "t"
States: 1
Start: 0
AP: 0
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels state-acc deterministic
--BODY--
State: 0 {0}
[t] 0
--END--
"""


class _FakeAut:
    def __init__(self, text: str) -> None:
        self.text = text

    def to_str(self, fmt: str) -> str:
        assert fmt == "hoa"
        return self.text


def _fake_spot(answers: dict[str, str], calls: list[tuple[Any, ...]]) -> types.ModuleType:
    mod = types.ModuleType("spot")

    def formula(text: str) -> str:
        return text

    def translate_(f: str, *opts: str) -> _FakeAut:
        calls.append((f, *opts))
        return _FakeAut(answers[f])

    mod.formula = formula  # type: ignore[attr-defined]
    mod.translate = translate_  # type: ignore[attr-defined]
    return mod


def test_spot_output_is_read_and_ap_names_are_mapped(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[tuple[Any, ...]] = []
    monkeypatch.setitem(sys.modules, "spot", _fake_spot({"a U b": A_U_B}, calls))
    aut = translate_spot(parse("a U b"))
    assert calls == [("a U b", "Buchi", "state", "small", "high")]
    assert aut.aps == ("a", "b") and aut.name == "a U b" and aut.initial == 0
    assert aut.accepts([{"a"}, {"a"}], [{"b"}]) and not aut.accepts([], [{"a"}])
    assert aut.accepts([], [{"b"}]) and not aut.accepts([set()], [{"b"}])


def test_propositions_spot_simplified_away_are_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "spot", _fake_spot({"a | !a": TRIVIAL}, []))
    aut = translate_spot(parse("a | !a"))
    assert aut.aps == ("a",) and aut.accepts([], [set()]) and aut.accepts([], [{"a"}])


def test_auto_uses_spot_when_it_imports(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[tuple[Any, ...]] = []
    monkeypatch.setitem(sys.modules, "spot", _fake_spot({"a U b": A_U_B}, calls))
    import importlib.util

    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: object() if name == "spot" else None)
    assert "spot" in available_backends()
    translate("a U b")
    assert len(calls) == 1


def test_install_message_names_conda_and_debian_not_pip() -> None:
    assert "conda install -c conda-forge spot" in INSTALL_SPOT and "Debian" in INSTALL_SPOT
    assert "not on PyPI" in INSTALL_SPOT
