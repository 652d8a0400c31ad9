"""The compiled spiral step is bit for bit the numpy reference functions of ``mfo``.

:mod:`planner_core.search.optimizers.spiral_kernels` replaces, in the optimizers,
``spiral_factor(spiral_t(a, r), b)`` (with ``cos_2pi``), ``spiral_update`` followed
by ``clip_to_bounds``, and ``MothFlameState.merge`` followed by ``State.offer`` under
the cost ranking. Every test compares the bits (``view(np.int64)``), so a kernel
that drifted by one ulp anywhere (a fused multiply-add, another ``sin``, another
summation or sort order) fails here, and the committed Table 6 would move.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from kernel_paths import PATHS, take_path

from planner_core.search.optimizers.base import State, clip_to_bounds
from planner_core.search.optimizers.mfo import (
    MothFlameState,
    a_schedule,
    spiral_factor,
    spiral_t,
    spiral_update,
)
from planner_core.search.optimizers.ranking import CostRanking
from planner_core.search.optimizers.spiral_kernels import (
    merge_by_cost,
    spiral_factors,
    spiral_move,
)


def bits(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64).view(np.int64)


@pytest.fixture(params=PATHS, autouse=True)
def kernel_path(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Every test runs on the ahead-of-time module and on numba's JIT."""
    yield from take_path(request.param, (spiral_factors, spiral_move, merge_by_cost), monkeypatch)


@pytest.mark.parametrize("b", [1.0, 0.5, 2.75])
def test_spiral_factors_are_the_numpy_factors(b: float) -> None:
    rng = np.random.default_rng(11)
    runs, n, n_var = 4, 30, 30
    a = a_schedule(1000)
    for start in (0, 1, 400, 991):  # a from just below -1 to -2
        k = min(9, 1000 - start)
        r = rng.random((runs, k, n, n_var))
        r[0, 0, 0, :4] = [0.0, 0.5, 0.25, 1.0 - 2.0**-53]  # edges of [0, 1)
        want = spiral_factor(spiral_t(a[start : start + k, None, None], r.copy()), b)
        got = r.copy()
        spiral_factors(got.reshape(-1, n * n_var), a[start : start + k], b)
        np.testing.assert_array_equal(bits(got), bits(want))


def test_spiral_factors_on_arbitrary_t() -> None:
    """Beyond the optimizer's range too: t far from [-2, 1], halves, integers, subnormals."""
    rng = np.random.default_rng(12)
    r = rng.uniform(-40.0, 40.0, (3, 5, 7, 11))
    r.flat[:8] = [0.5, -0.5, 1.5, 2.0, -3.0, 5e-324, -0.0, 0.0]
    for a in (np.full(5, 2.0), np.linspace(-3.0, 0.5, 5)):  # (a - 1)*r + 1 covers wide t
        want = spiral_factor(spiral_t(a[:, None, None], r.copy()), 1.3)
        got = r.copy()
        spiral_factors(got.reshape(-1, 7 * 11), a, 1.3)
        np.testing.assert_array_equal(bits(got), bits(want))


@pytest.mark.parametrize("flame_no", [1, 2, 17, 29, 30])
def test_spiral_move_is_update_then_clip(flame_no: int) -> None:
    rng = np.random.default_rng(flame_no)
    runs, n, n_var = 5, 30, 30
    lb = rng.uniform(-10.0, -1.0, n_var)
    ub = rng.uniform(1.0, 10.0, n_var)
    pool = rng.uniform(-12.0, 12.0, (runs, 2 * n, n_var))
    factor = rng.standard_normal((runs, 9, n, n_var)) * 3.0
    factor[0, 2, 0, :3] = [math.nan, math.inf, -math.inf]
    moths, flames = pool[:, :n], pool[:, n:]  # the state's views of its pool
    want = spiral_update(moths, flames, flame_no, factor[:, 2])
    clip_to_bounds(want, np.tile(lb, (runs, n, 1)), np.tile(ub, (runs, n, 1)))
    got = pool.copy()
    spiral_move(got, n, flame_no, factor, 2, lb, ub)
    np.testing.assert_array_equal(bits(got[:, :n]), bits(want))
    np.testing.assert_array_equal(bits(got[:, n:]), bits(flames))  # flames untouched
    assert np.isnan(got[0, 0, 0])  # NaN passes the clip, as through np.maximum/minimum


def test_spiral_move_signed_zeros_at_zero_bounds() -> None:
    """A moth at -0.0 against a bound of 0.0 (or +0.0 against -0.0) ends at the bound."""
    runs, n, n_var = 2, 3, 4
    lb = np.array([0.0, -0.0, -1.0, 0.0])
    ub = np.array([1.0, 0.0, -0.0, 0.0])
    for moth, flame in ((-0.0, -0.0), (0.0, 0.0), (-0.0, 0.0), (0.0, -0.0)):
        pool = np.empty((runs, 2 * n, n_var))
        pool[:, :n], pool[:, n:] = moth, flame
        factor = np.zeros((runs, 1, n, n_var))  # d = |F - M|*0 + F = F (with F's sign)
        want = spiral_update(pool[:, :n], pool[:, n:], n, factor[:, 0])
        clip_to_bounds(want, np.tile(lb, (runs, n, 1)), np.tile(ub, (runs, n, 1)))
        spiral_move(pool, n, n, factor, 0, lb, ub)
        np.testing.assert_array_equal(bits(pool[:, :n]), bits(want))


def _numpy_merge(s: MothFlameState) -> None:
    s.merge()
    s.offer(s.flames[:, 0], s.flame_cost[:, 0], s.flame_violation[:, 0])


def _state(runs: int, n: int, n_var: int, rng: np.random.Generator) -> MothFlameState:
    lb, ub = -np.ones(n_var), np.ones(n_var)
    base = State(lb, ub, None, tuple(np.random.default_rng(i) for i in range(runs)))  # type: ignore[arg-type]
    s = MothFlameState(base, n)
    s.pool[:] = rng.uniform(-1.0, 1.0, s.pool.shape)
    s.pool_violation[:] = rng.uniform(0.0, 1.0, s.pool_violation.shape)
    s.best_cost[:] = rng.uniform(-0.5, 2.0, runs)
    s.best_violation[:] = 7.0
    s.best_x[:] = 3.0
    return s


CASES = ["random", "ties", "nan", "unsorted_flames", "all_nan"]


@pytest.mark.parametrize("case", CASES)
def test_merge_by_cost_is_merge_then_offer(case: str) -> None:
    rng = np.random.default_rng(CASES.index(case))
    runs, n, n_var = 6, 30, 4
    for _ in range(20):
        s = _state(runs, n, n_var, rng)
        cost = rng.uniform(0.0, 2.0, (runs, 2 * n))
        if case == "ties":
            cost = rng.integers(0, 4, (runs, 2 * n)).astype(float)
            cost[:, ::7] = -0.0  # -0.0 and 0.0 tie
        if case == "nan":
            cost[rng.random(cost.shape) < 0.2] = math.nan
        if case == "all_nan":
            cost[:] = math.nan
        if case != "unsorted_flames":  # the flames arrive sorted, except after TCSA's test
            cost[:, n:] = np.sort(cost[:, n:], axis=1, kind="stable")
        s.pool_cost[:] = cost
        want = _state(runs, n, n_var, np.random.default_rng(0))
        for name in ("pool", "pool_cost", "pool_violation", "best_x", "best_cost"):
            getattr(want, name)[:] = getattr(s, name)
        want.best_violation[:] = s.best_violation
        _numpy_merge(want)
        merge_by_cost(
            s.pool, s.pool_cost, s.pool_violation, n, s.best_x, s.best_cost, s.best_violation
        )
        for name in ("pool", "pool_cost", "pool_violation", "best_x", "best_cost"):
            np.testing.assert_array_equal(bits(getattr(s, name)), bits(getattr(want, name)))
        np.testing.assert_array_equal(bits(s.best_violation), bits(want.best_violation))
    assert isinstance(want.ranking, CostRanking)
