"""Shaping theory by exact SMDP solving: potential shaping keeps optimal policies, the paper's may not.

The solver here (exact policy iteration with linear solves) is test code on purpose: it is an independent
opinion on what the optimal Q-values of a small SMDP are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ltlrl.learning.shaping import NoShaping, PaperShaping, PotentialShaping, Shaping

# ---------------------------------------------------------------------------------------------------------
# an exact SMDP solver


@dataclass(frozen=True)
class SMDP:
    """P[s, a, s'] probabilities, R[s, a] expected reward, K[s, a, s'] >= 1 durations, terminal states."""

    P: np.ndarray
    R: np.ndarray
    K: np.ndarray
    gamma: float
    terminal: np.ndarray  # bool[S]; V = 0 there, the episode ends on arrival

    @property
    def n_states(self) -> int:
        return self.P.shape[0]


def q_star(m: SMDP, *, extra: np.ndarray | None = None) -> np.ndarray:
    """Optimal Q of ``m`` with ``extra[s, a, s']`` added to the reward of each transition (exact PI).

    Q(s, a) = R(s, a) + sum_s' P(s, a, s') (extra(s, a, s') + gamma**K(s, a, s') V(s')), V(terminal) = 0.
    """
    S = m.n_states
    rows = np.arange(S)
    D = m.gamma ** m.K.astype(float)
    R = m.R + (0.0 if extra is None else np.einsum("ijk,ijk->ij", m.P, extra))
    alive = (~m.terminal).astype(float)
    pi = np.zeros(S, dtype=int)
    for _ in range(500):
        M = m.P[rows, pi] * D[rows, pi] * alive[None, :]
        M[m.terminal] = 0.0
        r = np.where(m.terminal, 0.0, R[rows, pi])
        V = np.linalg.solve(np.eye(S) - M, r)
        Q = R + np.einsum("ijk,ijk,k->ij", m.P, D, V * alive)
        best = Q.argmax(axis=1)
        better = Q[rows, best] > Q[rows, pi] + 1e-11 * (1.0 + np.abs(Q).max())
        if not better.any():
            return Q
        pi = np.where(better, best, pi)
    raise AssertionError("policy iteration did not converge")


def optimal_sets(Q: np.ndarray, tol: float = 1e-7) -> list[frozenset[int]]:
    """The optimal actions of each state, up to ties within ``tol``."""
    return [frozenset(np.flatnonzero(row >= row.max() - tol).tolist()) for row in Q]


def shaping_extra(m: SMDP, shaping: Shaping) -> np.ndarray:
    """The shaping reward of every transition (s, a, s'), computed by the library's vectorized call."""
    S, A, _ = m.P.shape
    s, _a, s2 = np.meshgrid(np.arange(S), np.arange(A), np.arange(S), indexing="ij")
    return shaping.rewards(s, s2, m.K)


# ---------------------------------------------------------------------------------------------------------
# random small SMDPs


@st.composite
def smdps(draw: st.DrawFn, *, max_k: int = 4) -> SMDP:
    """Random small SMDPs: sparse random transitions, rewards, durations 1..max_k, some terminal states.

    Hypothesis draws the shape (and shrinks it); the numbers come from a numpy generator it seeds, which
    is much faster than drawing every entry and still reproducible from the printed example.
    """
    n = draw(st.integers(2, 6))
    n_actions = draw(st.integers(1, 4))
    gamma = draw(st.floats(0.05, 0.95))
    density = draw(st.sampled_from([0.0, 0.3, 0.6, 1.0]))  # 0: one successor per (s, a)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    terminal = rng.random(n) < draw(st.sampled_from([0.0, 0.3]))
    terminal[0] = False  # at least one state where decisions matter
    support = rng.random((n, n_actions, n)) < density
    support[np.arange(n)[:, None], np.arange(n_actions)[None, :], rng.integers(0, n, (n, n_actions))] = True
    P = np.where(support, rng.uniform(0.1, 1.0, (n, n_actions, n)), 0.0)
    P /= P.sum(axis=2, keepdims=True)
    K = rng.integers(1, max_k + 1, (n, n_actions, n))
    R = np.round(rng.uniform(-10.0, 10.0, (n, n_actions)), draw(st.sampled_from([0, 6])))  # 0: ties
    return SMDP(P=P, R=R, K=K, gamma=gamma, terminal=terminal)


potentials = st.lists(st.floats(-50.0, 50.0), min_size=6, max_size=6)


@given(m=smdps(), phi=potentials)
def test_potential_shaping_keeps_q_up_to_minus_phi(m: SMDP, phi: list[float]) -> None:
    n = m.n_states
    dead = frozenset(np.flatnonzero(m.terminal).tolist())
    shaping = PotentialShaping(potential=tuple(phi[:n]), gamma=m.gamma, dead=dead)
    Q = q_star(m)
    Qs = q_star(m, extra=shaping_extra(m, shaping))
    alive = ~m.terminal
    np.testing.assert_allclose(Qs[alive], Q[alive] - shaping.phi[alive, None], atol=1e-6, rtol=0)
    assert [optimal_sets(Qs)[s] for s in np.flatnonzero(alive)] == \
           [optimal_sets(Q)[s] for s in np.flatnonzero(alive)]


@settings(max_examples=60)
@given(m=smdps(max_k=1), phi=potentials)
def test_potential_shaping_invariance_on_plain_mdps(m: SMDP, phi: list[float]) -> None:
    """The k = 1 special case: the original theorem of Ng, Harada & Russell."""
    shaping = PotentialShaping(potential=tuple(phi[:m.n_states]), gamma=m.gamma,
                               dead=frozenset(np.flatnonzero(m.terminal).tolist()))
    Q, Qs = q_star(m), q_star(m, extra=shaping_extra(m, shaping))
    alive = ~m.terminal
    np.testing.assert_allclose(Qs[alive], Q[alive] - shaping.phi[alive, None], atol=1e-6, rtol=0)


@settings(max_examples=30)
@given(m=smdps())
def test_no_shaping_changes_nothing(m: SMDP) -> None:
    np.testing.assert_array_equal(q_star(m, extra=shaping_extra(m, NoShaping())), q_star(m))


def test_terminal_potential_must_be_zero() -> None:
    """Why dead/terminal states get Phi = 0: a nonzero terminal potential can flip the optimal action."""
    # s0: action 0 -> terminal s1 with reward 1; action 1 -> terminal s2 with reward 0.
    P = np.zeros((3, 2, 3))
    P[0, 0, 1] = P[0, 1, 2] = 1.0
    P[1:, :, 1:] = np.eye(2)[:, None, :]  # terminal states loop (never used: V = 0 there)
    m = SMDP(P=P, R=np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]]), K=np.ones((3, 2, 3), dtype=np.int64),
             gamma=0.9, terminal=np.array([False, True, True]))
    phi = (0.0, 0.0, 10.0)
    right = PotentialShaping(potential=phi, gamma=0.9, dead=frozenset({1, 2}))  # Phi(terminal) := 0
    wrong = PotentialShaping(potential=phi, gamma=0.9)  # Phi(s2) = 10 leaks into the reward
    assert optimal_sets(q_star(m))[0] == {0}
    assert optimal_sets(q_star(m, extra=shaping_extra(m, right)))[0] == {0}
    assert optimal_sets(q_star(m, extra=shaping_extra(m, wrong)))[0] == {1}


# ---------------------------------------------------------------------------------------------------------
# the paper's reward can change the optimal policy: GF a & GF b on a corridor  a . . b

#: Deterministic automaton of GF a & GF b: 0 waits for a, 1 waits for b, 2 (accepting) has just seen b.
LEVELS = (0, 1, 2)
ACCEPT_REWARD, STEP_COST, SCALE = 1.0, -0.01, 50.0
MOVES = (-1, 0, +1)  # left, stay, right


def _delta(q: int, cell: int, n_cells: int) -> int:
    at_a, at_b = cell == 0, cell == n_cells - 1
    if q == 1:
        return 2 if at_b else 1
    return 1 if at_a else 0


def corridor_product(gap: int, gamma: float) -> tuple[SMDP, np.ndarray, np.ndarray]:
    """The product MDP of the corridor ``a``, ``gap`` empty cells, ``b`` with the automaton of GF a & GF b.

    Returns the MDP (reward: ACCEPT_REWARD on arrival in the accepting state, STEP_COST per step) and the
    automaton states q[x], q'[x, a] of each product state and transition (for the shaping).
    """
    n_cells = gap + 2
    n = 3 * n_cells  # product state x = 3 * cell + q
    P = np.zeros((n, 3, n))
    R = np.zeros((n, 3))
    q_of = np.arange(n) % 3
    q_next = np.zeros((n, 3), dtype=np.int64)
    for x in range(n):
        cell, q = divmod(x, 3)
        for a, d in enumerate(MOVES):
            cell2 = min(max(cell + d, 0), n_cells - 1)
            q2 = _delta(q, cell2, n_cells)
            P[x, a, 3 * cell2 + q2] = 1.0
            R[x, a] = STEP_COST + (ACCEPT_REWARD if q2 == 2 else 0.0)
            q_next[x, a] = q2
    m = SMDP(P=P, R=R, K=np.ones((n, 3, n), dtype=np.int64), gamma=gamma, terminal=np.zeros(n, bool))
    return m, q_of, q_next


def shaped_q(gap: int, gamma: float, shaping: Shaping) -> np.ndarray:
    m, q_of, q_next = corridor_product(gap, gamma)
    f = shaping.rewards(q_of[:, None], q_next)  # deterministic: the reward of (x, a) is that of its arrival
    return q_star(m, extra=m.P * f[:, :, None])


def acceptances(Q: np.ndarray, gap: int, *, steps: int = 200) -> int:
    """How often the greedy policy from (cell 1, q 0) visits the accepting state in steps 100..199."""
    n_cells = gap + 2
    cell, q, count = 1, 0, 0
    for t in range(steps):
        cell = min(max(cell + MOVES[int(Q[3 * cell + q].argmax())], 0), n_cells - 1)
        q = _delta(q, cell, n_cells)
        count += t >= steps // 2 and q == 2
    return count


def shapings(gamma: float) -> dict[str, Shaping]:
    return {"none": NoShaping(),
            "paper": PaperShaping(levels=LEVELS, scale=SCALE),
            "potential": PotentialShaping(potential=tuple(SCALE * v for v in LEVELS), gamma=gamma)}


def test_search_finds_where_the_paper_reward_changes_the_policy() -> None:
    found = None
    for gap in range(1, 5):
        for gamma in np.round(np.arange(0.30, 0.96, 0.05), 2):
            qs = {k: shaped_q(gap, float(gamma), s) for k, s in shapings(float(gamma)).items()}
            # potential shaping never changes the optimal actions (up to ties) nor the behaviour
            assert optimal_sets(qs["potential"]) == optimal_sets(qs["none"])
            assert acceptances(qs["potential"], gap) == acceptances(qs["none"], gap) > 0
            if found is None and optimal_sets(qs["paper"]) != optimal_sets(qs["none"]):
                found = (gap, float(gamma), acceptances(qs["paper"], gap))
    # the smallest counterexample: corridor a . . b, from gamma = 0.65 on, and it loiters for good
    assert found == (2, 0.65, 0)


def test_documented_counterexample_numbers() -> None:
    """The numbers quoted in docs/shaping.md (corridor a . . b, gamma = 0.9 as in the paper)."""
    gap, gamma = 2, 0.9
    qs = {k: shaped_q(gap, gamma, s) for k, s in shapings(gamma).items()}
    x = 3 * 2 + 1  # next to b, waiting for b
    _left, stay, right = qs["paper"][x]
    assert stay == pytest.approx((SCALE + STEP_COST) / (1 - gamma))  # 499.9: loiter at level 1 forever
    assert right == pytest.approx(465.4, abs=0.05) and stay > right
    assert qs["none"][x].argmax() == 2 and qs["none"][x][2] == pytest.approx(2.034, abs=5e-4)
    np.testing.assert_allclose(qs["potential"][x], qs["none"][x] - SCALE * 1)
    assert acceptances(qs["paper"], gap) == 0 and acceptances(qs["none"], gap) > 0


def _threshold(gap: int) -> float:
    lo, hi = 0.3, 0.9
    for _ in range(30):
        mid = (lo + hi) / 2
        if acceptances(shaped_q(gap, mid, PaperShaping(levels=LEVELS, scale=SCALE)), gap) == 0:
            hi = mid
        else:
            lo = mid
    return hi


def test_loitering_threshold_in_gamma() -> None:
    """Below about gamma = 0.627 (gap 2) the paper's reward still cycles; above it the agent loiters."""
    assert _threshold(2) == pytest.approx(0.627, abs=1e-3)
    assert _threshold(3) == pytest.approx(0.550, abs=1e-3)


def test_paper_reward_ignores_option_durations() -> None:
    """SMDP version: an option of k = 10 steps into level 2 versus 'stay' (k = 1) at level 1.

    The paper's reward pays 50 per *transition*, so ten one-step stays earn ten times what the one
    ten-step option earns; potential shaping with gamma**k keeps the unshaped choice.
    """
    # states: 0 = level 1 (stay: k=1 back to 0; go: k=10 to 1), 1 = level 2, absorbing with reward 1/step
    k = 10
    P = np.zeros((2, 2, 2))
    P[0, 0, 0] = P[0, 1, 1] = P[1, 0, 1] = P[1, 1, 1] = 1.0
    K = np.ones((2, 2, 2), dtype=np.int64)
    K[0, 1, 1] = k
    R = np.array([[0.0, 0.0], [1.0, 1.0]])
    levels = (1, 2)
    for gamma, paper_choice in ((0.5, 1), (0.9, 0), (0.99, 1)):
        m = SMDP(P=P, R=R, K=K, gamma=gamma, terminal=np.zeros(2, bool))
        assert optimal_sets(q_star(m))[0] == {1}
        paper = q_star(m, extra=shaping_extra(m, PaperShaping(levels=levels, scale=SCALE)))
        assert optimal_sets(paper)[0] == {paper_choice}
        pot = PotentialShaping(potential=tuple(SCALE * v for v in levels), gamma=gamma)
        assert optimal_sets(q_star(m, extra=shaping_extra(m, pot)))[0] == {1}


def _detour(gamma: float) -> SMDP:
    """From s: 'via a' passes 3 level-1 states before acceptance (4 steps); 'via c' 2 level-0 ones (3 steps).

    States: 0 = s (level 0); 1, 2, 3 = via a (level 1); 4, 5 = via c (level 0); 6 = accepting (level 2,
    absorbing, +1 per arrival). Levels never decrease along edges, as with ``progress_levels``.
    """
    succ = {0: (1, 4), 1: (2, 2), 2: (3, 3), 3: (6, 6), 4: (5, 5), 5: (6, 6), 6: (6, 6)}
    P = np.zeros((7, 2, 7))
    R = np.zeros((7, 2))
    for s, nxt in succ.items():
        for a, s2 in enumerate(nxt):
            P[s, a, s2] = 1.0
            R[s, a] = STEP_COST + (ACCEPT_REWARD if s2 == 6 else 0.0)
    return SMDP(P=P, R=R, K=np.ones((7, 2, 7), dtype=np.int64), gamma=gamma, terminal=np.zeros(7, bool))


DETOUR_LEVELS = (0, 1, 1, 1, 0, 0, 2)


@pytest.mark.parametrize("gamma", [0.5, 0.9, 0.99])
def test_paper_reward_pays_for_a_detour_through_partial_progress(gamma: float) -> None:
    """Even with monotone levels the paper's reward prefers the slower route: it pays per level held."""
    m = _detour(gamma)
    assert optimal_sets(q_star(m))[0] == {1}  # via c reaches acceptance a step sooner
    paper = q_star(m, extra=shaping_extra(m, PaperShaping(levels=DETOUR_LEVELS, scale=SCALE)))
    assert optimal_sets(paper)[0] == {0}  # via a: 50 + 50 + 50 early beat 100 one step sooner
    pot = PotentialShaping(potential=tuple(SCALE * v for v in DETOUR_LEVELS), gamma=gamma)
    assert optimal_sets(q_star(m, extra=shaping_extra(m, pot)))[0] == {1}
