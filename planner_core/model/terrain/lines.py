"""A straight line over the bilinear DEM: where it crosses grid lines, the ground in a cell.

A line runs from fractional grid coordinates ``(fx0, fy0)`` (column, row) by
``(dfx, dfy)`` for ``t`` in ``[0, 1]``. Inside one cell the bilinear surface
along it is a quadratic in ``t``; the exact terrain trace, the line-of-sight
rays and the AGL limits of zones all cut a line at the grid lines and work on
that quadratic piece by piece. Both functions are compiled (numba) and also run
as plain Python.
"""

from __future__ import annotations

import math

import numpy as np

from planner_core.model.jit import kernel


def _first_crossing_py(f0: float, df: float) -> tuple[float, float]:
    """The ``t`` after 0 where ``f0 + df t`` first meets an integer, and the step between two."""
    if df > 0.0:
        return (math.floor(f0) + 1.0 - f0) / df, 1.0 / df
    if df < 0.0:
        return (math.ceil(f0) - 1.0 - f0) / df, -1.0 / df
    return np.inf, np.inf


def _cell_ground_py(
    heights: np.ndarray, fx0: float, fy0: float, dfx: float, dfy: float, tm: float
) -> tuple[float, float, float]:
    """``(a0, a1, a2)``: the ground ``a0 + a1 t + a2 t^2`` along the line in the cell at ``tm``.

    Beyond the grid the nearest cell's surface is extended.
    """
    ny, nx = heights.shape
    j = int(math.floor(fx0 + dfx * tm))  # noqa: RUF046 (numba: an int)
    r = int(math.floor(fy0 + dfy * tm))  # noqa: RUF046
    j = min(max(j, 0), nx - 2)
    r = min(max(r, 0), ny - 2)
    u0 = fx0 - j
    v0 = fy0 - r
    h00 = heights[r, j]
    e = heights[r, j + 1] - h00
    f = heights[r + 1, j] - h00
    c = heights[r + 1, j + 1] - heights[r + 1, j] - heights[r, j + 1] + h00
    a0 = h00 + e * u0 + f * v0 + c * u0 * v0
    a1 = e * dfx + f * dfy + c * (u0 * dfy + v0 * dfx)
    return a0, a1, c * dfx * dfy


first_crossing = kernel(_first_crossing_py)
cell_ground = kernel(_cell_ground_py)
