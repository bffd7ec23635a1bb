"""HOA v1: examples written from the published format specification, round trips, and bad files."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_aut_buchi import automata  # the random-automaton strategy

from ltlrl.automata import BuchiAutomaton, from_hoa
from ltlrl.automata.hoa import read_hoa, write_hoa
from ltlrl.errors import HoaError, InvalidAutomatonError
from ltlrl.ltl.formula import TRUE, Atom, Formula, Not

GFA_STATE_BASED = """\
HOA: v1
name: "GFa"
States: 2
Start: 0
AP: 1 "a"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels state-acc deterministic
--BODY--
State: 0
[!0] 0
[0] 1
State: 1 {0}
[!0] 0
[0] 1
--END--
"""

# generalized Büchi, transition-based, explicit labels through aliases (GFa & GFb)
GFA_GFB_ALIASES = """\
HOA: v1
name: "GFa & GFb"
States: 1
Start: 0
acc-name: generalized-Buchi 2
Acceptance: 2 Inf(0)&Inf(1)
AP: 2 "a" "b"
Alias: @a 0
Alias: @b 1
--BODY--
State: 0
[!@a & !@b] 0
[@a & !@b] 0 {0}
[!@a & @b] 0 {1}
[@a & @b] 0 {0 1}
--END--
"""

# the same automaton with implicit labels: one edge per letter, AP 0 the least significant bit
GFA_GFB_IMPLICIT = """\
HOA: v1
name: "GFa & GFb"
States: 1
Start: 0
acc-name: generalized-Buchi 2
Acceptance: 2 Inf(0)&Inf(1)
AP: 2 "a" "b"
properties: implicit-labels trans-acc
--BODY--
State: 0
0 0 {0} 0 {1} 0 {0 1}
--END--
"""

# transition-based Büchi for GFa, headers in an unusual order, comments and an escaped string
GFA_TRANSITION_BASED = """\
/* a leading comment /* nested */ still a comment */
HOA: v1
AP: 1 "a"
Acceptance: 1 Inf(0)   /* Büchi */
Start: 0
tool: "hand" "written \\"by\\" a test"
States: 1
--BODY--
State: 0 "the only state"
[t] 0
[0] 0 {0}
--END--
"""

# state labels: the label of a state applies to all its outgoing edges
STATE_LABELS = """\
HOA: v1
States: 2
Start: 0
AP: 1 "a"
Acceptance: 1 Inf(0)
--BODY--
State: [!0] 0
0 1
State: [0] 1 {0}
0 1
--END--
"""

# several initial states; acceptance t (every infinite run accepts): F G a | G b as a safety-ish toy
MULTI_START = """\
HOA: v1
States: 2
Start: 0
Start: 1
AP: 2 "b" "a"
acc-name: all
Acceptance: 0 t
--BODY--
State: 0
[1] 0
State: 1
[0] 1
--END--
"""


def test_state_based_buchi_keeps_its_numbering() -> None:
    aut = read_hoa(GFA_STATE_BASED)
    assert aut.name == "GFa" and aut.aps == ("a",) and aut.n_states == 2 and aut.initial == 0
    assert aut.accepting == frozenset({1}) and aut.is_deterministic()
    assert aut.accepts([], [{"a"}, set()]) and not aut.accepts([{"a"}], [set()])


@pytest.mark.parametrize("text", [GFA_GFB_ALIASES, GFA_GFB_IMPLICIT])
def test_generalized_buchi_is_degeneralized(text: str) -> None:
    aut = read_hoa(text)
    assert aut.aps == ("a", "b")
    assert aut.accepts([], [{"a"}, {"b"}]) and aut.accepts([{"a"}], [{"a", "b"}])
    assert not aut.accepts([], [{"a"}]) and not aut.accepts([{"a", "b"}], [{"b"}, set()])


def test_implicit_and_explicit_labels_agree() -> None:
    a, b = read_hoa(GFA_GFB_ALIASES), read_hoa(GFA_GFB_IMPLICIT)
    assert a.n_states == b.n_states and a.accepting == b.accepting and a.succ_table == b.succ_table


def test_transition_based_buchi_is_made_state_based() -> None:
    aut = read_hoa(GFA_TRANSITION_BASED)
    assert aut.accepts([], [{"a"}]) and aut.accepts([set()], [set(), set(), {"a"}])
    assert not aut.accepts([{"a"}], [set()])
    assert aut.n_states == 2 and len(aut.accepting) == 1


def test_state_labels_label_outgoing_edges() -> None:
    aut = read_hoa(STATE_LABELS)
    assert aut.successors(0, set()) == (0, 1) and aut.successors(0, {"a"}) == ()
    assert aut.successors(1, {"a"}) == (0, 1) and aut.successors(1, set()) == ()
    assert aut.accepts([set()], [{"a"}]) and not aut.accepts([], [set()])


def test_several_start_states_get_a_fresh_initial_state() -> None:
    aut = read_hoa(MULTI_START)
    assert aut.aps == ("a", "b") and aut.n_states == 3 and aut.initial == 2
    assert aut.accepting == frozenset({0, 1})  # the fresh initial state is visited once
    assert aut.accepts([], [{"a"}]) and aut.accepts([], [{"b"}])
    assert not aut.accepts([], [{"a"}, {"b"}])


def test_no_start_state_is_the_empty_language() -> None:
    text = 'HOA: v1 States: 1 AP: 0 Acceptance: 1 Inf(0) --BODY-- State: 0 {0} [t] 0 --END--'
    aut = read_hoa(text)
    assert aut.is_empty()


def test_acceptance_f_and_disjunction_of_inf() -> None:
    base = 'HOA: v1 States: 2 Start: 0 AP: 1 "a" Acceptance: {acc} --BODY-- ' \
           'State: 0 {{0}} [0] 0 [!0] 1 State: 1 {{1}} [t] 1 --END--'
    assert read_hoa(base.format(acc="2 f")).is_empty()
    either = read_hoa(base.format(acc="2 Inf(0) | Inf(1)"))
    assert either.accepts([], [{"a"}]) and either.accepts([], [set()])
    only1 = read_hoa(base.format(acc="2 Inf(1)"))
    assert not only1.accepts([], [{"a"}]) and only1.accepts([], [set()])


def test_writer_output_shape() -> None:
    aut = BuchiAutomaton(("a", "b"), 2, 0, frozenset({1}),
                         ((0, TRUE, 0), (0, Atom("a") & Not(Atom("b")), 1), (1, TRUE, 1)), 'say "hi"')
    text = write_hoa(aut)
    lines = text.splitlines()
    assert lines[0] == "HOA: v1" and lines[-1] == "--END--"
    assert 'name: "say \\"hi\\""' in lines
    assert 'AP: 2 "a" "b"' in lines and "acc-name: Buchi" in lines and "Acceptance: 1 Inf(0)" in lines
    assert "properties: trans-labels explicit-labels state-acc complete" in lines  # nondeterministic
    assert "State: 1 {0}" in lines and "[0&!1] 1" in lines and "[t] 0" in lines
    assert read_hoa(text) == aut


def by_state(aut: BuchiAutomaton) -> BuchiAutomaton:
    """The same automaton with its edges grouped by source state, as HOA lists them."""
    edges = tuple(sorted(aut.edges, key=lambda e: e[0]))
    return BuchiAutomaton(aut.aps, aut.n_states, aut.initial, aut.accepting, edges, aut.name)


@settings(max_examples=100)
@given(automata())
def test_round_trip_is_the_identity(aut: BuchiAutomaton) -> None:
    text = aut.to_hoa()
    back = BuchiAutomaton.from_hoa(text)
    assert back == by_state(aut)
    assert from_hoa(text).to_hoa() == text


@given(st.sampled_from([GFA_STATE_BASED, GFA_GFB_ALIASES, GFA_TRANSITION_BASED, STATE_LABELS, MULTI_START]))
def test_read_write_read_preserves_the_automaton(text: str) -> None:
    aut = read_hoa(text)
    assert read_hoa(write_hoa(aut)) == aut


BAD = [
    ("", 1, "expected the header 'HOA: v1'"),
    ("States: 1", 1, "expected the header 'HOA: v1'"),
    ("HOA: v2", 1, "version v1"),
    ('HOA: v1 States: 1 Start: 0 Acceptance: 1 Inf(0)\nState: 0', 2, "'--BODY--'"),
    ("HOA: v1 States: 1 Start: 0 AP: 0\n--BODY-- State: 0 [t] 0 --END--", 2, "'Acceptance:'"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Fin(0) --BODY-- --END--", 1, "Fin(0) is not supported"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 2 Fin(0) & Inf(1) --BODY-- --END--", 1, "Fin(0)"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(!0) --BODY-- --END--", 1, "Inf(!0)"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(1) --BODY-- --END--", 1, "set 1 is out of range"),
    ("HOA: v1 States: 2 Start: 0&1 AP: 0 Acceptance: 1 Inf(0) --BODY-- --END--", 1, "alternating"),
    ("HOA: v1 States: 2 Start: 0 AP: 0 Acceptance: 1 Inf(0) --BODY--\nState: 0 [t] 0&1 --END--", 2,
     "alternating"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(0) --BODY--\nState: 0 [t] 3 --END--", 2,
     "state 3 is out of range"),
    ("HOA: v1 Start: 0 AP: 0 Acceptance: 1 Inf(0) --BODY--\nState: 0 [t] 1 --END--", 2, "never defined"),
    ('HOA: v1 States: 1 Start: 0 AP: 1 "a" Acceptance: 1 Inf(0) --BODY--\nState: 0 [1] 0 --END--', 2,
     "AP number 1 is out of range"),
    ('HOA: v1 States: 1 Start: 0 AP: 1 "a" Alias: @aa 0 Acceptance: 1 Inf(0) --BODY--\nState: 0 [@ab] 0 '
     '--END--', 2, "undefined alias @ab (did you mean '@aa'?)"),
    ('HOA: v1 States: 1 Start: 0 AP: 2 "a" Acceptance: 1 Inf(0) --BODY-- --END--', 1, "announces 2"),
    ('HOA: v1 States: 1 Start: 0 AP: 2 "a" "a" Acceptance: 1 Inf(0) --BODY-- --END--', 1, "more than once"),
    ('HOA: v1 States: 1 Start: 0 AP: 1 "a" Acceptance: 1 Inf(0) --BODY--\nState: 0 0 0 0 --END--', 2,
     "expected exactly 2"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(0) --BODY-- State: 0 State: 0 --END--", 1,
     "defined twice"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(0) --BODY-- State: 0 [t] 0 {3} --END--", 1,
     "mark 3 out of range"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(0) --BODY-- State: 0 [t] 0", 1, "'--END--'"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(0) --BODY-- State: 0 --END--\nHOA: v1", 2,
     "several automata"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(0) --BODY-- State: 0 --ABORT--", 1, "aborted"),
    ("HOA: v1 /* never closed", 1, "unterminated comment"),
    ('HOA: v1 name: "never closed', 1, "unterminated string"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(0) --BODY-- State: 0 [t 0 --END--", 1, "']'"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(0) --BODY-- State: 0 [&] 0 --END--", 1,
     "expected a label"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(0) Fancy: 3 --BODY-- --END--", 1,
     "unsupported header 'Fancy:'"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 1 Inf(0) --BODY-- State: 0 [t] 0 $ --END--", 1,
     "unexpected character '$'"),
    ("HOA: v1 States: 1 Start: 0 AP: 0 Acceptance: 2 (Inf(0)&Inf(1)) | (Inf(0)&Inf(1)) --BODY-- --END--", 1,
     "disjunction of generalized"),
]


@pytest.mark.parametrize(("text", "line", "needle"), BAD)
def test_bad_files_are_rejected_with_line_and_reason(text: str, line: int, needle: str) -> None:
    with pytest.raises(HoaError) as info:
        read_hoa(text)
    err = info.value
    assert needle in str(err), str(err)
    assert err.line == line, str(err)
    assert err.column is not None and err.column >= 1
    assert isinstance(err, InvalidAutomatonError)


def test_error_column_points_at_the_problem() -> None:
    text = ('HOA: v1\nStates: 1\nStart: 0\nAP: 1 "a"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n'
            '  [0 & 7] 0\n--END--\n')
    with pytest.raises(HoaError) as info:
        read_hoa(text)
    assert (info.value.line, info.value.column) == (8, 8)
    assert str(info.value).startswith("HOA line 8, column 8: AP number 7 is out of range")


def _label_of(aut: BuchiAutomaton, src: int, dst: int) -> Formula:
    return next(g for s, g, d in aut.edges if (s, d) == (src, dst))


def test_labels_with_precedence_and_parentheses() -> None:
    text = ('HOA: v1 States: 1 Start: 0 AP: 3 "a" "b" "c" Acceptance: 1 Inf(0) --BODY-- State: 0 {0} '
            '[!0 | 1 & (2 | f)] 0 --END--')
    aut = read_hoa(text)
    for code in range(8):
        a, b, c = (code >> 0) & 1, (code >> 1) & 1, (code >> 2) & 1
        assert bool(aut.successors(0, code)) == bool((not a) or (b and c))
