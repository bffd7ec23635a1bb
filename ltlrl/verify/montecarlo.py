"""An automaton-free opinion on P(φ): simulate the induced Markov chain and decide each run's lasso word.

The chain is finite, so a sampled run enters a bottom strongly connected component (BSCC) after finitely
many steps, and from there visits every state and edge of it again and again. Each sample runs until it
enters a BSCC at some node ``e``, then walks on at random for a while inside it and returns to ``e`` by a
shortest path: the run's word is taken to be the lasso ``prefix · cycle^ω`` of that walk, which
:func:`ltlrl.ltl.evaluate` decides from the semantics. A long random cycle of a BSCC shows the formula
the same behaviour as the infinite run (almost surely, as the walk grows), so the fraction of satisfying
samples estimates P(φ); :func:`wilson_interval` gives its confidence interval. A run that stops (the policy
cannot go on) counts as failing, as in :mod:`ltlrl.verify.probability`.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from ltlrl.envs.world import make_rng
from ltlrl.ltl import Formula, evaluate
from ltlrl.verify.induced import InducedSystem

__all__ = ["MonteCarlo", "monte_carlo_probability", "wilson_interval"]

#: z of a two-sided 99.9 % normal interval.
Z_999 = 3.2905267314919255


@dataclass(frozen=True)
class MonteCarlo:
    """``successes`` of ``samples`` runs satisfied the formula; ``low, high`` its confidence interval."""

    samples: int
    successes: int
    low: float
    high: float
    confidence: float

    @property
    def estimate(self) -> float:
        """The fraction of satisfying runs."""
        return self.successes / self.samples

    def contains(self, p: float) -> bool:
        """Whether ``p`` lies in the interval."""
        return self.low <= p <= self.high


def wilson_interval(successes: int, n: int, z: float = Z_999) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (sound at 0 and 1, unlike the normal one).

    Examples
    --------
    >>> lo, hi = wilson_interval(0, 1000)
    >>> lo == 0.0 and 0 < hi < 0.011
    True
    """
    if n <= 0:
        raise ValueError(f"need at least one sample, got {n}")
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


def monte_carlo_probability(
    system: InducedSystem,
    formula: Formula,
    *,
    samples: int = 2000,
    seed: int | np.random.Generator | None = 0,
    walk: int | None = None,
) -> MonteCarlo:
    """Estimate P(a run of ``system`` satisfies ``formula``) from ``samples`` simulated lassos.

    Parameters
    ----------
    system : InducedSystem
        The induced chain (``build_induced``).
    formula : Formula
        Any LTL formula over the scenario's propositions.
    samples : int
        Number of simulated runs.
    seed : int, Generator or None
        Randomness (one generator, made here).
    walk : int, optional
        Steps of the random walk inside the bottom component before the lasso is closed (default: twice
        its number of edges plus 16).
    """
    rng = make_rng(seed)
    n = system.n_states
    succ = system.succ
    rows = [w for s in succ for w, _b, _p in s]
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum([len(s) for s in succ], out=ptr[1:])
    adj = sp.csr_matrix((np.ones(len(rows)), np.array(rows, dtype=np.int64), ptr), shape=(n, n))
    _nc, comp = csgraph.connected_components(adj, directed=True, connection="strong")
    bottom = np.ones(int(comp.max()) + 1 if n else 0, dtype=bool)
    for v, s in enumerate(succ):
        for w, _b, _p in s:
            if comp[w] != comp[v]:
                bottom[comp[v]] = False
    edges = np.zeros(len(bottom), dtype=np.int64)
    for v, s in enumerate(succ):
        edges[comp[v]] += len(s)
    world = system.world
    label = world.label_set
    cum = [np.cumsum([p for _w, _b, p in s]) for s in succ]
    back: dict[int, dict[int, tuple[int, int]]] = {}  # per entry node: BFS parents towards it

    def step(v: int) -> tuple[int, int]:
        k = int(np.searchsorted(cum[v], rng.random() * cum[v][-1], side="right"))
        w, bits, _p = succ[v][min(k, len(succ[v]) - 1)]
        return w, bits

    def home(e: int) -> dict[int, tuple[int, int]]:
        """For every node of e's component: its next node and letter on a shortest path to e."""
        got = back.get(e)
        if got is None:
            c = comp[e]
            pred: dict[int, list[tuple[int, int]]] = {}
            for v, s in enumerate(succ):
                if comp[v] == c:
                    for w, b, _p in s:
                        pred.setdefault(w, []).append((v, b))
            got = {e: (-1, 0)}
            queue = deque([e])
            while queue:
                x = queue.popleft()
                for v, b in pred.get(x, ()):
                    if v not in got:
                        got[v] = (x, b)
                        queue.append(v)
            back[e] = got
        return got

    wins = 0
    for _ in range(samples):
        v = 0
        word = [system.init_label]
        dead = False
        while not bottom[comp[v]]:
            if not succ[v]:
                dead = True
                break
            v, bits = step(v)
            word.append(bits)
        if dead or not succ[v]:
            continue  # the run stops: it fails
        e = v
        cycle: list[int] = []
        for _k in range(walk if walk is not None else 16 + 2 * int(edges[comp[e]])):
            v, bits = step(v)
            cycle.append(bits)
        to = home(e)
        while v != e or not cycle:
            nxt, bits = to[v] if v != e else step(v)
            v = nxt
            cycle.append(bits)
        if evaluate(formula, [label(b) for b in word], [label(b) for b in cycle]):
            wins += 1
    low, high = wilson_interval(wins, samples)
    return MonteCarlo(samples, wins, low, high, 0.999)
