"""The Storm route (optional): export the induced system as an explicit DTMC (DRN) and ask stormpy for P(φ).

A second, external opinion used by the verification suite and the benchmark. The DTMC's states are pairs
(induced state, letter of arrival) so that labels sit on states, as Storm expects; the formula is printed
in PRISM syntax with the propositions as quoted labels. Needs ``pip install stormpy``.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ltlrl.errors import DependencyNotInstalled
from ltlrl.ltl import (
    FALSE,
    And,
    Atom,
    Const,
    Equiv,
    Finally,
    Formula,
    Globally,
    Implies,
    Next,
    Not,
    Or,
    Release,
    StrongRelease,
    Until,
    WeakUntil,
    Xor,
)
from ltlrl.ltl.normal import simplify
from ltlrl.verify.induced import InducedSystem

__all__ = ["induced_to_drn", "storm_available", "storm_probability", "to_prism"]

_INSTALL = "stormpy is needed for the Storm route: pip install stormpy (or pip install 'ltlrl[storm]')"


def storm_available() -> bool:
    """True when stormpy imports."""
    try:
        import stormpy  # noqa: F401
    except ImportError:
        return False
    return True


def to_prism(f: Formula, known: frozenset[str] | None = None) -> str:
    """``f`` in PRISM/Storm path-formula syntax (atoms as quoted labels; W, R, M, xor rewritten).

    Atoms outside ``known`` (labels no state carries; Storm rejects undeclared labels) become ``false``.

    Examples
    --------
    >>> from ltlrl.ltl import parse
    >>> to_prism(parse("F goal & G !obs"))
    '((F "goal") & (G (!"obs")))'
    >>> to_prism(parse("a W b"))
    '((("a") U ("b")) | (G ("a")))'
    """
    if isinstance(f, Const):
        return "true" if f.value else "false"
    if isinstance(f, Atom):
        return f'"{f.name}"' if known is None or f.name in known else "false"
    if isinstance(f, Not):
        inner = to_prism(f.arg, known)
        if inner in ("true", "false"):  # Storm reads "!false" as a label name (and finds none)
            return "false" if inner == "true" else "true"
        return f"(!{inner})"
    if isinstance(f, Next):
        return f"(X {to_prism(f.arg, known)})"
    if isinstance(f, Finally):
        return f"(F {to_prism(f.arg, known)})"
    if isinstance(f, Globally):
        return f"(G {to_prism(f.arg, known)})"
    assert hasattr(f, "left") and hasattr(f, "right")
    a, b = to_prism(f.left, known), to_prism(f.right, known)
    if isinstance(f, And):
        return f"({a} & {b})"
    if isinstance(f, Or):
        return f"({a} | {b})"
    if isinstance(f, Implies):
        return f"((!{a}) | {b})"
    if isinstance(f, Equiv):
        return f"(({a} & {b}) | ((!{a}) & (!{b})))"
    if isinstance(f, Xor):
        return f"(({a} & (!{b})) | ((!{a}) & {b}))"
    if isinstance(f, Until):
        return f"(({a}) U ({b}))"
    if isinstance(f, WeakUntil):
        return f"((({a}) U ({b})) | (G ({a})))"
    if isinstance(f, Release):  # a R b = !(!a U !b)
        return f"(!((!{a}) U (!{b})))"
    if isinstance(f, StrongRelease):  # a M b = b U (a & b)
        return f"(({b}) U ({a} & {b}))"
    raise TypeError(f"unknown formula node {type(f).__name__}")  # pragma: no cover


def _drop_unknown(f: Formula, known: frozenset[str]) -> Formula:
    """``f`` with the atoms no state carries replaced by ``false``."""
    if isinstance(f, Atom):
        return f if f.name in known else FALSE
    if isinstance(f, Const):
        return f
    if hasattr(f, "arg"):
        return type(f)(_drop_unknown(f.arg, known))  # type: ignore[call-arg]
    return type(f)(_drop_unknown(f.left, known), _drop_unknown(f.right, known))  # type: ignore[call-arg, attr-defined]


def induced_to_drn(system: InducedSystem) -> str:
    """The induced system as a DRN text (Storm's explicit format) with one label per proposition.

    States are pairs (induced state, letter of arrival); state 0 is the start with ``L_0``. A state the
    policy cannot leave (a defect) gets a self-loop, labelled ``deadlock``. A last, unreachable state carries
    every proposition of the scenario, so that Storm knows each label.
    """
    world = system.world
    ids: dict[tuple[int, int], int] = {(0, system.init_label): 0}
    order = [(0, system.init_label)]
    rows: list[list[tuple[int, float]]] = []
    k = 0
    while k < len(order):
        x, _bits = order[k]
        row = []
        for x2, bits2, p in system.succ[x]:
            key = (x2, bits2)
            v = ids.get(key)
            if v is None:
                v = ids[key] = len(order)
                order.append(key)
            row.append((v, p))
        rows.append(row)
        k += 1
    n = len(order) + 1  # plus one unreachable state carrying every label, so that each label is declared
    lines = [
        "// induced system of an ltlrl policy",
        "@type: DTMC",
        "@parameters",
        "",
        "@reward_models",
        "",
        "@nr_states",
        str(n),
        "@nr_choices",
        str(n),
        "@model",
    ]
    for s, ((_x, bits), row) in enumerate(zip(order, rows, strict=True)):
        labels = sorted(world.label_set(bits))
        if s == 0:
            labels = ["init", *labels]
        if not row:
            labels.append("deadlock")
            row = [(s, 1.0)]
        lines.append(f"state {s} " + " ".join(labels) if labels else f"state {s}")
        lines.append("\taction 0")
        merged: dict[int, float] = {}
        for v, p in row:
            merged[v] = merged.get(v, 0.0) + p
        for v in sorted(merged):
            lines.append(f"\t\t{v} : {merged[v]!r}")
    lines += [f"state {n - 1} " + " ".join(world.aps), "\taction 0", f"\t\t{n - 1} : 1"]
    return "\n".join(lines) + "\n"


def storm_probability(
    system: InducedSystem,
    formula: Formula,
    *,
    drn_path: str | os.PathLike[str] | None = None,
) -> float:
    """Storm's probability that a run of the induced chain from the start satisfies ``formula``.

    Raises
    ------
    DependencyNotInstalled
        When stormpy is missing.
    """
    try:
        import stormpy
    except ImportError:
        raise DependencyNotInstalled(_INSTALL) from None
    text = induced_to_drn(system)
    if drn_path is None:
        with tempfile.TemporaryDirectory(prefix="ltlrl-storm-") as tmp:
            path = Path(tmp) / "induced.drn"
            path.write_text(text, encoding="utf-8")
            model = stormpy.build_model_from_drn(str(path))
    else:
        Path(drn_path).write_text(text, encoding="utf-8")
        model = stormpy.build_model_from_drn(str(drn_path))
    known = frozenset(model.labeling.get_labels())
    # Storm names propositional subformulas by their text and cannot evaluate ones holding constants
    # ("!false" is read as a label): fold the constants away first (equivalence-preserving)
    folded = simplify(_drop_unknown(formula, known))
    if isinstance(folded, Const):
        return 1.0 if folded.value else 0.0
    props = stormpy.parse_properties(f"P=? [ {to_prism(folded, known)} ]")
    result = stormpy.model_checking(model, props[0])
    return float(result.get_value(0) if hasattr(result, "get_value") else result.at(0))
