"""The Spot backend: ``spot.translate`` to a small state-based Büchi automaton, read back through HOA."""

from __future__ import annotations

from typing import Any

from ltlrl.automata.buchi import BuchiAutomaton
from ltlrl.errors import BackendUnavailable
from ltlrl.ltl.formula import Formula, atoms

__all__ = ["INSTALL_SPOT", "import_spot", "translate_spot"]

INSTALL_SPOT = (
    "the 'spot' backend needs Spot's Python bindings, which are not installed (they are not on PyPI: "
    "'pip install spot' does not work). Install them with 'conda install -c conda-forge spot', or from "
    "Spot's own Debian/Ubuntu repository (https://spot.lre.epita.fr/install.html: apt-get install "
    "python3-spot); or use backend='builtin' (the default when Spot is missing)."
)


def import_spot() -> Any:
    """Import and return ``spot``, or raise :class:`BackendUnavailable` saying how to install it."""
    try:
        import spot
    except ImportError as exc:
        raise BackendUnavailable(INSTALL_SPOT) from exc
    return spot


def translate_spot(formula: Formula) -> BuchiAutomaton:
    """Translate with Spot (``spot.translate(f, "Buchi", "state", "small", "high")``), read back via HOA.

    The result's ``aps`` are all the formula's propositions (Spot drops the ones that simplify away).
    """
    spot = import_spot()
    from ltlrl.automata.hoa import read_hoa
    from ltlrl.ltl import to_string

    text = to_string(formula)
    aut = spot.translate(spot.formula(text), "Buchi", "state", "small", "high")
    ba = read_hoa(aut.to_str("hoa"))
    ba = ba.with_aps(atoms(formula)).trim()
    return BuchiAutomaton(ba.aps, ba.n_states, ba.initial, ba.accepting, ba.edges, text)
