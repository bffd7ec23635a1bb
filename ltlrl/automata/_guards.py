"""Propositional guards as sets of letters: bit-parallel evaluation and compact (Quine–McCluskey) printing."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from ltlrl.errors import InvalidAutomatonError
from ltlrl.ltl.formula import (
    FALSE,
    TRUE,
    And,
    Atom,
    Const,
    Equiv,
    Formula,
    Implies,
    Not,
    Or,
    Xor,
)

__all__ = [
    "MAX_APS",
    "ap_masks",
    "guard_formula",
    "guard_letters",
    "guard_mask",
    "literal",
    "mask_letters",
    "merge_edges",
]

#: The largest number of atomic propositions an automaton may have (2**20 letters).
MAX_APS = 20

Edge = tuple[int, Formula, int]


def _full(n_aps: int) -> int:
    return (1 << (1 << n_aps)) - 1


def ap_masks(n_aps: int) -> tuple[int, ...]:
    """For each AP index ``j``, the letter set ``{L : bit j of L is set}`` as a Python-int bitset.

    Bit ``L`` of the returned integer stands for letter ``L``.

    Examples
    --------
    >>> [bin(m) for m in ap_masks(2)]
    ['0b1010', '0b1100']
    """
    n_letters = 1 << n_aps
    out = []
    for j in range(n_aps):
        half = 1 << j
        block = ((1 << half) - 1) << half  # 2**j zeros then 2**j ones (low bits first)
        period = half << 1
        reps = ((1 << n_letters) - 1) // ((1 << period) - 1)  # 1 every `period` bits
        out.append(block * reps)
    return tuple(out)


_MASK_CACHE: dict[int, tuple[int, ...]] = {}


def _masks(n_aps: int) -> tuple[int, ...]:
    masks = _MASK_CACHE.get(n_aps)
    if masks is None:
        masks = _MASK_CACHE[n_aps] = ap_masks(n_aps)
    return masks


def guard_mask(aps: Sequence[str], guard: Formula) -> int:
    """The letters satisfying the propositional ``guard`` as a bitset (bit ``L`` ⇔ letter ``L``).

    Raises
    ------
    InvalidAutomatonError
        When the guard has a temporal operator or mentions a proposition outside ``aps``.

    Examples
    --------
    >>> bin(guard_mask(("a", "b"), Atom("a") & ~Atom("b")))
    '0b10'
    """
    n = len(aps)
    if n > MAX_APS:
        raise InvalidAutomatonError(f"{n} atomic propositions given; at most {MAX_APS} are supported")
    index = {ap: j for j, ap in enumerate(aps)}
    masks = _masks(n)
    full = _full(n)
    memo: dict[Formula, int] = {}
    # post-order with an explicit stack: guards may be nested as deep as the parser allows
    stack: list[tuple[Formula, bool]] = [(guard, False)]
    while stack:
        f, ready = stack.pop()
        if f in memo:
            continue
        if isinstance(f, Not | And | Or | Implies | Equiv | Xor) and not ready:
            stack.append((f, True))
            stack.extend((k, False) for k in ((f.arg,) if isinstance(f, Not) else (f.right, f.left)))
            continue
        if isinstance(f, Const):
            r = full if f.value else 0
        elif isinstance(f, Atom):
            j = index.get(f.name)
            if j is None:
                from ltlrl.errors import did_you_mean

                raise InvalidAutomatonError(
                    f"guard mentions proposition {f.name!r}, which is not among the automaton's "
                    f"APs {list(aps)}{did_you_mean(f.name, aps)}"
                )
            r = masks[j]
        elif isinstance(f, Not):
            r = full ^ memo[f.arg]
        elif isinstance(f, And):
            r = memo[f.left] & memo[f.right]
        elif isinstance(f, Or):
            r = memo[f.left] | memo[f.right]
        elif isinstance(f, Implies):
            r = (full ^ memo[f.left]) | memo[f.right]
        elif isinstance(f, Equiv):
            r = full ^ (memo[f.left] ^ memo[f.right])
        elif isinstance(f, Xor):
            r = memo[f.left] ^ memo[f.right]
        elif isinstance(f, Formula):
            raise InvalidAutomatonError(
                f"guard {_show(f)} is not propositional: it uses the temporal operator "
                f"{getattr(f, 'symbol', type(f).__name__)!r}"
            )
        else:
            raise InvalidAutomatonError(f"guard must be a Formula, got {type(f).__name__}: {f!r}")
        memo[f] = r
    return memo[guard]


def _show(f: Formula) -> str:
    try:
        return repr(str(f))
    except Exception:  # the printer may be unavailable
        return repr(f)


def mask_letters(mask: int) -> frozenset[int]:
    """The set bits of ``mask`` (letter indices).

    Examples
    --------
    >>> sorted(mask_letters(0b1010))
    [1, 3]
    """
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return frozenset(out)


def guard_letters(aps: Sequence[str], guard: Formula) -> frozenset[int]:
    """The letter indices (bit ``j`` ⇔ ``aps[j]`` true) satisfying the propositional ``guard``.

    Examples
    --------
    >>> sorted(guard_letters(("a", "b"), Atom("a") | Atom("b")))
    [1, 2, 3]
    >>> sorted(guard_letters(("a", "b"), TRUE))
    [0, 1, 2, 3]
    """
    return mask_letters(guard_mask(aps, guard))


# ---------------------------------------------------------------------------------------------------------
# Quine–McCluskey over the support of a guard


def _prime_implicants(minterms: set[int], sup_mask: int) -> set[tuple[int, int]]:
    """Prime implicants as ``(value, care)`` pairs: a letter L matches iff ``L & care == value``."""
    current = {(m, sup_mask) for m in minterms}
    primes: set[tuple[int, int]] = set()
    while current:
        merged: set[tuple[int, int]] = set()
        used: set[tuple[int, int]] = set()
        # group by care mask: only implicants with the same care mask can merge
        by_care: dict[int, set[int]] = {}
        for value, care in current:
            by_care.setdefault(care, set()).add(value)
        for care, values in by_care.items():
            for value in values:
                bits = care
                while bits:
                    low = bits & -bits
                    bits ^= low
                    if value & low:
                        continue
                    partner = value | low
                    if partner in values:
                        merged.add((value, care & ~low))
                        used.add((value, care))
                        used.add((partner, care))
        primes |= current - used
        current = merged
    return primes


def _covers(imp: tuple[int, int], sup_mask: int) -> set[int]:
    value, care = imp
    free = sup_mask & ~care
    out = {value}
    while free:
        bit = free & -free
        free ^= bit
        out |= {m | bit for m in out}
    return out


def minimal_cover(minterms: set[int], support: Iterable[int]) -> list[tuple[int, int]]:
    """A small set of prime implicants covering ``minterms`` (letters over the AP indices ``support``).

    Essential prime implicants first, then greedily the one covering most uncovered letters, then
    redundant terms dropped. Implicants are ``(value, care)`` pairs (``care`` within ``support``).
    """
    sup_mask = 0
    for j in support:
        sup_mask |= 1 << j
    primes = _prime_implicants(minterms, sup_mask)
    cover_of = {p: _covers(p, sup_mask) & minterms for p in primes}
    chosen: list[tuple[int, int]] = []
    left = set(minterms)
    # essential primes
    for m in sorted(minterms):
        holders = [p for p in primes if m in cover_of[p]]
        if len(holders) == 1 and holders[0] not in chosen:
            chosen.append(holders[0])
    for p in chosen:
        left -= cover_of[p]
    while left:
        best = max(sorted(primes, key=term_key), key=lambda p: (len(cover_of[p] & left), -_lits(p)))
        chosen.append(best)
        left -= cover_of[best]
    # drop redundant terms (a later choice may have covered an earlier one's letters)
    for p in sorted(chosen, key=lambda p: -_lits(p)):
        rest = set().union(*(cover_of[q] for q in chosen if q != p)) if len(chosen) > 1 else set()
        if minterms <= rest:
            chosen.remove(p)
    return chosen


def _lits(imp: tuple[int, int]) -> int:
    return imp[1].bit_count()


def term_key(imp: tuple[int, int]) -> tuple[int, ...]:
    """Sort key of a cube: per AP in order, positive literal < negative literal < absent."""
    value, care = imp
    n = max(care.bit_length(), 1)
    return tuple((0 if value >> j & 1 else 1) if care >> j & 1 else 2 for j in range(n))


_LITERALS: dict[tuple[str, bool], Formula] = {}


def literal(ap: str, positive: bool) -> Formula:
    """The (shared) formula ``ap`` or ``!ap``."""
    got = _LITERALS.get((ap, positive))
    if got is None:
        if len(_LITERALS) > 100_000:
            _LITERALS.clear()
        got = _LITERALS[(ap, positive)] = Atom(ap) if positive else Not(Atom(ap))
    return got


def term_formula(aps: Sequence[str], imp: tuple[int, int]) -> Formula:
    """The conjunction of the literals of a ``(value, care)`` cube, in ``aps`` order (``true`` if none)."""
    value, care = imp
    lits: list[Formula] = []
    while care:
        low = care & -care
        care ^= low
        j = low.bit_length() - 1
        lits.append(literal(aps[j], bool(value & low)))
    if not lits:
        return TRUE
    out = lits[0]
    for lit in lits[1:]:
        out = And(out, lit)
    return out


def guard_formula(aps: Sequence[str], letters: Iterable[int] | int) -> Formula:
    """A compact propositional formula true exactly on ``letters`` (indices, or a bitset ``int``).

    ``TRUE`` for all letters, ``FALSE`` for none; otherwise a disjunction of prime implicants (Quine–McCluskey
    followed by a greedy cover), literals in ``aps`` order, conjunctions and disjunctions left-nested.
    This enumerates letters; for guards over many propositions use
    :meth:`ltlrl.automata._bdd.GuardAlgebra.to_formula`, which prints the same way from a BDD.

    Examples
    --------
    >>> from ltlrl.automata._guards import guard_formula
    >>> guard_formula(("a", "b"), [1]) == Atom("a") & ~Atom("b")
    True
    >>> guard_formula(("a", "b", "c"), [3, 4, 5, 6, 7]) == (Atom("a") & Atom("b")) | Atom("c")
    True
    >>> guard_formula(("a",), [0, 1]), guard_formula(("a",), [])
    (Const(value=True), Const(value=False))
    """
    n = len(aps)
    n_letters = 1 << n
    minterms = set(mask_letters(letters)) if isinstance(letters, int) else set(letters)
    bad = [m for m in minterms if not 0 <= m < n_letters]
    if bad:
        raise InvalidAutomatonError(
            f"letter index {bad[0]} out of range 0..{n_letters - 1} for APs {list(aps)}")
    if not minterms:
        return FALSE
    if len(minterms) == n_letters:
        return TRUE
    terms = sorted(minimal_cover(minterms, range(n)), key=term_key)
    out = term_formula(aps, terms[0])
    for t in terms[1:]:
        out = Or(out, term_formula(aps, t))
    return out


def merge_edges(aps: Sequence[str],
                letter_edges: Mapping[tuple[int, int], Iterable[int] | int]) -> tuple[Edge, ...]:
    """Turn per-letter transitions ``{(src, dst): letters}`` into guarded edges, sorted by ``(src, dst)``.

    ``letters`` may be an iterable of letter indices or a bitset ``int``; empty sets give no edge.

    Examples
    --------
    >>> merge_edges(("a",), {(0, 1): [1], (0, 0): [0, 1]}) == ((0, TRUE, 0), (0, Atom("a"), 1))
    True
    """
    out: list[Edge] = []
    for (src, dst), letters in sorted(letter_edges.items()):
        guard = guard_formula(aps, letters)
        if guard != FALSE:
            out.append((src, guard, dst))
    return tuple(out)
