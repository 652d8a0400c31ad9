"""The compiled benchmark functions are bit for bit the numpy definitions.

:class:`BenchmarkFunction` evaluates 2-D float64 populations with the kernels of
:mod:`planner_core.evaluation.function_kernels`; :meth:`BenchmarkFunction.reference`
is the numpy function of :mod:`planner_core.evaluation.functions`. The tests compare
bits (``view(np.int64)``) on populations chosen to expose a different summation
order (terms of 24 orders of magnitude, where reassociating changes the result), a
fused multiply-add or another libm call, at dimensions around numpy's pairwise-sum
thresholds (8 accumulators from 8 terms, recursive halves above 128).
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from kernel_paths import PATHS, take_path

from planner_core.evaluation import function_kernels as fk
from planner_core.evaluation.functions import FUNCTION_NAMES, get_function

DIMENSIONS = (2, 3, 7, 8, 9, 15, 16, 17, 29, 30, 31, 64, 127, 128, 129, 130, 257, 1000)


def bits(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x).view(np.int64)


def populations(name: str, dimension: int, rng: np.random.Generator) -> list[np.ndarray]:
    fn = get_function(name, dimension)
    uniform = rng.uniform(-fn.bound, fn.bound, (40, dimension))
    spread = uniform * 10.0 ** rng.integers(-12, 1, uniform.shape)  # cancellation-prone sums
    near = np.tile(fn.optimum_x, (40, 1))
    near[:, ::3] = uniform[:, ::3]  # rows at and around the optimum
    edges = np.clip(uniform * 3.0, fn.lower, fn.upper)  # on the bounds (penalty terms)
    return [uniform, spread, near, edges, np.asfortranarray(uniform), uniform[::2, :]]


@pytest.fixture(params=PATHS, autouse=True)
def kernel_path(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Every test runs on the ahead-of-time module and on numba's JIT."""
    yield from take_path(
        request.param,
        (fk.schwefel_2_21, fk.rosenbrock, fk.rastrigin, fk.griewank, fk.penalized_2),
        monkeypatch,
    )


@pytest.mark.parametrize("name", FUNCTION_NAMES)
def test_kernel_is_the_numpy_function(name: str) -> None:
    rng = np.random.default_rng(FUNCTION_NAMES.index(name))
    for dimension in DIMENSIONS:
        fn = get_function(name, dimension)
        for x in populations(name, dimension, rng):
            got = fn(x)
            assert got.shape == (x.shape[0],)
            np.testing.assert_array_equal(bits(got), bits(fn.reference(x)))


@pytest.mark.parametrize("name", FUNCTION_NAMES)
def test_read_only_views_nan_and_infinity(name: str) -> None:
    """What the optimizers pass (read-only views), and non-finite rows, as numpy does."""
    fn = get_function(name, 30)
    x = np.random.default_rng(3).uniform(-fn.bound, fn.bound, (6, 30))
    x[1, 4] = math.nan
    x[2, 0] = math.inf
    x[3, 29] = -math.inf
    view = x.view()
    view.flags.writeable = False
    with np.errstate(invalid="ignore", over="ignore"):
        want = fn.reference(x)
        np.testing.assert_array_equal(bits(fn(view)), bits(want))


@pytest.mark.parametrize("n", [1, 2, 7, 8, 9, 16, 23, 128, 129, 136, 255, 256, 1000, 4099])
def test_row_sum_is_numpy_add_reduce(n: int) -> None:
    rng = np.random.default_rng(n)
    for _ in range(20):
        a = rng.standard_normal(n) * 10.0 ** rng.integers(-12, 12, n)
        assert fk._row_sum(a, n) == np.add.reduce(a)
        assert math.copysign(1.0, fk._row_sum(-np.zeros(n), n)) == math.copysign(
            1.0, np.add.reduce(-np.zeros(n))
        )


def test_other_layouts_take_the_numpy_definition(monkeypatch: pytest.MonkeyPatch) -> None:
    """float32 and non-C-contiguous arrays (numpy sums a Fortran-ordered one term by term)."""
    from planner_core.evaluation import functions

    calls: list[tuple[int, ...]] = []
    kernel = functions._KERNELS[functions.rosenbrock]

    def spy(x: np.ndarray, *args: np.ndarray) -> None:
        calls.append(x.shape)
        kernel(x, *args)

    monkeypatch.setitem(functions._KERNELS, functions.rosenbrock, spy)
    fn = get_function("shifted_rosenbrock", 30)
    x = np.random.default_rng(4).uniform(-30.0, 30.0, (12, 30))
    for other in (np.asfortranarray(x), x[::2], x.astype(np.float32)):
        np.testing.assert_array_equal(bits(fn(other)), bits(fn.reference(other)))
    assert calls == []
    np.testing.assert_array_equal(bits(fn(x)), bits(fn.reference(x)))
    assert calls == [(12, 30)]
