"""Compiled (numba) forms of MFO's spiral step, bit for bit the numpy functions of ``mfo``.

The pure functions of :mod:`planner_core.search.optimizers.mfo` stay the reference
(the paper-facing definitions); the optimizers call these kernels instead because
they do the same floating-point operations, in the same order, in one pass over the
data instead of one numpy call per operation:

* :func:`spiral_factors` is ``spiral_factor(spiral_t(a, r), b)`` (with its
  ``cos_2pi``) for a block of draws;
* :func:`spiral_move` is ``spiral_update`` followed by ``clip_to_bounds``.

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

from planner_core.model.jit import njit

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
    moths: np.ndarray,
    flames: np.ndarray,
    flame_no: int,
    factor: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
) -> None:
    """Move the moths (shape (R, N, n_var)) in place: ``spiral_update`` then the clip.

    Moth i goes to ``|F_i - M_i|*factor_i + F_c`` (``c = min(i, flame_no - 1)``),
    then ``maximum(., lb)`` and ``minimum(., ub)`` (``lb``, ``ub`` shape (n_var,));
    NaN stays NaN, as through numpy's ``maximum`` and ``minimum``.
    """
    runs, n, n_var = moths.shape
    for q in range(runs):
        for i in range(n):
            c = i if i < flame_no else flame_no - 1
            for j in range(n_var):
                d = flames[q, i, j] - moths[q, i, j]
                d = abs(d)
                d *= factor[q, i, j]
                d += flames[q, c, j]
                lo = lb[j]
                if d < lo:
                    d = lo
                hi = ub[j]
                if d > hi:
                    d = hi
                moths[q, i, j] = d


if njit is not None:
    spiral_factors = njit(cache=True, nogil=True)(_spiral_factors_py)
    spiral_move = njit(cache=True, nogil=True)(_spiral_move_py)
else:  # pragma: no cover - numba is a project dependency
    spiral_factors = _spiral_factors_py
    spiral_move = _spiral_move_py

__all__ = ["spiral_factors", "spiral_move"]
