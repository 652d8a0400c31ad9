"""A linear programme ``min c @ x`` s.t. ``A x <= b``, box bounds: HiGHS through highspy.

The same solver as ``scipy.optimize.linprog(method="highs")``, called directly: the
bindings import in about 15 ms where ``scipy.optimize`` takes about 0.4 s (with
``scipy.sparse`` for the matrix), which a ``uavplan plan`` process would otherwise
pay before its first route (issue 21). The matrix comes as coordinates (rows,
columns, values) and is packed column-wise here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LpSolution:
    """``x`` when ``optimal``, else None; ``status`` is HiGHS's model status in words."""

    optimal: bool
    x: np.ndarray | None
    status: str


def solve_lp(
    cost: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    values: np.ndarray,
    b_ub: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> LpSolution:
    """Minimize ``cost @ x`` subject to ``A x <= b_ub`` and ``lower <= x <= upper``.

    ``A`` has ``len(b_ub)`` rows and ``len(cost)`` columns, entry ``values[k]`` at
    ``(rows[k], cols[k])`` (no repeated coordinates). Infinite bounds are allowed.
    """
    import highspy

    cost = np.asarray(cost, dtype=np.float64)
    b_ub = np.asarray(b_ub, dtype=np.float64)
    n, m = cost.size, b_ub.size
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    values = np.asarray(values, dtype=np.float64)
    order = np.lexsort((rows, cols))  # column-wise, rows ascending within a column
    start = np.searchsorted(cols[order], np.arange(n + 1)).astype(np.int32)
    inf = highspy.kHighsInf
    lp = highspy.HighsLp()
    lp.num_col_ = n
    lp.num_row_ = m
    lp.col_cost_ = cost
    lp.col_lower_ = np.where(np.isfinite(lower), lower, -inf).astype(np.float64)
    lp.col_upper_ = np.where(np.isfinite(upper), upper, inf).astype(np.float64)
    lp.row_lower_ = np.full(m, -inf)
    lp.row_upper_ = b_ub
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.num_col_ = n
    lp.a_matrix_.num_row_ = m
    lp.a_matrix_.start_ = start
    lp.a_matrix_.index_ = rows[order].astype(np.int32)
    lp.a_matrix_.value_ = values[order]
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.passModel(lp)
    h.run()
    status = h.getModelStatus()
    if status != highspy.HighsModelStatus.kOptimal:
        return LpSolution(False, None, h.modelStatusToString(status))
    return LpSolution(True, np.asarray(h.getSolution().col_value, dtype=float), "optimal")
