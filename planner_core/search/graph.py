"""Dijkstra's shortest path on a small directed graph given as sorted edge keys.

The visibility graph of :mod:`planner_core.search.visibility` has a few hundred
nodes and a few thousand edges: a binary heap in Python finds its path in a few
milliseconds, and spares a ``uavplan plan`` process the import of ``scipy.sparse``
(about 0.15 s, issue 21).
"""

from __future__ import annotations

import heapq

import numpy as np


def shortest_path(
    n_nodes: int, key: np.ndarray, weight: np.ndarray, source: int, target: int
) -> list[int] | None:
    """The nodes of a shortest path from ``source`` to ``target``, or None if there is none.

    Edge ``k`` goes from ``key[k] // n_nodes`` to ``key[k] % n_nodes`` with length
    ``weight[k] >= 0``; ``key`` is sorted ascending (row by row, as a CSR matrix).
    """
    tails = key // n_nodes
    start = np.searchsorted(tails, np.arange(n_nodes + 1)).tolist()
    heads = (key % n_nodes).tolist()
    w = np.asarray(weight, dtype=float).tolist()
    dist = [float("inf")] * n_nodes
    pred = [-1] * n_nodes
    done = [False] * n_nodes
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, u = heapq.heappop(heap)
        if done[u]:
            continue
        if u == target:
            break
        done[u] = True
        for k in range(start[u], start[u + 1]):
            v = heads[k]
            nd = d + w[k]
            if nd < dist[v]:
                dist[v] = nd
                pred[v] = u
                heapq.heappush(heap, (nd, v))
    if dist[target] == float("inf"):
        return None
    walk = [target]
    while walk[-1] != source:
        walk.append(pred[walk[-1]])
    return walk[::-1]
