"""The weak deterministic automaton step: syntactic obligations skip the equivalence check, soundly."""

from __future__ import annotations

import pytest

from ltlrl.automata import _builtin
from ltlrl.automata._bdd import algebra
from ltlrl.automata._builtin import translate_builtin
from ltlrl.automata._translate_expand import Pool
from ltlrl.automata.patterns import spot_suite
from ltlrl.ltl import parse

CLASSES = [
    ("G a", True), ("F a", True), ("a U b", True), ("G(a -> X b)", True), ("F a & G b", True),
    ("X(F a | G b)", True), ("(a U b) | G c", True), ("G(a -> F b)", False), ("G F a", False),
    ("F G a", False), ("F(a & G b)", False), ("G(a | F b)", False), ("(G a) U b", False),
]


@pytest.mark.parametrize(("text", "obligation"), CLASSES)
def test_syntactic_obligations(text: str, obligation: bool) -> None:
    f = parse(text)
    aps = sorted({a for a in "abc" if a in text})
    pool = Pool(len(aps), algebra())
    assert pool.is_obligation(pool.from_formula(f, {a: j for j, a in enumerate(aps)})) is obligation


def test_obligations_skip_the_check_and_get_the_checked_automaton(monkeypatch: pytest.MonkeyPatch) -> None:
    formulas = [f for _, f, _ in spot_suite()[::2]]
    skipped = [translate_builtin(f) for f in formulas]
    real = _builtin._try_weak
    monkeypatch.setattr(_builtin, "_try_weak", lambda *a, obligation, **kw: real(*a, obligation=False, **kw))
    checked = [translate_builtin(f) for f in formulas]
    assert skipped == checked
