"""The compiled terrain kernel against its numpy reference, a brute-force loop and a hand case.

The documented rule (:mod:`planner_core.problem.kernels`): the mean AGL of a segment of
horizontal length ``h`` is sampled at ``k = clip(ceil(h / spacing), 1, max_samples)``
fractions ``i / k``, ``i = 0 .. k-1`` (its start vertex included, its end vertex not;
samples off the map take the elevation of the nearest edge point). The deficit and the
excess are exact over the bilinear ground: per route, the sum over segments of
``max(min_agl - min AGL, 0)`` and of ``max(max AGL - max_agl, 0)`` (off the map, the
nearest cell's surface extended).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numba  # noqa: F401 - a hard dependency: a broken install fails here, never skips
import numpy as np
import pytest

import planner_core.problem.objective as cost_mod
from planner_core.model.mission import Weights
from planner_core.model.terrain import Terrain, from_grid, synthetic
from planner_core.model.threats import Cylinder, Sphere, ThreatSet
from planner_core.problem.encoding import RouteEncoding
from planner_core.problem.kernels import (
    _threat_depths_py,
    terrain_exact_kernel,
    terrain_terms_kernel,
    terrain_terms_numpy,
)
from planner_core.problem.objective import RouteProblem, UavLimits, ground_lipschitz


def run_kernel(
    w: np.ndarray, t: Terrain, spacing: float, max_samples: int, min_agl: float, max_agl: float
) -> np.ndarray:
    assert terrain_terms_kernel is not None  # numba is importable, so it must be compiled
    out = np.full((w.shape[0], 3), np.nan)  # the kernel must overwrite every entry
    terrain_terms_kernel(
        np.ascontiguousarray(w, dtype=np.float64),
        np.ascontiguousarray(t.heights),
        t.x0,
        t.y0,
        t.dx,
        t.dy,
        spacing,
        max_samples,
        min_agl,
        max_agl,
        ground_lipschitz(t),
        out,
    )
    return out


def brute_force(
    w: np.ndarray, t: Terrain, spacing: float, max_samples: int, min_agl: float, max_agl: float
) -> np.ndarray:
    """The documented rule through the validated lookup: the mean AGL one sample at a
    time, the extremes by a dense scan of 20,001 points per segment (on the map)."""
    out = np.zeros((w.shape[0], 3))
    dense = np.linspace(0.0, 1.0, 20_001)
    for p in range(w.shape[0]):
        for m in range(w.shape[1] - 1):
            a, b = w[p, m], w[p, m + 1]
            hlen = math.hypot(b[0] - a[0], b[1] - a[1])
            k = min(max(math.ceil(hlen / spacing), 1), max_samples)
            total = 0.0
            for i in range(k):
                x, y, z = a + (i / k) * (b - a)
                total += z - float(t.elevation(x, y, out_of_map="clip"))
            out[p, 0] += total / k
            pts = a + dense[:, None] * (b - a)
            agl = pts[:, 2] - t.elevation(pts[:, 0], pts[:, 1])
            out[p, 1] += max(min_agl - agl.min(), 0.0)
            out[p, 2] += max(agl.max() - max_agl, 0.0)
    return out


Impl = Callable[[np.ndarray, Terrain, float, int, float, float], np.ndarray]


def run_numpy(
    w: np.ndarray, t: Terrain, spacing: float, max_samples: int, min_agl: float, max_agl: float
) -> np.ndarray:
    return terrain_terms_numpy(
        w,
        t.sample,
        np.ascontiguousarray(t.heights),
        (t.x0, t.y0, t.dx, t.dy),
        spacing,
        max_samples,
        min_agl,
        max_agl,
        ground_lipschitz(t),
    )


IMPLS: dict[str, Impl] = {"kernel": run_kernel, "numpy": run_numpy}


@pytest.mark.parametrize("impl", sorted(IMPLS))
def test_hand_computed_case(impl: str) -> None:
    # 2 x 2 grid at 100 m: heights 0, 10 (east), 20 (north), 30 -> bilinear h = 0.1 x + 0.2 y.
    t = from_grid([[0.0, 10.0], [20.0, 30.0]], 100.0, (0.0, 0.0))
    w = np.array(
        [
            # route 0: (0,0,100) -> (100,0,100) -> (100,100,200)
            [[0.0, 0.0, 100.0], [100.0, 0.0, 100.0], [100.0, 100.0, 200.0]],
            # route 1: a zero-length segment off the map, then a long one off the map
            [[-100.0, 50.0, 100.0], [-100.0, 50.0, 100.0], [300.0, 50.0, 100.0]],
        ]
    )
    out = IMPLS[impl](w, t, 50.0, 4, 98.0, 99.0)
    # route 0, spacing 50: both segments 100 m across -> k = 2, samples at t = 0, 1/2.
    #   seg 1: (0,0,100) h 0 agl 100; (50,0,100) h 5 agl 95        -> mean 97.5
    #   seg 2: (100,0,100) h 10 agl 90; (100,50,150) h 20 agl 130  -> mean 110
    #   exact: seg 1 agl = 100 - 0.1 x on [0, 100]: min 90, max 100;
    #          seg 2 agl = 90 + 0.8 y on [0, 100]: min 90, max 170
    #   deficit below 98: 8 + 8 = 16; excess above 99: 1 + 71 = 72
    # route 1 (off the map):
    #   seg 1: zero length -> k = 1: (-100,50) clamped to (0,50), h 10, agl 90 -> mean 90;
    #          the samples (agl 90) already violate 98: deficit 8 (the samples' figure);
    #          they clear 99 and the slack of a vertical segment is infinite, so the
    #          maximum is traced on the plane extended: h(-100, 50) = 0, agl 100: excess 1
    #   seg 2: 400 m across -> ceil(400/50) = 8 capped to 4: x = -100, 0, 100, 200 and
    #          the end 300, clamped to 0, 0, 100, 100, 100: agl 90, 90, 80, 80, 80 -> mean 85;
    #          deficit 98 - 80 = 18 from the samples; max 90 is within the slack
    #          0.5 * hypot(0.1, 0.2) * 100 = 11.2 of 99: traced on the extended plane
    #          h = 0.1 x + 10, agl 100 .. 60: excess 1
    np.testing.assert_allclose(out, [[207.5, 16.0, 72.0], [175.0, 26.0, 2.0]], atol=1e-12)


def random_case(
    rng: np.random.Generator, pop: int, n: int
) -> tuple[Terrain, np.ndarray, float, int]:
    """A random 9 x 13 grid with dx != dy off the origin, and routes on the map."""
    heights = rng.random((9, 13)) * 300.0
    t = Terrain(heights, x0=-200.0, y0=1000.0, dx=30.0, dy=50.0)  # x -200..160, y 1000..1400
    w = np.empty((pop, n, 3))
    w[..., 0] = rng.uniform(-200.0, 160.0, (pop, n))
    w[..., 1] = rng.uniform(1000.0, 1400.0, (pop, n))
    w[..., 2] = rng.uniform(0.0, 400.0, (pop, n))
    w[::2, 3] = w[::2, 2]  # zero-length segments
    w[1, 5, :2] = w[1, 4, :2]  # a vertical segment (zero horizontal length)
    spacing, max_samples = t.resolution, 6
    return t, w, spacing, max_samples


def describe(w: np.ndarray, t: Terrain, spacing: float, max_samples: int) -> None:
    """Make sure the random case exercises the cap and zero-length segments."""
    h = np.hypot(*np.moveaxis(np.diff(w[..., :2], axis=1), -1, 0))
    assert (h > max_samples * spacing).sum() >= 10
    assert (h == 0).sum() >= 3
    assert t.contains(w[..., 0], w[..., 1]).all()


@pytest.mark.parametrize("max_agl", [math.inf, 150.0])
def test_kernel_matches_numpy_on_random_populations(max_agl: float) -> None:
    rng = np.random.default_rng(2024)
    t, w, spacing, max_samples = random_case(rng, pop=12, n=9)
    describe(w, t, spacing, max_samples)
    fast = run_kernel(w, t, spacing, max_samples, 100.0, max_agl)
    ref = run_numpy(w, t, spacing, max_samples, 100.0, max_agl)
    np.testing.assert_allclose(fast, ref, rtol=1e-9, atol=1e-9)
    assert np.all(fast[:, 1] > 0)  # the deficits are really exercised
    if math.isinf(max_agl):
        assert np.all(fast[:, 2] == 0.0)
    else:
        assert np.all(fast[:, 2] > 0)
    # the cap changes the sampled mean, never which routes violate
    uncapped = run_kernel(w, t, spacing, 10_000, 100.0, max_agl)
    np.testing.assert_allclose(
        uncapped, run_numpy(w, t, spacing, 10_000, 100.0, max_agl), rtol=1e-9, atol=1e-9
    )
    assert not np.allclose(uncapped[:, 0], fast[:, 0])
    np.testing.assert_array_equal(uncapped[:, 1:] > 0, fast[:, 1:] > 0)


@pytest.mark.parametrize("min_agl", [20.0, 60.0, 150.0, 260.0])
def test_pruned_kernel_equals_tracing_every_segment(min_agl: float) -> None:
    # the kernel traces a segment exactly only when its samples clear a limit by less
    # than the Lipschitz slack: it must flag exactly the violating routes, with the
    # exact deficit where no sample violates and never more than the exact one
    rng = np.random.default_rng(int(min_agl))
    t, w, spacing, _ = random_case(rng, pop=40, n=7)
    for max_samples in (1, 3, 50):
        fast = run_kernel(w, t, spacing, max_samples, min_agl, min_agl + 80.0)
        exact = np.empty((w.shape[0], 5))
        terrain_exact_kernel(
            np.ascontiguousarray(w),
            np.ascontiguousarray(t.heights),
            t.x0,
            t.y0,
            t.dx,
            t.dy,
            min_agl,
            min_agl + 80.0,
            exact,
        )
        np.testing.assert_array_equal(fast[:, 1:] > 0, exact[:, 1:3] > 0)
        assert np.all(fast[:, 1:] <= exact[:, 1:3] + 1e-9)
        assert (fast[:, 1] > 0).any()


def test_kernel_matches_a_brute_force_loop() -> None:
    rng = np.random.default_rng(7)
    t, w, spacing, max_samples = random_case(rng, pop=3, n=6)
    fast = run_kernel(w, t, spacing, max_samples, 120.0, 200.0)
    slow = brute_force(w, t, spacing, max_samples, 120.0, 200.0)
    np.testing.assert_allclose(fast[:, 0], slow[:, 0], rtol=1e-9, atol=1e-9)
    # the dense scan finds the same violating routes; the kernel's deficit is exact
    # where no sample violates and the samples' smaller figure where they do, so it
    # never exceeds the scanned (nearly exact) one by more than the scan's error
    np.testing.assert_array_equal(fast[:, 1:] > 0, slow[:, 1:] > 0)
    assert np.all(fast[:, 1:] <= slow[:, 1:] + 0.5)
    assert np.all(fast[:, 1] > 0) and np.all(fast[:, 2] > 0)


def test_objective_is_the_same_without_numba(monkeypatch: pytest.MonkeyPatch) -> None:
    # Without numba RouteProblem falls back to numpy (terrain_terms_numpy and friends)
    # and to the uncompiled threat loop.
    terrain = synthetic(
        seed=1, width_m=3000.0, height_m=2000.0, resolution_m=40.0, max_elevation_m=400.0
    )
    enc = RouteEncoding(
        start=np.array([100.0, 100.0, 500.0]),
        goal=np.array([2900.0, 1900.0, 500.0]),
        n_waypoints=8,
        map_bounds=terrain.bounds,
        altitude_bounds=(0.0, 900.0),
    )
    threats = ThreatSet(
        [Sphere((1500.0, 1000.0, 400.0), 300.0), Cylinder((800.0, 1200.0), 200.0, 600.0)]
    )
    lim = UavLimits(min_agl=80.0, max_pitch=0.4, max_turn=1.0, max_range=9000.0, max_agl=300.0)
    p = RouteProblem(enc, terrain, threats, lim, Weights(penalty_mode="graded"))
    rng = np.random.default_rng(3)
    X = enc.lower + rng.random((15, enc.n_var)) * (enc.upper - enc.lower)
    compiled = p.evaluate(X)
    for name in ("terrain_terms_kernel", "geometry_terms_kernel"):
        monkeypatch.setattr(cost_mod, name, None)
    # Without numba the threat term runs the kernel's own loop uncompiled.
    monkeypatch.setattr(cost_mod, "threat_depths_kernel", _threat_depths_py)
    fallback = p.evaluate(X)
    for field in ("cost", "length", "height_cost", "violations", "penalty"):
        np.testing.assert_allclose(
            getattr(fallback, field), getattr(compiled, field), rtol=1e-9, atol=1e-6
        )


def test_warm_up_loads_every_kernel_in_a_fresh_process() -> None:
    """What scripts/bootstrap runs leaves no kernel of the planner to compile later."""
    import subprocess
    import sys

    code = (
        "import os\n"
        "os.environ['UAVPLAN_AOT'] = '0'  # the JIT's own cache\n"
        "import sys\n"
        "from planner_core.model.jit import Kernel\n"
        "from planner_core.pipeline.warm import warm_up\n"
        "def kernels():\n"
        "    return {(m, n): v for m, mod in list(sys.modules.items())\n"
        "            if m.startswith('planner_core') for n, v in vars(mod).items()\n"
        "            if isinstance(v, Kernel) and n.endswith('_kernel')}\n"
        "import planner_core.pipeline.uav, planner_core.search.guide\n"
        "before = sum(k._dispatcher is not None for k in kernels().values())\n"
        "warm_up()\n"
        "after = kernels()\n"
        "print(before, len(after), sorted(f'{m}.{n}' for (m, n), k in after.items()\n"
        "                                  if not (k.called and k.dispatcher.signatures)))\n"
    )
    before, count, missing = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split(maxsplit=2)
    assert before == "0"  # nothing loaded before
    assert int(count) >= 10  # the objective's and the guide planner's kernels
    assert missing.strip() == "[]"  # every one loaded after
