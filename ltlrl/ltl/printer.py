"""Print formulas in Spot's syntax with minimal parentheses, so that parsing the text gives the same tree."""

from __future__ import annotations

from ltlrl.ltl.formula import Atom, BinaryOp, Const, Formula, UnaryOp, Xor
from ltlrl.ltl.parser import AP_PATTERN, BINARY_PRECEDENCE, KEYWORDS

__all__ = ["quote_ap", "to_string"]

_PREFIX_LEVEL = 6
_ATOM_LEVEL = 7


def quote_ap(name: str) -> str:
    """Spell an atomic proposition: bare if it is a plain identifier, else double-quoted with escapes.

    Examples
    --------
    >>> quote_ap("goal1"), quote_ap("X"), quote_ap("true"), quote_ap('say "hi"')
    ('goal1', '"X"', '"true"', '"say \\\\"hi\\\\""')
    """
    if AP_PATTERN.fullmatch(name) and name not in KEYWORDS:
        return name
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _symbol(node: Formula) -> str:
    return "xor" if isinstance(node, Xor) else type(node).symbol  # type: ignore[attr-defined]


def to_string(f: Formula) -> str:
    """Spot-syntax text of ``f`` with the fewest parentheses that keep ``parse(to_string(f)) == f``.

    Binary operators are surrounded by spaces; ``X``, ``F`` and ``G`` are followed by a space and ``!``
    by nothing (``F a & G !b``). Constants print as ``true`` and ``false``; propositions that are not
    plain identifiers (or are keywords) are double-quoted.

    Parameters
    ----------
    f : Formula
        The formula.

    Returns
    -------
    str
        The text.

    Examples
    --------
    >>> from ltlrl.ltl.parser import parse
    >>> to_string(parse("(F a) & (G (!b))"))
    'F a & G !b'
    >>> to_string(parse("a & (b & c)")), to_string(parse("(a U b) U c")), to_string(parse("a U (b U c)"))
    ('a & (b & c)', '(a U b) U c', 'a U b U c')
    >>> to_string(parse('F(a U "U")'))
    'F(a U "U")'
    """
    # Iterative post-order so that deep formulas do not exhaust the Python stack.
    done: dict[int, tuple[str, int]] = {}
    stack: list[tuple[Formula, bool]] = [(f, False)]
    while stack:
        node, expanded = stack.pop()
        key = id(node)
        if key in done:
            continue
        if isinstance(node, Atom):
            done[key] = (quote_ap(node.name), _ATOM_LEVEL)
        elif isinstance(node, Const):
            done[key] = ("true" if node.value else "false", _ATOM_LEVEL)
        elif not expanded:
            stack.append((node, True))
            if isinstance(node, BinaryOp):
                stack.append((node.right, False))
                stack.append((node.left, False))
            elif isinstance(node, UnaryOp):
                stack.append((node.arg, False))
            else:
                raise TypeError(f"not a formula node: {node!r}")
        elif isinstance(node, UnaryOp):
            text, level = done[id(node.arg)]
            sym = node.symbol
            if level < _PREFIX_LEVEL:
                done[key] = (f"{sym}({text})", _PREFIX_LEVEL)
            else:
                done[key] = (f"{sym}{text}" if sym == "!" else f"{sym} {text}", _PREFIX_LEVEL)
        elif isinstance(node, BinaryOp):
            level, right_assoc = BINARY_PRECEDENCE[type(node)]
            ltext, llevel = done[id(node.left)]
            rtext, rlevel = done[id(node.right)]
            if llevel < level or (right_assoc and llevel == level):
                ltext = f"({ltext})"
            if rlevel < level or (not right_assoc and rlevel == level):
                rtext = f"({rtext})"
            done[key] = (f"{ltext} {_symbol(node)} {rtext}", level)
    return done[id(f)][0]
