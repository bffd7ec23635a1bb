"""Graph algorithms of the verifier over integer adjacency lists: Tarjan SCCs, BFS, shortest lassos."""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Iterable, Sequence

from ltlrl._graphs import scc_ids

__all__ = ["accepting_components", "best_lasso", "bfs", "components", "path_to", "scc_ids", "shortest_cycle"]


#: Above this many nodes the strongly connected components come from scipy (same partition, compiled).
SCIPY_SCC_MIN = 20_000


def components(adj: Sequence[Sequence[int]], *, scipy_min: int | None = None) -> Sequence[int]:
    """A component id per node (only the partition matters to the callers): Tarjan's loop
    (:func:`scc_ids`) on small graphs, ``scipy.sparse.csgraph.connected_components(connection="strong")``
    from ``scipy_min`` nodes on (default :data:`SCIPY_SCC_MIN`); a test checks both partitions agree."""
    n = len(adj)
    if n < (SCIPY_SCC_MIN if scipy_min is None else scipy_min):
        return scc_ids(adj)
    import numpy as np
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    deg = np.fromiter(map(len, adj), dtype=np.int64, count=n)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(deg, out=indptr[1:])
    indices = np.fromiter(itertools.chain.from_iterable(adj), dtype=np.int64, count=int(indptr[-1]))
    graph = csr_matrix((np.ones(len(indices), dtype=np.int8), indices, indptr), shape=(n, n))
    _n, labels = connected_components(graph, directed=True, connection="strong")
    out: list[int] = labels.tolist()
    return out


def accepting_components(
    adj: Sequence[Sequence[int]], comp: Sequence[int], accepting: Iterable[int]
) -> set[int]:
    """Ids of the non-trivial components (with at least one internal edge) holding an accepting node."""
    acc_comps = {comp[v] for v in accepting}
    good = set()
    for v, succ in enumerate(adj):
        c = comp[v]
        if c in acc_comps and c not in good:
            for w in succ:
                if comp[w] == c:
                    good.add(c)
                    break
    return good


def bfs(adj: Sequence[Sequence[int]], sources: Iterable[int]) -> tuple[dict[int, int], dict[int, int]]:
    """Breadth-first distances and parents from a set of source nodes."""
    dist: dict[int, int] = {}
    parent: dict[int, int] = {}
    queue: deque[int] = deque()
    for s in sources:
        if s not in dist:
            dist[s] = 0
            queue.append(s)
    while queue:
        v = queue.popleft()
        d = dist[v] + 1
        for w in adj[v]:
            if w not in dist:
                dist[w] = d
                parent[w] = v
                queue.append(w)
    return dist, parent


def path_to(parent: dict[int, int], v: int) -> list[int]:
    """The BFS-tree path from a source to ``v`` (both included)."""
    out = [v]
    while out[-1] in parent:
        out.append(parent[out[-1]])
    return out[::-1]


def shortest_cycle(adj: Sequence[Sequence[int]], v: int, comp: Sequence[int]) -> list[int] | None:
    """Nodes ``[v, x1, ..., xk]`` of a shortest cycle ``v -> x1 -> ... -> xk -> v`` (None if none)."""
    c = comp[v]
    parent: dict[int, int] = {}
    seen = {v}
    queue = deque([v])
    while queue:
        x = queue.popleft()
        for w in adj[x]:
            if w == v:
                path = [x]
                while path[-1] != v:
                    path.append(parent[path[-1]])
                return path[::-1]
            if w not in seen and comp[w] == c:
                seen.add(w)
                parent[w] = x
                queue.append(w)
    return None


def best_lasso(
    adj: Sequence[Sequence[int]],
    sources: Sequence[int],
    accepting: Sequence[bool],
    *,
    max_candidates: int = 4096,
) -> tuple[list[int], list[int]] | None:
    """A lasso ``(path, cycle)`` minimising ``len(path) - 1 + len(cycle)`` (ties: shorter cycle).

    ``path`` runs from a source to an accepting node ``a`` lying on a cycle (``path[-1] == a``) and
    ``cycle`` lists the cycle's nodes starting at ``a``. The minimum is exact when at most
    ``max_candidates`` accepting nodes need a look (candidates are visited by distance, with pruning);
    beyond that the best lasso found so far is returned. None when no accepting node lies on a cycle.

    Examples
    --------
    >>> best_lasso([[1], [2], [1]], [0], [False, False, True])
    ([0, 1, 2], [2, 1])
    """
    if not any(accepting):
        return None
    comp = components(adj)
    good = accepting_components(adj, comp, [v for v, a in enumerate(accepting) if a])
    if not good:
        return None
    dist, parent = bfs(adj, sources)
    cands = sorted((d, v) for v, d in dist.items() if accepting[v] and comp[v] in good)
    best: tuple[int, int, int, list[int]] | None = None
    for k, (d, v) in enumerate(cands):
        if best is not None and (d + 1 > best[0] or k >= max_candidates):
            break
        cyc = shortest_cycle(adj, v, comp)
        if cyc is None:  # pragma: no cover - v is in a non-trivial SCC
            continue
        key = (d + len(cyc), len(cyc))
        if best is None or key < (best[0], best[1]):
            best = (key[0], key[1], v, cyc)
    if best is None:  # pragma: no cover
        return None
    return path_to(parent, best[2]), best[3]
