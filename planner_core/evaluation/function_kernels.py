"""Compiled (numba) forms of the benchmark functions, bit for bit the numpy ones.

The numpy functions of :mod:`planner_core.evaluation.functions` are the definitions;
:class:`~planner_core.evaluation.functions.BenchmarkFunction` evaluates with these
kernels because they make the same floating-point operations in the same order, in
one pass per row instead of a dozen numpy calls over the population:

* the shift ``x - o`` first (a plain function passes ``o = 0``: ``x - 0.0`` is ``x``
  bit for bit, also for ``-0.0`` and NaN);
* every elementwise operation as the numpy function writes it (no ``fastmath``, no
  fused multiply-add: numba emits neither without ``fastmath``), ``cos``/``sin`` the
  C library's, as numpy's float64 loops call them here;
* the sums as ``np.add.reduce(..., axis=1)`` makes them: ``0.0 +`` numpy's pairwise
  sum of the row (:func:`_pairwise`: below 8 terms a plain loop, up to 128 eight
  accumulators combined as a tree and the rest added one by one, beyond that
  recursive halves); the product of Griewank one factor after the other, the
  maximum of Schwefel 2.21 propagating NaN.

``tests/test_function_kernels.py`` pins the equality against the numpy functions.
"""

from __future__ import annotations

import math

import numpy as np

from planner_core.model.jit import kernel

#: numpy's pairwise-sum block (``PW_BLOCKSIZE``).
PW_BLOCKSIZE = 128

TWO_PI = 2.0 * math.pi
THREE_PI = 3.0 * math.pi


def _block_sum_py(a: np.ndarray, lo: int, n: int) -> float:
    """numpy's ``pairwise_sum`` of ``a[lo:lo + n]`` for ``1 <= n <= PW_BLOCKSIZE``."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0 = a[lo]
    r1 = a[lo + 1]
    r2 = a[lo + 2]
    r3 = a[lo + 3]
    r4 = a[lo + 4]
    r5 = a[lo + 5]
    r6 = a[lo + 6]
    r7 = a[lo + 7]
    i = 8
    stop = n - n % 8
    while i < stop:
        p = lo + i
        r0 += a[p]
        r1 += a[p + 1]
        r2 += a[p + 2]
        r3 += a[p + 3]
        r4 += a[p + 4]
        r5 += a[p + 5]
        r6 += a[p + 6]
        r7 += a[p + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


def _pairwise_py(a: np.ndarray, lo: int, n: int) -> float:
    """numpy's ``pairwise_sum`` of ``a[lo:lo + n]`` (``n >= 1``), the same additions.

    Beyond ``PW_BLOCKSIZE`` numpy sums two halves recursively (the first half
    ``n // 2`` rounded down to a multiple of 8) and adds them; that recursion runs
    here on an explicit stack (numba cannot cache a recursive function).
    """
    if n <= PW_BLOCKSIZE:
        return _block_sum(a, lo, n)
    depth = 64
    starts = np.empty(depth, np.int64)
    sizes = np.empty(depth, np.int64)
    left_done = np.zeros(depth, np.bool_)
    left = np.empty(depth)
    starts[0] = lo
    sizes[0] = n
    top = 0
    while True:
        m = sizes[top]
        if m > PW_BLOCKSIZE and not left_done[top]:
            # descend into the first half
            half = m // 2
            half -= half % 8
            starts[top + 1] = starts[top]
            sizes[top + 1] = half
            left_done[top + 1] = False
            top += 1
            continue
        value = _block_sum(a, starts[top], m)
        # deliver the value of node ``top`` to its parents
        while True:
            if top == 0:
                return value
            top -= 1
            if not left_done[top]:
                # it was the first half: keep it, descend into the second
                left[top] = value
                left_done[top] = True
                half = sizes[top] // 2
                half -= half % 8
                starts[top + 1] = starts[top] + half
                sizes[top + 1] = sizes[top] - half
                left_done[top + 1] = False
                top += 1
                break
            value = left[top] + value


def _row_sum_py(a: np.ndarray, n: int) -> float:
    """``np.add.reduce`` of the row ``a[:n]``: the identity 0.0 plus the pairwise sum."""
    return 0.0 + _pairwise(a, 0, n)


def _schwefel_2_21_py(x: np.ndarray, shift: np.ndarray, out: np.ndarray) -> None:
    """``max_i |x_i - o_i|`` per row (``np.maximum.reduce``: NaN wins)."""
    rows, n = x.shape
    for q in range(rows):
        m = abs(x[q, 0] - shift[0])
        for j in range(1, n):
            if m != m:
                break
            v = abs(x[q, j] - shift[j])
            if v > m or v != v:
                m = v
        out[q] = m


def _rosenbrock_py(x: np.ndarray, shift: np.ndarray, out: np.ndarray) -> None:
    """``functions.rosenbrock`` of ``x - o``, row by row."""
    rows, n = x.shape
    u = np.empty(n)
    terms = np.empty(n)
    for q in range(rows):
        for j in range(n):
            u[j] = x[q, j] - shift[j]
        for j in range(n - 1):
            h = u[j]
            d = u[j + 1] - h * h
            d *= d
            d *= 100.0
            e = h - 1.0
            e *= e
            terms[j] = d + e
        out[q] = _row_sum(terms, n - 1)


def _rastrigin_py(x: np.ndarray, shift: np.ndarray, out: np.ndarray) -> None:
    """``functions.rastrigin`` of ``x - o``, row by row (the cosines in a loop of their own)."""
    rows, n = x.shape
    u = np.empty(n)
    c = np.empty(n)
    tail = 10.0 * n
    for q in range(rows):
        for j in range(n):
            v = x[q, j] - shift[j]
            u[j] = v
            c[j] = v * TWO_PI
        for j in range(n):
            c[j] = math.cos(c[j])
        for j in range(n):
            v = u[j]
            c[j] = c[j] * -10.0 + v * v
        out[q] = _row_sum(c, n) + tail


def _griewank_py(
    x: np.ndarray, shift: np.ndarray, inverse_sqrt: np.ndarray, out: np.ndarray
) -> None:
    """``functions.griewank`` of ``x - o``; ``inverse_sqrt`` is ``1/sqrt(1..n)`` as numpy's."""
    rows, n = x.shape
    u = np.empty(n)
    c = np.empty(n)
    for q in range(rows):
        for j in range(n):
            v = x[q, j] - shift[j]
            c[j] = v * inverse_sqrt[j]
            u[j] = v * v
        for j in range(n):
            c[j] = math.cos(c[j])
        s = _row_sum(u, n)
        s /= 4000.0
        p = c[0]
        for j in range(1, n):
            p *= c[j]
        s -= p
        out[q] = s + 1.0


def _penalized_2_py(x: np.ndarray, shift: np.ndarray, out: np.ndarray) -> None:
    """``functions.penalized_2`` of ``x - o``, row by row (the sines in a loop of their own)."""
    rows, n = x.shape
    u = np.empty(n)
    s3 = np.empty(n)
    pen = np.empty(n)
    for q in range(rows):
        for j in range(n):
            v = x[q, j] - shift[j]
            u[j] = v
            s3[j] = v * THREE_PI
            excess = abs(v)
            excess -= 5.0
            if excess < 0.0:  # np.maximum(excess, 0.0); NaN stays NaN
                excess = 0.0
            excess *= excess
            excess *= excess
            pen[j] = excess * 100.0
        for j in range(n):
            s3[j] = math.sin(s3[j])
        last = u[n - 1]
        s2 = math.sin(TWO_PI * last)
        s2 *= s2
        s2 += 1.0
        e = last - 1.0
        s2 *= e * e
        s = s3[0]
        s2 += s * s
        # inner_i = (1 + sin^2(3 pi u_{i+1})) * (u_i - 1)^2, summed over i < n - 1
        for j in range(n - 1):
            s = s3[j + 1]
            w = s * s
            w += 1.0
            e = u[j] - 1.0
            s3[j] = w * (e * e)
        s2 += _row_sum(s3, n - 1)
        s2 *= 0.1
        out[q] = s2 + _row_sum(pen, n)


_block_sum = kernel(_block_sum_py)
_pairwise = kernel(_pairwise_py)
_row_sum = kernel(_row_sum_py)
schwefel_2_21 = kernel(_schwefel_2_21_py)
rosenbrock = kernel(_rosenbrock_py)
rastrigin = kernel(_rastrigin_py)
griewank = kernel(_griewank_py)
penalized_2 = kernel(_penalized_2_py)
