"""Compiled (numba) forms of MFO's spiral step, bit for bit the numpy functions of ``mfo``.

The pure functions of :mod:`planner_core.search.optimizers.mfo` stay the reference
(the paper-facing definitions); the optimizers call these kernels instead because
they do the same floating-point operations, in the same order, in one pass over the
data instead of one numpy call per operation:

* :func:`spiral_factors` is ``spiral_factor(spiral_t(a, r), b)`` (with its
  ``cos_2pi``) for a block of draws;
* :func:`spiral_move` is ``spiral_update`` followed by ``clip_to_bounds``;
* :func:`merge_by_cost` is ``MothFlameState.merge`` followed by ``State.offer`` of
  the best flame under :class:`~planner_core.search.optimizers.ranking.CostRanking`
  (a stable sort of the costs, NaN last, as numpy's ``argsort(kind="stable")``).

Bit for bit means: no ``fastmath`` and no contraction of a multiply and an add into
one fused multiply-add (numba emits neither without ``fastmath``), and the
transcendental functions are the same libm calls numpy makes (``math.sin`` and
``math.exp`` compile to calls of the C library's ``sin`` and ``exp``, as numpy's
float64 loops do here). ``tests/test_spiral_kernels.py`` pins the equality on random
and edge-case inputs.
"""

from __future__ import annotations

import math

import numpy as np

from planner_core.model.jit import kernel

#: ``2*pi`` as numpy's ``cos_2pi`` computes it (``2.0 * np.pi``).
TWO_PI = 2.0 * math.pi


def _spiral_factors_py(r: np.ndarray, a: np.ndarray, b: float) -> None:
    """Overwrite the draws ``r`` (shape (R*K, N*n_var), row ``q*K + k``) with spiral factors.

    Element ``r[q*K + k, e]`` becomes ``exp(b*t)*cos_2pi(t)`` with
    ``t = (a[k] - 1)*r + 1``, computed as ``spiral_t``, ``cos_2pi`` and
    ``spiral_factor`` do (``b*t`` only when ``b != 1``, as ``spiral_factor`` skips it).
    Each row is done in three loops (the arguments, the sines, the exponentials and
    the products): the two libm functions called alternately measured 1.4x slower.
    """
    rows, m = r.shape
    block = a.shape[0]
    scale = b != 1.0
    arg = np.empty(m)
    for row in range(rows):
        am1 = a[row % block] - 1.0
        x = r[row]
        for e in range(m):
            t = am1 * x[e]
            t += 1.0
            v = t - np.rint(t)
            v = abs(v)
            v = 0.25 - v
            v *= TWO_PI
            arg[e] = v
            x[e] = t * b if scale else t
        for e in range(m):
            arg[e] = math.sin(arg[e])
        for e in range(m):
            x[e] = arg[e] * math.exp(x[e])


def _spiral_move_py(
    pool: np.ndarray,
    n: int,
    flame_no: int,
    factors: np.ndarray,
    k: int,
    lb: np.ndarray,
    ub: np.ndarray,
) -> None:
    """Move the moths in place: ``spiral_update`` with ``factors[:, k]``, then the clip.

    ``pool`` (R, 2n, n_var) holds the moths in rows ``[0, n)`` and the flames in
    ``[n, 2n)`` (``MothFlameState.pool``); ``factors`` (R, K, n, n_var) is the
    block of spiral factors. Moth i goes to ``|F_i - M_i|*factor_i + F_c``
    (``c = min(i, flame_no - 1)``), then ``maximum(., lb)`` and ``minimum(., ub)``
    (``lb``, ``ub`` shape (n_var,)); NaN stays NaN, and a moth equal to a bound
    becomes the bound (``-0.0`` clipped at ``0.0`` is ``0.0``), as numpy's
    ``maximum`` and ``minimum`` return their second operand on a tie.
    """
    runs, _, n_var = pool.shape
    for q in range(runs):
        for i in range(n):
            c = n + (i if i < flame_no else flame_no - 1)
            for j in range(n_var):
                d = pool[q, n + i, j] - pool[q, i, j]
                d = abs(d)
                d *= factors[q, k, i, j]
                d += pool[q, c, j]
                # np.maximum(d, lb) then np.minimum(d, ub): NaN stays, and on a tie
                # (only +0.0 against -0.0 can tell) the bound is the result
                lo = lb[j]
                if not d > lo and d == d:
                    d = lo
                hi = ub[j]
                if not d < hi and d == d:
                    d = hi
                pool[q, i, j] = d


def _cost_less_py(a: float, b: float) -> bool:
    """numpy's sort order of floats: ``a < b``, and every number before NaN."""
    return a < b or (b != b and a == a)


def _stable_order_py(cost: np.ndarray, lo: int, hi: int, order: np.ndarray) -> None:
    """``order[lo:hi]`` becomes ``lo..hi-1`` sorted by ``cost`` (stable, NaN last)."""
    for i in range(lo, hi):
        c = cost[i]
        j = i - 1
        while j >= lo and _cost_less(c, cost[order[j]]):
            order[j + 1] = order[j]
            j -= 1
        order[j + 1] = i


def _merge_by_cost_py(
    pool: np.ndarray,
    pool_cost: np.ndarray,
    pool_violation: np.ndarray,
    n: int,
    best_x: np.ndarray,
    best_cost: np.ndarray,
    best_violation: np.ndarray,
) -> None:
    """Each run's flames become the best ``n`` of its ``[moths; flames]`` by cost (stable).

    ``pool`` (R, 2n, n_var), ``pool_cost`` and ``pool_violation`` (R, 2n) hold the
    moths in rows ``[0, n)`` and the flames in ``[n, 2n)``, as ``MothFlameState``.
    The order is numpy's ``argsort(kind="stable")`` of the pool's costs: the moths
    and the flames are each sorted (stable insertion sorts; the flames usually are
    already), then merged taking the moth on ties, which is the stable order of
    the pool. Then the best flame replaces the run's best if
    ``cost - best_cost < 0`` (``CostRanking.better_many``), as ``State.offer`` does.
    """
    runs, m, n_var = pool.shape
    order = np.empty(m, np.int64)
    rows = np.empty((n, n_var))
    costs = np.empty(n)
    violations = np.empty(n)
    for q in range(runs):
        cost = pool_cost[q]
        _stable_order(cost, 0, n, order)
        _stable_order(cost, n, m, order)
        i = 0
        j = n
        for k in range(n):
            # the moth unless the flame is strictly better (ties keep the moth first)
            if j < m and (i >= n or _cost_less(cost[order[j]], cost[order[i]])):
                src = order[j]
                j += 1
            else:
                src = order[i]
                i += 1
            for e in range(n_var):
                rows[k, e] = pool[q, src, e]
            costs[k] = cost[src]
            violations[k] = pool_violation[q, src]
        for k in range(n):
            for e in range(n_var):
                pool[q, n + k, e] = rows[k, e]
            cost[n + k] = costs[k]
            pool_violation[q, n + k] = violations[k]
        if cost[n] - best_cost[q] < 0.0:
            best_cost[q] = cost[n]
            best_violation[q] = pool_violation[q, n]
            for e in range(n_var):
                best_x[q, e] = pool[q, n, e]


_cost_less = kernel(_cost_less_py)
_stable_order = kernel(_stable_order_py)
merge_by_cost = kernel(_merge_by_cost_py)
spiral_factors = kernel(_spiral_factors_py)
spiral_move = kernel(_spiral_move_py)

__all__ = ["merge_by_cost", "spiral_factors", "spiral_move"]
