"""The built-in LTL to Büchi translator: tableau expansion, degeneralization, simulation-based reduction.

See docs/translator.md for how it works, with a worked example.
"""

from __future__ import annotations

from typing import Any

from ltlrl.automata._bdd import GuardAlgebra, algebra, iter_nodes, no_cycle_gc
from ltlrl.automata._reduce import (
    PREORDER_LIMIT,
    Ba,
    deterministic,
    deterministic_choice,
    merge_checked,
    reduce_ba,
    sccs,
)
from ltlrl.automata._translate_degen import analyse, degeneralize, order_matters
from ltlrl.automata._translate_expand import DEFAULT_MAX_EDGES, DEFAULT_MAX_STATES, Pool, Tgba, build_tgba
from ltlrl.automata._translate_wdba import minimize_wdba, wdba_candidate, wdba_equivalent
from ltlrl.automata.buchi import MAX_APS, BuchiAutomaton
from ltlrl.errors import AutomatonTooLarge, InvalidAutomatonError
from ltlrl.ltl.formula import (
    TRUE,
    And,
    Atom,
    Finally,
    Formula,
    Globally,
    Not,
    conjuncts,
    is_propositional,
)

__all__ = ["translate_builtin"]

#: A top-level conjunct is tested for validity only when its negation needs at most this many states.
VALIDITY_CHECK_STATES = 64
#: The subset construction of the weak deterministic automaton step gives up past this many subsets.
WDBA_LIMIT = 64
#: The second degeneralization order is tried only when the first gives at most this many states.
SECOND_ORDER_LIMIT = 128
#: States of a nondeterministic result are merged where a check against ``!f``'s automaton allows
#: (:func:`~ltlrl.automata._reduce.merge_checked`) when it has at most this many states ...
MERGE_STATES = 32
#: ... and its product with ``!f``'s automaton at most this many state pairs (each check is one product).
MERGE_PRODUCT = 1024
#: A nondeterministic result of at most this many states is made deterministic by choosing one successor
#: wherever there are several (:func:`~ltlrl.automata._reduce.deterministic_choice`) ...
CHOICE_STATES = 32
#: ... when there are at most this many ways to choose (each is one reduction and one product).
CHOICE_LIMIT = 64


def _atoms(f: Formula) -> set[str]:
    """The proposition names of ``f`` (iterative, by identity: any nesting depth)."""
    return {g.name for g in iter_nodes(f) if isinstance(g, Atom)}


def _size(ba: Ba, g: GuardAlgebra) -> tuple[int, int, int]:
    return (ba.n, int(not deterministic(ba, g)), sum(len(out) for out in ba.succ))


def _translate_ba(f: Formula, index: dict[str, int], g: GuardAlgebra, limits: dict[str, Any]) -> Ba:
    """Stages 1-4: NNF, tableau TGBA, degeneralization, simulation-based reduction."""
    return _translate_ba_classified(f, index, g, limits)[0]


def _translate_ba_classified(f: Formula, index: dict[str, int], g: GuardAlgebra, limits: dict[str, Any]
                             ) -> tuple[Ba, bool]:
    """:func:`_translate_ba`, and whether ``f`` is a syntactic obligation."""
    pool = Pool(len(index), g)
    root = pool.from_formula(f, index)
    tgba = build_tgba(pool, root, **limits)
    if tgba is None:
        return Ba(1, 0, (False,), ({},)), True
    return _reduced(_suspend(tgba), g), pool.is_obligation(root)


def _suspend(t: Tgba) -> Tgba:
    """``t`` with a rejecting ``true`` self-loop on each transient state whose formula ``f`` is suspendable
    (``X f ≡ f``, :meth:`Pool.is_suspendable`), as Spot's tableau lets such a state wait.

    Sound: ``q`` is on no cycle, so a run uses the new loop only during its first steps, and the loop is in
    no acceptance set (there is at least one), so a run may not stay on it; the new language of ``q`` is
    ``Σ* L(f) = L(f)``, and every other state's language, which depends on ``q``'s only, is unchanged. The
    loop then lets simulation merge ``q`` with a successor that only waits for part of ``f`` (the initial
    state of ``FG a | (GF b & GF c)`` with the state of ``FG a``).
    """
    if t.n_sets == 0:
        return t
    n = len(t.states)
    comp = sccs(n, [[d for _, d, _ in out] for out in t.edges])
    size: dict[int, int] = {}
    for c in comp:
        size[c] = size.get(c, 0) + 1
    pool = t.pool
    every = (1 << t.n_sets) - 1
    edges = list(t.edges)
    changed = False
    for q, out in enumerate(t.edges):
        if size[comp[q]] > 1 or any(d == q for _, d, _ in out):
            continue
        if all(pool.is_suspendable(o) for o in t.states[q]):
            edges[q] = (*out, (pool.full, q, every))
            changed = True
    return Tgba(pool, t.states, tuple(edges), t.n_sets, t.initial) if changed else t


def _reduced(tgba: Tgba, g: GuardAlgebra) -> Ba:
    """Stages 3-4: degeneralization (one or two orders of the acceptance sets), reduction."""
    analysed = analyse(tgba)
    first = degeneralize(tgba, enter_top=True, analysed=analysed)
    best = reduce_ba(first, g)
    # the reverse order of the acceptance sets saves a few states on some small automata; on large ones
    # (where it would double the cost) it is not tried
    if order_matters(analysed[1]) and best.n <= SECOND_ORDER_LIMIT:
        degen = degeneralize(tgba, reverse=True, enter_top=True, analysed=analysed)
        if degen != first:
            candidate = reduce_ba(degen, g)
            if _size(candidate, g) < _size(best, g):
                best = candidate
    return best


def _negation(f: Formula, index: dict[str, int], g: GuardAlgebra, limits: dict[str, Any],
              cache: dict[str, Ba | None]) -> Ba | None:
    """The automaton of ``!f`` (stages 1-4), translated once per call of :func:`translate_builtin` and kept
    in ``cache``; None when it passes the limits."""
    if "neg" not in cache:
        try:
            cache["neg"] = _translate_ba(Not(f), index, g, limits)
        except AutomatonTooLarge:
            cache["neg"] = None
    return cache["neg"]


def _try_weak(f: Formula, ba: Ba, index: dict[str, int], g: GuardAlgebra, limits: dict[str, Any], *,
              obligation: bool, cache: dict[str, Ba | None]) -> Ba:
    """The minimal weak deterministic automaton of ``f`` when it exists and is not larger than ``ba``.

    The candidate (subset construction) is built and minimized first; only when it is small enough is its
    language checked, against an automaton of ``!f`` — and not even then for a syntactic obligation, where
    the construction is exact (Dax, Eisinger & Klaedtke 2007; Spot skips the check in the same case).
    """
    cand = wdba_candidate(ba, g, len(index), limit=WDBA_LIMIT)
    if cand is None:
        return ba
    weak = reduce_ba(minimize_wdba(cand, g), g)
    if weak.n > ba.n:
        return ba
    if not obligation:
        neg = _negation(f, index, g, limits, cache)
        if neg is None or not wdba_equivalent(ba, neg, cand, g):
            return ba
    return weak


def translate_builtin(f: Formula, *, max_states: int = DEFAULT_MAX_STATES, max_edges: int = DEFAULT_MAX_EDGES,
                      bdd: str | None = None) -> BuchiAutomaton:
    """Translate an LTL formula into a state-based Büchi automaton accepting exactly its models.

    1. The formula is put in negation normal form over hash-consed nodes (``W`` and ``M`` become ``R`` and
       ``U``; ``->``, ``<->``, ``xor`` are expanded), with light rewriting (``F F a = F a``, absorption, ...).
    2. A tableau expansion builds a transition-based generalized Büchi automaton whose states are sets of
       obligations, with one acceptance set per until-formula (Couvreur 1999).
    3. It is degeneralized per SCC into a state-based Büchi automaton (counter construction with level
       jumping; no counter where an SCC needs none).
    4. It is trimmed and reduced by direct simulation: equivalent states are merged and transitions to
       "little brothers" are dropped; accepting flags no cycle needs are dropped when that lets
       simulation find more.
    5. If the result is nondeterministic, a minimal weak deterministic automaton is tried (subset
       construction, checked equivalent against the automaton of ``!f``); it is kept when not larger.
    6. If it is still nondeterministic, states that co-simulate each other (reverse simulation) are merged.
    7. If it is still nondeterministic (and small), states are merged greedily wherever the product of
       the merged automaton with the automaton of ``!f`` stays empty (merging only adds words, so the
       language is then unchanged).
    8. If it is still nondeterministic (and small), every way of keeping one successor where a state has
       several is tried; the smallest resulting deterministic automaton that still accepts every word of
       the previous one (a product with its co-Büchi complement, exact) replaces it.

    Parameters
    ----------
    f : Formula
        Any LTL formula (every operator of ``ltlrl.ltl.formula``), nested to any depth.
    max_states, max_edges : int
        Limits on the generalized automaton the tableau explores; past them the translation stops at
        once with :class:`~ltlrl.errors.AutomatonTooLarge` instead of running for a long time.
    bdd : {None, "auto", "cudd", "autoref"}
        The BDD backend of the guards (default: ``$LTLRL_BDD``, else CUDD when ``dd.cudd`` imports, else
        the pure-Python ``dd.autoref``); the result is the same on every backend.

    Returns
    -------
    BuchiAutomaton
        Over ``aps = sorted(atoms(f))``, named after the formula. ``false`` (or any unsatisfiable formula
        recognized as such) gives one non-accepting state without edges.

    Raises
    ------
    InvalidAutomatonError
        When ``f`` has more than ``MAX_APS`` atomic propositions.
    AutomatonTooLarge
        When the automaton would pass ``max_states`` or ``max_edges``.

    References
    ----------
    J.-M. Couvreur, "On-the-fly verification of linear temporal logic", FM 1999.
    R. Gerth, D. Peled, M. Vardi, P. Wolper, "Simple on-the-fly automatic verification of linear temporal
    logic", PSTV 1995. F. Somenzi, R. Bloem, "Efficient Büchi automata from LTL formulae", CAV 2000.
    C. Dax, J. Eisinger, F. Klaedtke, "Mechanizing the powerset construction for restricted classes of
    omega-automata", ATVA 2007.

    Examples
    --------
    >>> from ltlrl.ltl.formula import Atom, Finally, Globally
    >>> aut = translate_builtin(Globally(Finally(Atom("a"))))
    >>> aut.n_states, sorted(aut.accepting), aut.is_deterministic()
    (2, [0], True)
    >>> aut.accepts([], [{"a"}, set()]), aut.accepts([{"a"}], [set()])
    (True, False)
    """
    aps = tuple(sorted(_atoms(f)))
    if len(aps) > MAX_APS:
        raise InvalidAutomatonError(
            f"formula has {len(aps)} atomic propositions; the built-in translator supports at most {MAX_APS}"
        )
    index = {ap: j for j, ap in enumerate(aps)}
    g = algebra(bdd)
    limits = {"max_states": max_states, "max_edges": max_edges}
    with no_cycle_gc():  # BDD work: see ltlrl.automata._bdd (a CUDD reference-count race otherwise)
        return _translate(f, aps, index, g, limits)


def _drop_valid_conjuncts(f: Formula, index: dict[str, int], g: GuardAlgebra) -> Formula:
    """``f`` without the top-level temporal conjuncts that are valid (their negation has an empty automaton).

    Spot's simplifier finds these by language containment (``sb-13``: ``X p0 U p1 | !X(p0 U (p0 & p1))`` is
    valid); each check is the translation of one small negated conjunct, given up past
    :data:`VALIDITY_CHECK_STATES` states.
    """
    parts = list(conjuncts(f))
    if len(parts) < 2:
        return f
    kept = []
    limits = {"max_states": VALIDITY_CHECK_STATES, "max_edges": 50 * VALIDITY_CHECK_STATES}
    for c in parts:
        inner = c
        while isinstance(inner, Finally | Globally):  # F x, G x, G F x, ...: valid iff x is
            inner = inner.arg
        if is_propositional(inner):
            if inner is not c and g.is_true(g.from_formula(inner, index)):
                continue
        else:
            try:
                if not any(_translate_ba(Not(c), index, g, limits).acc):
                    continue  # valid: the conjunct constrains nothing
            except AutomatonTooLarge:
                pass
        kept.append(c)
    if len(kept) == len(parts):
        return f
    out: Formula = TRUE if not kept else kept[0]
    for c in kept[1:]:
        out = And(out, c)
    return out


def _translate(f: Formula, aps: tuple[str, ...], index: dict[str, int], g: GuardAlgebra,
               limits: dict[str, Any]) -> BuchiAutomaton:
    name_formula = f
    f = _drop_valid_conjuncts(f, index, g)
    ba, obligation = _translate_ba_classified(f, index, g, limits)
    # try a (smaller) weak deterministic automaton: always for a nondeterministic result, and for a
    # deterministic syntactic obligation small enough for the subset construction (which is then the
    # automaton itself, made weak and minimized)
    cache: dict[str, Ba | None] = {}
    if ba.n > 1 and (_size(ba, g)[1] or (obligation and ba.n <= WDBA_LIMIT)):
        ba = _try_weak(f, ba, index, g, limits, obligation=obligation, cache=cache)
    if ba.n > 1 and ba.n <= PREORDER_LIMIT and _size(ba, g)[1]:  # the result only (not !f's automaton)
        ba = reduce_ba(ba, g, backward=True)
    if 2 < ba.n <= MERGE_STATES and _size(ba, g)[1]:
        neg = _negation(f, index, g, limits, cache)
        if neg is not None and ba.n * neg.n <= MERGE_PRODUCT:
            ba = merge_checked(ba, neg, g)
    if 1 < ba.n <= CHOICE_STATES and _size(ba, g)[1]:
        chosen = deterministic_choice(ba, g, limit=CHOICE_LIMIT)
        if chosen is not None and chosen.n <= ba.n:
            ba = chosen
    pairs = {(q, d): m for q, out in enumerate(ba.succ) for d, m in out.items()}
    try:
        name = str(name_formula)
    except Exception:  # pragma: no cover - printer missing
        name = ""
    return BuchiAutomaton.from_guard_bdds(aps, ba.n, ba.initial, (q for q in range(ba.n) if ba.acc[q]), pairs,
                                          name, guards=g)
