"""The LP (HiGHS through highspy) and the visibility graph's Dijkstra, against scipy's.

Both replace scipy calls on the path of ``uavplan plan`` (issue 21); scipy's
``linprog(method="highs")`` and ``csgraph.dijkstra`` are the references, on random
problems of the sizes the planner poses and on hand-made ones.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra

from planner_core.search.graph import shortest_path
from planner_core.search.lp import solve_lp


def test_lp_by_hand() -> None:
    # min -x - y  s.t.  x + 2y <= 4,  3x + y <= 6,  0 <= x, y: the vertex (1.6, 1.2)
    sol = solve_lp(
        np.array([-1.0, -1.0]),
        np.array([0, 0, 1, 1]),
        np.array([0, 1, 0, 1]),
        np.array([1.0, 2.0, 3.0, 1.0]),
        np.array([4.0, 6.0]),
        np.zeros(2),
        np.full(2, np.inf),
    )
    assert sol.optimal and sol.status == "optimal"
    np.testing.assert_allclose(sol.x, [1.6, 1.2], atol=1e-9)
    # x >= 5 (as -x <= -5) and x <= 1: infeasible, no x
    bad = solve_lp(
        np.ones(1), np.zeros(1), np.zeros(1), -np.ones(1), np.array([-5.0]), np.zeros(1), np.ones(1)
    )
    assert not bad.optimal and bad.x is None and bad.status != "optimal"


@pytest.mark.parametrize("seed", range(4))
def test_lp_matches_scipys_highs(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(50):
        n, m = int(rng.integers(2, 30)), int(rng.integers(1, 60))
        flat = rng.choice(n * m, size=int(rng.integers(1, n * m)), replace=False)
        r, c = flat // n, flat % n
        v = rng.normal(size=flat.size)
        x0 = rng.normal(size=n)
        a = coo_matrix((v, (r, c)), shape=(m, n)).tocsr()
        b = a @ x0 + rng.uniform(0.0, 1.0, m)
        lo = np.where(rng.random(n) < 0.7, x0 - rng.uniform(0.0, 3.0, n), -np.inf)
        hi = np.where(rng.random(n) < 0.7, x0 + rng.uniform(0.0, 3.0, n), np.inf)
        cost = rng.normal(size=n)
        ref = linprog(cost, A_ub=a, b_ub=b, bounds=list(zip(lo, hi, strict=True)), method="highs")
        ours = solve_lp(cost, r, c, v, b, lo, hi)
        assert ours.optimal == (ref.status == 0)  # unbounded ones too
        if ours.optimal:
            assert ours.x is not None
            assert abs(cost @ ours.x - ref.fun) <= 1e-9 * max(1.0, abs(ref.fun))
            assert np.all(a @ ours.x <= b + 1e-7)
            assert np.all((ours.x >= lo - 1e-9) & (ours.x <= hi + 1e-9))


def test_shortest_path_by_hand() -> None:
    # 0 -> 1 directly (10) or 0 -> 2 -> 3 -> 1 (1 + 2 + 3); 4 unreachable; edges sorted
    edges = {(0, 1): 10.0, (0, 2): 1.0, (2, 3): 2.0, (3, 1): 3.0, (4, 1): 0.5}
    n = 5
    key = np.array(sorted(u * n + v for u, v in edges), dtype=np.int64)
    w = np.array([edges[(int(k) // n, int(k) % n)] for k in key])
    assert shortest_path(n, key, w, 0, 1) == [0, 2, 3, 1]
    assert shortest_path(n, key, w, 0, 4) is None
    assert shortest_path(n, key, w, 2, 2) == [2]


@pytest.mark.parametrize("seed", range(4))
def test_shortest_path_matches_scipys_dijkstra(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(100):
        n = int(rng.integers(2, 80))
        key = np.unique(rng.integers(0, n * n, int(rng.integers(0, 4 * n)))).astype(np.int64)
        w = rng.uniform(1e-3, 10.0, key.size)
        graph = csr_matrix((w, (key // n, key % n)), shape=(n, n))
        dist = dijkstra(graph, directed=True, indices=0)
        path = shortest_path(n, key, w, 0, n - 1)
        if not np.isfinite(dist[n - 1]):
            assert path is None
            continue
        assert path is not None and path[0] == 0 and path[-1] == n - 1
        hops = np.array(path[:-1], dtype=np.int64) * n + np.array(path[1:])
        e = np.searchsorted(key, hops)
        assert np.array_equal(key[e], hops)  # every hop is an edge
        assert abs(w[e].sum() - dist[n - 1]) <= 1e-12 * max(1.0, dist[n - 1])
