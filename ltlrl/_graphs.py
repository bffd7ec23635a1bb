"""Small graph algorithms over adjacency lists of ints, shared by the automata, planner and verifier."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

__all__ = ["scc_ids"]


def scc_ids(graph: Sequence[Sequence[int]]) -> list[int]:
    """Tarjan's algorithm (iterative): a component id per node, ids in reverse topological order.

    Examples
    --------
    >>> ids = scc_ids([[1], [0, 2], [2]])
    >>> ids[0] == ids[1] != ids[2]
    True

    References
    ----------
    R. Tarjan, "Depth-first search and linear graph algorithms", SIAM J. Comput. 1(2), 1972.
    """
    n = len(graph)
    index = [-1] * n
    low = [0] * n
    comp = [-1] * n
    on_stack = [False] * n
    stack: list[int] = []
    counter = 0
    n_comp = 0
    for root in range(n):
        if index[root] != -1:
            continue
        # one frame per node on the DFS path: the node and the iterator over its successors left to visit
        work: list[tuple[int, Iterator[int]]] = [(root, iter(graph[root]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        while work:
            v, succ = work[-1]
            for w in succ:
                if index[w] == -1:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack[w] = True
                    work.append((w, iter(graph[w])))
                    break
                if on_stack[w] and index[w] < low[v]:
                    low[v] = index[w]
            else:
                work.pop()
                if work:
                    u = work[-1][0]
                    if low[v] < low[u]:
                        low[u] = low[v]
                if low[v] == index[v]:
                    while True:
                        w = stack.pop()
                        on_stack[w] = False
                        comp[w] = n_comp
                        if w == v:
                            break
                    n_comp += 1
    return comp
