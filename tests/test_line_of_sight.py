"""Line-of-sight radars (issue 19): the shadow raster, objective, report, guide and plan.

The raster is checked against hand-computed shadows, against a brute-force line of
sight (tests/independent_check.py, which shares no code with it) at random points,
and against GDAL's ``gdal_viewshed`` (Debian's gdal-bin; scripts/test installs it).
"""

from __future__ import annotations

import itertools
import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from planner_core.errors import InputError
from planner_core.model.line_of_sight import (
    EARTH_RADIUS_M,
    REFRACTION_K,
    curvature_coefficient,
    shadow_surface,
)
from planner_core.model.mission import parse_mission
from planner_core.model.terrain import Terrain
from planner_core.pipeline.mission import plan_mission
from planner_core.problem.scenario import build_scenario
from planner_core.problem.sight import Sight
from planner_core.search.guide.validity import FINAL, World, segments_valid
from planner_core.search.reference import horizontal_lower_bound
from tests.independent_check import Grid, check_route, seen_points

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "masked-valley.json"


def _hills(seed: int = 1, n: int = 200, res: float = 250.0) -> Terrain:
    """A 200 x 200 DEM: a ridge, smooth hills and smoothed noise."""
    rng = np.random.default_rng(seed)
    x = np.arange(n) * res
    xx, yy = np.meshgrid(x, x)
    h = (
        300
        + 400 * np.exp(-((xx - 20000) ** 2) / (2 * 3000**2))
        + 80 * np.sin(xx / 3000) * np.cos(yy / 4000)
        + 400 * ndimage.gaussian_filter(rng.random((n, n)), 3)
    )
    return Terrain(h, 0.0, 0.0, res, res)


def _grid(t: Terrain) -> Grid:
    return Grid(np.asarray(t.heights), t.x0, t.y0, t.dx)


def _wall() -> Terrain:
    """Flat ground at 0 m with a wall 100 m high along the column x = 1000 m (100 m grid)."""
    h = np.zeros((11, 31))
    h[:, 10] = 100.0
    return Terrain(h, 0.0, 0.0, 100.0, 100.0)


def test_shadow_behind_a_wall_is_hand_computed() -> None:
    # the antenna 10 m up at x = 0: the ray to x = 2000 grazes the wall's top at
    # s = 1000 m (slope 90/1000), so the lowest visible altitude is 10 + 0.09 * 2000
    s = shadow_surface(_wall(), (0.0, 500.0, 10.0), 5000.0)
    assert s.raster[5, 20] == pytest.approx(190.0, abs=1e-9)
    assert s.raster[5, 30] == pytest.approx(10.0 + 0.09 * 3000.0, abs=1e-9)
    # before the wall the ground (0 m) is the obstruction at the point itself
    assert s.raster[5, 5] == pytest.approx(0.0, abs=1e-9)
    assert bool(s.seen(np.array([2000.0, 500.0, 190.5])))
    assert not bool(s.seen(np.array([2000.0, 500.0, 189.5])))


def test_earth_curvature_lowers_the_ground_by_the_four_thirds_model() -> None:
    kappa = 1.0 / (2.0 * REFRACTION_K * EARTH_RADIUS_M)
    assert curvature_coefficient(True) == pytest.approx(kappa)
    s = shadow_surface(_wall(), (0.0, 500.0, 10.0), 5000.0, earth_curvature=True)
    # z* = a + D * (h_wall - kappa s^2 - a) / s + kappa D^2 with s = 1000, D = 2000
    want = 10.0 + 2000.0 * (100.0 - kappa * 1000.0**2 - 10.0) / 1000.0 + kappa * 2000.0**2
    assert s.raster[5, 20] == pytest.approx(want, abs=1e-9)
    assert s.raster[5, 20] > 190.0


def test_raster_is_cached_per_dem_and_radar() -> None:
    t = _hills()
    a = shadow_surface(t, (10000.0, 25000.0, 900.0), 30000.0)
    b = shadow_surface(Terrain(np.array(t.heights), 0.0, 0.0, 250.0, 250.0), a.antenna, 30000.0)
    assert b.raster is a.raster
    c = shadow_surface(t, a.antenna, 30000.0, earth_curvature=True)
    assert c.raster is not a.raster


def test_exact_shadow_agrees_with_brute_force_at_random_points() -> None:
    t = _hills()
    ant = (10000.0, 25000.0, float(t.elevation(np.array(10000.0), np.array(25000.0))) + 20.0)
    s = shadow_surface(t, ant, 30000.0, earth_curvature=True)
    rng = np.random.default_rng(7)
    m = 400
    pts = np.column_stack([rng.uniform(0, 49750, m), rng.uniform(0, 49750, m), np.zeros(m)])
    exact = s.exact_lowest_visible(pts[:, 0], pts[:, 1])
    ground = t.elevation(pts[:, 0], pts[:, 1])
    # altitudes around the shadow: 0.5-300 m above or below it, and above the ground
    pts[:, 2] = np.maximum(exact + rng.choice([-1, 1], m) * rng.uniform(0.5, 300, m), ground + 1)
    threat = {
        "kind": "radar",
        "center": list(ant),
        "radius_m": 30000.0,
        "line_of_sight": True,
        "earth_curvature": True,
    }
    brute = seen_points(_grid(t), threat, pts)
    mine = s.seen(pts)
    assert brute.any() and (~brute).any()
    np.testing.assert_array_equal(mine, brute)


def test_interpolated_raster_minus_its_margin_is_never_seen() -> None:
    for rough in (False, True):
        t = _hills(3)
        if rough:  # white noise of 50 m per grid point on top
            rng = np.random.default_rng(3)
            t = Terrain(np.asarray(t.heights) + 50 * rng.random(t.heights.shape), 0, 0, 250, 250)
        ant = (24000.0, 20000.0, float(t.elevation(np.array(24000.0), np.array(20000.0))) + 15)
        s = shadow_surface(t, ant, 30000.0)
        rng = np.random.default_rng(11)
        x, y = rng.uniform(0, 49750, 20000), rng.uniform(0, 49750, 20000)
        interp = s.lowest_visible(x, y)
        ok = np.isfinite(interp)
        exact = s.exact_lowest_visible(x[ok], y[ok])
        assert np.all(interp[ok] - s.margin < exact)  # below the planning surface: unseen
        assert s.margin < 40.0


def _write_geotiff(t: Terrain, path: Path) -> None:
    import rasterio
    from rasterio.transform import from_origin

    ny, nx = t.heights.shape
    res = t.dx
    top = t.y0 + (ny - 1) * res + res / 2
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        height=ny,
        width=nx,
        count=1,
        dtype="float64",
        crs="EPSG:32633",
        transform=from_origin(t.x0 - res / 2, top, res, res),
    ) as f:
        f.write(np.asarray(t.heights)[::-1][None])


@pytest.mark.parametrize("curvature", [False, True])
def test_raster_agrees_with_gdal_viewshed(tmp_path: Path, curvature: bool) -> None:
    t = _hills()
    res = t.dx
    ny, nx = t.heights.shape
    src = tmp_path / "dem.tif"
    _write_geotiff(t, src)
    ox, oy, mast = 10000.0, 25000.0, 20.0
    ground = float(t.heights[int(oy / res), int(ox / res)])
    s = shadow_surface(t, (ox, oy, ground + mast), 30000.0, earth_curvature=curvature)
    import rasterio

    xx = np.arange(nx) * res
    yy = np.arange(ny) * res
    inside = np.hypot(xx[None, :] - ox, yy[:, None] - oy) <= 30000.0 - 2 * res
    # gdal_viewshed lowers targets by cc * d^2 / (2 R_e): cc = 1/k is the 4/3 model
    cc = 1.0 / REFRACTION_K if curvature else 0.0
    for tz in (2.0, 20.0, 100.0):
        out = tmp_path / f"vs{tz:g}.tif"
        subprocess.run(
            [
                "gdal_viewshed", "-q", "-ox", str(ox), "-oy", str(oy), "-oz", str(mast),
                "-tz", str(tz), "-md", "30000", "-cc", str(cc), "-vv", "1", "-iv", "0",
                "-ov", "0", str(src), str(out),
            ],
            check=True,
        )  # fmt: skip
        with rasterio.open(out) as f:
            v, tr = f.read(1), f.transform
        c0 = round((tr.c + res / 2) / res)
        r_top = round((tr.f - res / 2) / res)
        gdal = np.zeros((ny, nx), dtype=bool)
        gdal[r_top - v.shape[0] + 1 : r_top + 1, c0 : c0 + v.shape[1]] = v[::-1] == 1
        mine = np.asarray(t.heights) + tz > s.raster
        agree = float((gdal[inside] == mine[inside]).mean())
        assert agree > 0.99, (tz, agree)
        assert 0.05 < mine[inside].mean() < 0.95  # a real mix of seen and hidden


def _example() -> dict:
    return json.loads(EXAMPLE.read_text())


def test_mission_fields_are_checked() -> None:
    doc = _example()
    bad = json.loads(json.dumps(doc))
    del bad["threats"][0]["line_of_sight"]
    with pytest.raises(ValueError, match="mast_m needs line_of_sight"):
        parse_mission(bad)
    low = json.loads(json.dumps(doc))
    low["threats"][0].pop("mast_m")
    low["threats"][0]["center"][2] = 10.0  # below the hill it stands on
    with pytest.raises(InputError) as err:
        build_scenario(parse_mission(low))
    assert err.value.field == "threats[0].center"
    assert "below the ground" in err.value.reason


def test_objective_and_report_see_a_high_route_and_not_a_low_one() -> None:
    sc = build_scenario(parse_mission(_example()))
    up = sc.uavs[0]
    prob = up.problem
    assert prob.sight is not None and len(prob.threats) == 0
    surface = prob.sight.surfaces[0]
    xs = np.linspace(2000.0, 38000.0, 40)
    ground = sc.terrain.elevation(xs, np.full(40, 14000.0))
    for altitude, seen in ((ground + 80.0, False), (np.full(40, 900.0), True)):
        w = np.column_stack([xs, np.full(40, 14000.0), altitude])
        w[0], w[-1] = up.uav.start, up.uav.goal
        terms = prob.sight.terms(w[None], prob.spacing, prob.max_samples)[0, 0]
        rep = prob.report(w)
        check = next(c for c in rep.checks if c.name == "threat:ridge-radar")
        assert check.holds is (not seen)
        assert rep.exposure[0].seen is seen
        assert bool(terms[0] > 0) is seen and bool(terms[1] > 0) is seen
        brute = seen_points(Grid.from_mission(_example()), _example()["threats"][0], w)
        assert bool(brute.any()) is seen
        if seen:
            # the exposed length: the part of the route in range above the exact shadow
            assert 15000.0 < rep.exposure[0].exposed_m < 28000.0
    # the kernel's exact trace near the surface: its maximum height above the planning
    # surface matches a dense sampling of the chord to within the sampling's bound
    rng = np.random.default_rng(5)
    for _ in range(20):
        w = np.column_stack(
            [xs, 14000.0 + rng.uniform(-4000, 4000, 40), rng.uniform(150.0, 700.0, 40)]
        )
        got = prob.sight.terms(w[None], prob.spacing, prob.max_samples)[0, 0, 2]
        dense = np.vstack(
            [a + np.linspace(0, 1, 2001)[:, None] * (b - a) for a, b in itertools.pairwise(w)]
        )
        inr = surface.in_range(dense)
        if not inr.any():
            continue
        g = dense[inr, 2] - (surface.lowest_visible(dense[inr, 0], dense[inr, 1]) - surface.margin)
        assert got <= g.max() + 0.05  # never above the true maximum (the dense one, nearly)
        if g.max() > 0.0:  # seen: the samples' maximum, the verdict right
            assert got > 0.0 or g.max() < 0.05
        else:  # unseen: exact near the surface
            assert got >= g.max() - 1e-6 or got < -50.0


def test_report_of_a_route_out_of_range_gives_its_distance_from_the_range() -> None:
    sc = build_scenario(parse_mission(_example()))
    prob = sc.uavs[0].problem
    w = np.column_stack([np.linspace(2000.0, 38000.0, 10), np.full(10, 1000.0), np.full(10, 300.0)])
    e = prob.report(w).exposure[0]
    _, ay, az = prob.sight.surfaces[0].antenna
    assert not e.seen and e.exposed_m == 0.0
    assert e.clearance_m == pytest.approx(math.hypot(ay - 1000.0, az - 300.0) - 16000.0, abs=1e-6)


def test_penalty_counts_an_exposed_route() -> None:
    sc = build_scenario(parse_mission(_example()))
    prob = sc.uavs[0].problem
    enc = prob.encoding
    low = np.zeros(enc.n_var)
    high = np.zeros(enc.n_var)
    d = enc.n_waypoints
    # the paper's axis encoding: offsets, then altitudes (lower/upper bounds)
    low[d:] = enc.lower[d:] + 80.0
    high[d:] = 900.0
    ev = prob.evaluate(np.vstack([low, high]), violation=True)
    col = ev.amounts.names.index("threat:ridge-radar")
    assert ev.amounts.amounts[0, col] == 0.0
    assert ev.amounts.amounts[1, col] > 10000.0
    assert ev.violations[1] >= ev.violations[0] + 1


def test_guide_segment_test_and_diagnosis_name_the_radar() -> None:
    sc = build_scenario(parse_mission(_example()))
    up = sc.uavs[0]
    prob = up.problem
    world = World.build(prob.terrain, prob.threats, prob.limits, prob.sight)
    low = np.array([[12000.0, 14000.0, 250.0], [28000.0, 14000.0, 250.0]])
    high = np.array([[12000.0, 14000.0, 900.0], [28000.0, 14000.0, 900.0]])
    assert segments_valid(world, low, FINAL).all()
    assert not segments_valid(world, high, FINAL).any()
    assert segments_valid(World.build(prob.terrain, prob.threats, prob.limits), high, FINAL).all()


def test_no_guide_names_a_line_of_sight_radar() -> None:
    from planner_core.search.guide.planner import plan_guide
    from planner_core.search.guide.results import NoGuide

    doc = _example()
    # a floor the route may not go below: the valley's shadow is out of reach
    doc["uavs"][0]["min_agl_m"] = 420.0
    doc["uavs"][0]["start"][2] = 600.0
    doc["uavs"][0]["goal"][2] = 600.0
    doc["threats"][0]["radius_m"] = 30000.0
    sc = build_scenario(parse_mission(doc))
    out = plan_guide(sc.uavs[0])
    assert isinstance(out, NoGuide)
    assert "ridge-radar" in out.constraint


def test_the_guide_s_route_is_reported_against_the_line_of_sight_radar() -> None:
    """The guide's report (a replan keeps it as it is) says what the radar sees."""
    from planner_core.search.guide.planner import plan_guide
    from planner_core.search.guide.results import GuideRoute

    sc = build_scenario(parse_mission(_example()))
    out = plan_guide(sc.uavs[0])
    assert isinstance(out, GuideRoute)
    assert [e.name for e in out.report.exposure] == ["ridge-radar"]
    assert not out.report.exposure[0].seen
    assert out.report.feasible
    assert "threat:ridge-radar" in [c.name for c in out.report.checks]


def test_example_plan_is_unseen_and_shorter_than_around_the_full_dome() -> None:
    doc = _example()
    doc["planner"]["iterations"] = 300
    plan = plan_mission(parse_mission(doc), EXAMPLE.parent, workers=1)
    route = plan.routes[0]
    assert route.report.feasible
    # the exposure survives the job layer's dump and parse
    from planner_core.pipeline.uav import PlannedRoute

    again = PlannedRoute.from_dict(json.loads(json.dumps(route.to_dict())))
    assert again.report.exposure == route.report.exposure
    assert again.report.exposure[0].name == "ridge-radar"
    check = check_route(doc, "uav1", route.waypoints)
    assert check.ok, check.violations
    assert not seen_points(Grid.from_mission(doc), doc["threats"][0], route.waypoints).any()
    # the same mission with the radar a full dome: every route around it is longer than
    # its exact horizontal lower bound; the planned route is >= 5 % shorter than that
    dome = json.loads(json.dumps(doc))
    t = dome["threats"][0]
    ground = float(Grid.from_mission(doc).ground(np.array([20000.0]), np.array([22000.0]))[0])
    t["center"][2] = ground + t.pop("mast_m")
    t.pop("line_of_sight")
    t.pop("earth_curvature")
    bound = horizontal_lower_bound(build_scenario(parse_mission(dome)).uavs[0]).length
    assert math.isfinite(bound)
    assert route.report.length_m <= 0.95 * bound
    # and the GeoJSON carries the exposure per radar
    from planner_core.outputs.geojson import plan_to_geojson

    gj = plan_to_geojson(plan)
    radar = next(f for f in gj["features"] if f["properties"].get("line_of_sight"))
    assert radar["properties"]["exposure"] == [{"uav_id": "uav1", "seen": False, "exposed_m": 0.0}]
    assert radar["properties"]["coverage_frame"]  # the area seen at the routes' altitude
    # the coverage is what the radar sees at that altitude (brute force at grid points)
    from planner_core.outputs.render import build_figure
    from planner_core.outputs.sight import seen_mask

    altitude = radar["properties"]["coverage_altitude_m"]
    surface = plan.scenario.sight.surfaces[0]
    mask = seen_mask(surface, altitude)
    rng = np.random.default_rng(2)
    grid = Grid.from_mission(doc)
    for want in (True, False):
        rows, cols = np.nonzero(mask == want)
        pick = rng.choice(rows.size, 15, replace=False)
        pts = np.column_stack([cols[pick] * grid.res, rows[pick] * grid.res, np.full(15, altitude)])
        assert (seen_points(grid, doc["threats"][0], pts) == want).all()
    # the PNG draws it: one shaded patch per ring, in km
    fig = build_figure(gj, dpi=60)
    rings = radar["properties"]["coverage_frame"]
    patches = [a for a in fig.findobj() if (a.get_gid() or "").startswith("coverage:")]
    assert len(patches) == len(rings)
    np.testing.assert_allclose(patches[0].get_xy(), np.asarray(rings[0]) / 1000.0)


def test_generated_masked_valleys_are_in_range_and_unseen_low_down() -> None:
    from planner_core.evaluation.generator import generate

    for seed in range(4):
        g = generate("masked", seed)
        doc = g.mission
        radar = next(t for t in doc["threats"] if t.get("line_of_sight"))
        grid = Grid.from_mission(doc)
        u = doc["uavs"][0]
        a, b = np.asarray(u["start"][:2]), np.asarray(u["goal"][:2])
        t = np.linspace(0.0, 1.0, 400)
        xy = a + t[:, None] * (b - a)
        c = np.asarray(radar["center"][:2])
        # the straight line passes well inside the range, horizontally
        assert np.hypot(*(xy - c).T).min() < 0.8 * radar["radius_m"]
        # flown 60 m above the highest ground within 1 km, it is unseen (brute force) ...
        top = np.array(
            [
                grid.heights[
                    max(0, int(y / grid.res) - 4) : int(y / grid.res) + 5,
                    max(0, int(x / grid.res) - 4) : int(x / grid.res) + 5,
                ].max()
                for x, y in xy
            ]
        )
        low = np.column_stack([xy, top + u["min_agl_m"] + 60.0])
        assert not seen_points(grid, radar, low).any()
        # ... and 1500 m up it is seen
        assert seen_points(grid, radar, np.column_stack([xy, np.full(400, 1500.0)])).any()
        # around the full dome is at least 5 % longer than the straight line
        dome = json.loads(json.dumps(doc))
        d = next(t for t in dome["threats"] if t.get("line_of_sight"))
        for key in ("line_of_sight", "mast_m", "earth_curvature"):
            d.pop(key)
        bound = horizontal_lower_bound(build_scenario(parse_mission(dome)).uavs[0]).length
        assert bound >= 1.05 * float(np.linalg.norm(b - a))


def test_sight_build_with_no_radars_is_empty() -> None:
    assert len(Sight.build(())) == 0
