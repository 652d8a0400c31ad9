"""A deterministic reference planner: a lower bound on route length and a feasible route.

Both work in the horizontal plane, on the threats' *footprints* over the
altitudes the UAV can fly (:func:`flight_band`): a sphere cut at altitude ``z``
is a disc of radius ``sqrt(r^2 - (z - cz)^2)``; a no-fly cylinder is a disc of
its radius up to its top and nothing above it.

- :func:`horizontal_lower_bound`: every feasible route passes each point at an
  altitude in the band, so its ground track avoids each threat's *smallest*
  footprint over the band (a cylinder whose top lies below the band's top may be
  overflown and blocks nothing) and stays in the map. The exact shortest path
  around those discs inside the map
  (:func:`planner_core.search.visibility.shortest_path_among_discs`: tangent segments and
  arcs of the true circles; its blocking tests let a leg pass within ``1e-9`` of the
  map's size of a disc, which can only admit more, so round-off never drops the
  true path) is never longer than any feasible route's horizontal length: a lower
  bound. Without a
  ceiling, the band's top is the highest waypoint altitude of the encoding: the
  bound holds for the routes the planner can represent.
- :func:`reference_route`: the exact shortest path around the *largest*
  footprints, inflated by a margin, as a polyline that follows each arc by its
  circle's *circumscribed* polygon (edges tangent to the circle, so the polyline
  clears every disc at any altitude in the band), encoded in the UAV's decision vector
  (:meth:`RouteEncoding.encode`), with altitudes from a linear programme
  (:func:`assign_altitudes`: clearance, terrain band, pitch, ceiling, lowest
  height). The encoded route is checked with the feasibility report; when the
  chords between stations cut into a threat or a turn is too sharp, the margins
  of the threats concerned grow and the route is built again (a few times).
  The un-encoded ("dense") route is reported too: it shows whether a feasible
  route exists even when the optimizer's encoding cannot represent it.

Route lengths here are horizontal unless named otherwise.
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass
from typing import Literal

import numpy as np

from planner_core.errors import InputError
from planner_core.model.terrain import Terrain
from planner_core.model.threats import Cylinder, Sphere, ThreatSet
from planner_core.problem.encoding import RouteEncoding, densify
from planner_core.problem.objective import (
    FeasibilityReport,
    RouteProblem,
    UavLimits,
    feasibility_report,
)
from planner_core.problem.scenario import UavProblem
from planner_core.search.lp import solve_lp
from planner_core.search.visibility import RELATIVE_EPS, shortest_path_among_discs

#: Edges per full turn of the polyline that follows the reference route's arcs.
DEFAULT_ARC_SIDES = 256
#: Rebuilds of the encoded route with grown margins before giving up.
DEFAULT_ATTEMPTS = 12
#: Clearance (m) kept above ``min_agl`` and below ``max_agl`` and the ceiling.
AGL_MARGIN_M = 0.5


@dataclass(frozen=True)
class Disc:
    """A threat's footprint: a disc ``(center, radius)`` in the plane, m."""

    center: tuple[float, float]
    radius: float
    threat: int  # index in the ThreatSet
    name: str

    def __post_init__(self) -> None:
        if not np.isfinite(self.radius) or self.radius <= 0:
            raise InputError("radius", f"must be finite and > 0, got {self.radius}")


def flight_band(
    encoding: RouteEncoding, terrain: Terrain, limits: UavLimits
) -> tuple[float, float]:
    """Altitudes (m above MSL) a feasible route of this encoding can reach: ``(low, high)``.

    ``low``: the lowest terrain plus ``min_agl``. ``high``: the top of the
    waypoint altitude range (above the highest terrain in ``"agl"`` mode), capped by
    the ceiling and by the highest terrain plus ``max_agl``; never below the start
    or the goal.
    """
    z_hi = encoding.altitude_bounds[1]
    top = terrain.max_elevation + z_hi if encoding.ground is not None else z_hi
    if limits.max_altitude is not None:
        top = min(top, limits.max_altitude)
    if limits.max_agl is not None:
        top = min(top, terrain.max_elevation + limits.max_agl)
    top = max(top, float(encoding.start[2]), float(encoding.goal[2]))
    return float(terrain.min_elevation + limits.min_agl), float(top)


def footprint_discs(
    threats: ThreatSet, band: tuple[float, float], which: Literal["min", "max"]
) -> list[Disc]:
    """Each threat's smallest (``"min"``) or largest (``"max"``) footprint over ``band``.

    A sphere whose every cut in the band is empty gives no disc. A cylinder gives
    its full disc, for ``"min"`` only when its top is at or above the band's top
    (it cannot be overflown), for ``"max"`` when its top is at or above the band's
    bottom (some altitude in the band is inside it).
    """
    lo, hi = band
    out: list[Disc] = []
    for k, t in enumerate(threats.threats):
        if isinstance(t, Sphere):
            cz = t.center[2]
            # distance from the centre's altitude to the band's farthest / nearest point
            far, near = max(abs(lo - cz), abs(hi - cz)), max(lo - cz, 0.0, cz - hi)
            dz = far if which == "min" else near
            if dz < t.radius:
                rho = float(np.sqrt(t.radius**2 - dz**2))
                out.append(Disc((t.center[0], t.center[1]), rho, k, t.name))
        elif isinstance(t, Cylinder):
            blocks = t.height >= hi if which == "min" else t.height >= lo
            if blocks:
                out.append(Disc(t.center, t.radius, k, t.name))
    return out


@dataclass(frozen=True)
class LowerBound:
    """The horizontal lower bound of one UAV's route length.

    ``length`` is ``inf`` (and ``path`` None) when no route leads around the footprints.
    ``path`` holds the start, the tangent points and the goal (the arcs between
    them are not sampled).
    """

    length: float
    path: np.ndarray | None  # (k, 2)
    straight: float  # start-goal distance, m
    band: tuple[float, float]
    obstacles: tuple[str, ...]


def horizontal_lower_bound(up: UavProblem) -> LowerBound:
    """A lower bound on the horizontal length of every feasible route of ``up`` (m).

    The exact shortest path around the smallest footprint discs in the map.
    """
    enc, prob = up.encoding, up.problem
    band = flight_band(enc, prob.terrain, prob.limits)
    discs = footprint_discs(prob.threats, band, "min")
    bounds = prob.terrain.bounds
    size = max(bounds[2] - bounds[0], bounds[3] - bounds[1])
    exact = shortest_path_among_discs(
        enc.start[:2],
        enc.goal[:2],
        np.array([d.center for d in discs], dtype=float).reshape(-1, 2),
        np.array([d.radius for d in discs], dtype=float),
        bounds,
        tol=RELATIVE_EPS * size,
    )
    return LowerBound(
        length=np.inf if exact is None else exact.length,
        path=None if exact is None else exact.vertices,
        straight=enc.axis_length,
        band=band,
        obstacles=tuple(d.name for d in discs),
    )


# --------------------------------------------------------------------------- altitudes


def _sample_fractions(h: float, spacings: tuple[float, ...], max_samples: int | None) -> np.ndarray:
    """Fractions in [0, 1] of a segment of horizontal length ``h`` where ground is checked."""
    parts = [np.array([0.0, 1.0])]
    for k, s in enumerate(spacings):
        c = max(1, int(np.ceil(h / s)))
        if k == 0 and max_samples is not None:
            c = min(c, max_samples)
        parts.append(np.arange(c + 1) / c)
    return np.unique(np.concatenate(parts))


def assign_altitudes(
    xy: np.ndarray,
    z_start: float,
    z_goal: float,
    terrain: Terrain,
    limits: UavLimits,
    bounds: np.ndarray,
    *,
    max_samples: int | None = None,
) -> tuple[np.ndarray, float]:
    """The lowest altitude profile of a ground track that meets the vertical limits.

    A linear programme over the interior vertices' altitudes (HiGHS): minimize their
    sum (the height cost) subject to ``min_agl`` (and ``max_agl``) at sample points
    along every segment (the DEM's spacing, a quarter and an eighth of it: the
    objective's and the report's sample points are among them), the pitch limit of
    every segment and per-vertex ``bounds``. One slack ``s >= 0``, heavily penalized,
    relaxes the clearance and band constraints so that the programme always has a
    solution.

    Parameters
    ----------
    xy : (n, 2) ground track, start first, goal last, n >= 2.
    z_start, z_goal : fixed end altitudes, m above MSL.
    terrain, limits : the DEM and the UAV's limits.
    bounds : (n - 2, 2) lowest and highest altitude of each interior vertex, m.
    max_samples : cap on the DEM-spacing sample count per segment (the objective's).

    Returns
    -------
    z : (n,) altitudes, m above MSL (the clipped ground-following profile if the
        programme fails).
    slack : the clearance/band shortfall, m (0 when every vertical limit holds;
        ``inf`` if the programme failed).
    """
    xy = np.asarray(xy, dtype=float)
    n = xy.shape[0]
    nv = n - 2
    if nv == 0:
        return np.array([z_start, z_goal]), 0.0
    seg = np.diff(xy, axis=0)
    h = np.hypot(seg[:, 0], seg[:, 1])
    res = terrain.resolution
    spacings = (res, res / 4.0, res / 8.0)
    rows_k: list[np.ndarray] = []
    rows_t: list[np.ndarray] = []
    for k in range(n - 1):  # one small array per segment; the LP itself is vectorized
        t = _sample_fractions(float(h[k]), spacings, max_samples)
        rows_k.append(np.full(t.size, k))
        rows_t.append(t)
    kk = np.concatenate(rows_k)
    tt = np.concatenate(rows_t)
    pts = xy[kk] + tt[:, None] * seg[kk]
    ground = terrain.elevation(pts[:, 0], pts[:, 1], out_of_map="clip")
    margin = AGL_MARGIN_M
    if limits.max_agl is not None:
        margin = min(margin, 0.05 * (limits.max_agl - limits.min_agl))
    m = kk.size
    # z(point) = (1 - t) z_k + t z_{k+1}; vertex j is variable j - 1 (1 <= j <= n - 2)
    a_w, b_w = 1.0 - tt, tt
    fixed = np.where(kk == 0, a_w * z_start, 0.0) + np.where(kk + 1 == n - 1, b_w * z_goal, 0.0)
    cols, vals, rows = [], [], []
    for j, w in ((kk, a_w), (kk + 1, b_w)):
        inner = (j >= 1) & (j <= n - 2)
        rows.append(np.flatnonzero(inner))
        cols.append(j[inner] - 1)
        vals.append(w[inner])
    r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    slack_col = nv
    blocks_r, blocks_c, blocks_v, rhs = [], [], [], []
    # clearance: -z(point) - s <= -(ground + min_agl + margin)
    blocks_r += [r, np.arange(m)]
    blocks_c += [c, np.full(m, slack_col)]
    blocks_v += [-v, -np.ones(m)]
    rhs.append(-(ground + limits.min_agl + margin) + fixed)
    offset = m
    if limits.max_agl is not None:  # band: z(point) - s <= ground + max_agl - margin
        blocks_r += [r + offset, np.arange(m) + offset]
        blocks_c += [c, np.full(m, slack_col)]
        blocks_v += [v, -np.ones(m)]
        rhs.append(ground + limits.max_agl - margin - fixed)
        offset += m
    # pitch: +-(z_{k+1} - z_k) <= tan(max_pitch) * h_k
    slope = np.tan(limits.max_pitch) * h * (1.0 - 1e-9)
    z_fixed = np.zeros(n)
    z_fixed[0], z_fixed[-1] = z_start, z_goal
    for sign in (1.0, -1.0):
        k = np.arange(n - 1)
        for j, coef in ((k + 1, sign), (k, -sign)):
            inner = (j >= 1) & (j <= n - 2)
            blocks_r.append(offset + k[inner])
            blocks_c.append(j[inner] - 1)
            blocks_v.append(np.full(int(inner.sum()), coef))
        known = sign * (z_fixed[k + 1] * ((k + 1) == n - 1) - z_fixed[k] * (k == 0))
        rhs.append(slope - known)
        offset += n - 1
    b = np.concatenate(rhs)
    lo_b = np.asarray(bounds, dtype=float).reshape(nv, 2)
    cost = np.ones(nv + 1)
    cost[slack_col] = 1e4 * max(n, 1)
    sol = solve_lp(
        cost,
        np.concatenate(blocks_r),
        np.concatenate(blocks_c),
        np.concatenate(blocks_v),
        b,
        np.append(lo_b[:, 0], 0.0),
        np.append(lo_b[:, 1], np.inf),
    )
    if not sol.optimal or sol.x is None:
        ground_v = terrain.elevation(xy[1:-1, 0], xy[1:-1, 1], out_of_map="clip")
        inner = np.clip(ground_v + limits.min_agl + margin, lo_b[:, 0], lo_b[:, 1])
        return np.concatenate([[z_start], inner, [z_goal]]), float("inf")
    z = np.concatenate([[z_start], sol.x[:nv], [z_goal]])
    return z, float(max(sol.x[slack_col], 0.0))


# --------------------------------------------------------------------------- the route


@dataclass(frozen=True)
class ReferenceRoute:
    """The reference planner's result for one UAV.

    ``x``/``waypoints``/``report`` are the route encoded in the optimizer's decision
    vector (``feasible`` is its report's verdict, and ``objective_violations`` the
    count the optimizer's objective sees); ``dense_*`` the un-encoded route
    (the path around the barely inflated discs, densified to the station spacing).
    ``margins`` are the final inflation of each obstacle disc (m), ``attempts`` the
    encodings tried.
    """

    feasible: bool
    x: np.ndarray  # (2*D,)
    waypoints: np.ndarray  # (D + 2, 3)
    report: FeasibilityReport
    objective_violations: int
    cost: float
    dense_waypoints: np.ndarray | None  # (m, 3)
    dense_report: FeasibilityReport | None
    lower_bound: LowerBound
    obstacles: tuple[str, ...]
    margins: np.ndarray
    attempts: int
    seconds: float
    note: str

    @property
    def horizontal_length(self) -> float:
        return self.report.horizontal_length_m

    @property
    def ratio(self) -> float:
        """Horizontal length of the encoded route over the lower bound."""
        return self.horizontal_length / self.lower_bound.length


def _vertex_bounds(
    xy: np.ndarray, band: tuple[float, float], enc: RouteEncoding | None
) -> np.ndarray:
    """(n, 2) altitude bounds of the interior vertices of a track ``(n + 2, 2)``."""
    b = np.tile(np.array(band, dtype=float), (xy.shape[0] - 2, 1))
    if enc is not None:
        lo, hi = enc.altitude_bounds
        base = enc.ground(xy[1:-1, 0], xy[1:-1, 1]) if enc.ground is not None else 0.0
        b[:, 0] = np.maximum(b[:, 0], base + lo)
        b[:, 1] = np.minimum(b[:, 1], base + hi)
        b[:, 1] = np.maximum(b[:, 1], b[:, 0])
    return b


def _turns(xy: np.ndarray) -> np.ndarray:
    """Turn angle (rad) at each interior vertex of a track ``(n, 2)``: shape (n - 2,)."""
    d = np.diff(xy, axis=0)
    u, v = d[:-1], d[1:]
    den = np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1)
    cos = np.where(den > 0, (u * v).sum(axis=1) / np.where(den > 0, den, 1.0), 1.0)
    return np.arccos(np.clip(cos, -1.0, 1.0))


def _encode_track(up: UavProblem, path: np.ndarray, band: tuple[float, float]) -> np.ndarray:
    """A 2D path -> the decision vector: offsets at the stations, altitudes by LP."""
    enc, prob = up.encoding, up.problem
    d = enc.n_waypoints
    poly = np.column_stack([path, np.zeros(len(path))])
    offsets = enc.encode(poly)[:d]
    xy = np.vstack([enc.start[:2], enc.base + offsets[:, None] * enc.normal, enc.goal[:2]])
    z, _ = assign_altitudes(
        xy,
        float(enc.start[2]),
        float(enc.goal[2]),
        prob.terrain,
        prob.limits,
        _vertex_bounds(xy, band, enc),
        max_samples=prob.max_samples,
    )
    alts = z[1:-1]
    if enc.ground is not None:
        alts = alts - enc.ground(xy[1:-1, 0], xy[1:-1, 1])
    return np.clip(np.concatenate([offsets, alts]), enc.lower, enc.upper)


def _dense_route(
    up: UavProblem, path: np.ndarray, band: tuple[float, float]
) -> tuple[np.ndarray, FeasibilityReport]:
    """A 2D path densified to the station spacing, with LP altitudes, and its report."""
    enc, prob = up.encoding, up.problem
    gap = enc.axis_length / (enc.n_waypoints + 1)
    xy = densify(np.column_stack([path, np.zeros(len(path))]), gap)[:, :2]
    z, _ = assign_altitudes(
        xy,
        float(enc.start[2]),
        float(enc.goal[2]),
        prob.terrain,
        prob.limits,
        _vertex_bounds(xy, band, None),
    )
    w = np.column_stack([xy, z])
    return w, feasibility_report(w, prob.terrain, prob.threats, prob.limits, sight=prob.sight)


def _initial_margins(discs: list[Disc], gap: float) -> np.ndarray:
    """Inflation that keeps station chords of an arc around each disc outside it.

    A chord between points ``phi = gap / r`` apart on a circle of radius ``R``
    sags to ``R cos(phi / 2)``; the margin makes that at least ``r`` (plus 0.1 %).
    """
    r = np.array([d.radius for d in discs], dtype=float)
    phi = np.minimum(gap / np.maximum(r, 1e-9), 2.0)
    return r * (1.0 / np.cos(phi / 2.0) - 1.0) + 1e-3 * r


def _grow(
    margins: np.ndarray,
    discs: list[Disc],
    report: FeasibilityReport,
    waypoints: np.ndarray,
    max_turn: float,
) -> bool:
    """Grow the margins of the discs behind the violations (in place); False if none apply."""
    grew = False
    depth = {c.name: -c.margin for c in report.checks if c.name.startswith("threat:")}
    for k, d in enumerate(discs):
        v = depth.get(f"threat:{d.name}", 0.0)
        if v > 0:
            margins[k] = 1.5 * margins[k] + 2.0 * v
            grew = True
    if "turn" in report.violated and discs:
        xy = waypoints[:, :2]
        sharp = np.flatnonzero(_turns(xy) > max_turn) + 1
        centres = np.array([d.center for d in discs])
        radii = np.array([d.radius for d in discs]) + margins
        for i in sharp:
            gapd = np.linalg.norm(centres - xy[i], axis=1) - radii
            k = int(np.argmin(gapd))
            margins[k] = 1.5 * margins[k] + 0.05 * discs[k].radius
            grew = True
    return grew


def _inside_start_or_goal(up: UavProblem, discs: list[Disc], margins: np.ndarray) -> None:
    """Shrink margins (in place) so the start and goal lie outside every inflated disc."""
    ends = np.array([up.encoding.start[:2], up.encoding.goal[:2]])
    for k, d in enumerate(discs):
        dist = float(np.min(np.linalg.norm(ends - np.array(d.center), axis=1)))
        room = dist * (1.0 - 1e-9) - d.radius
        margins[k] = max(0.0, min(margins[k], room))


def reference_route(
    up: UavProblem, arc_sides: int = DEFAULT_ARC_SIDES, attempts: int = DEFAULT_ATTEMPTS
) -> ReferenceRoute:
    """The reference planner's route for one UAV (deterministic).

    ``arc_sides``: edges per full turn of the polyline along the arcs of the exact
    path around the inflated discs. Returns the first feasible encoded route, or
    else the best attempt (fewest violated constraints, then lowest cost), with a
    note saying why it stopped.
    """
    if arc_sides < 8:
        raise InputError("arc_sides", f"must be at least 8, got {arc_sides}")
    t0 = time.perf_counter()
    enc, prob = up.encoding, up.problem
    bound = horizontal_lower_bound(up)
    band = flight_band(enc, prob.terrain, prob.limits)
    discs = footprint_discs(prob.threats, band, "max")
    xmin, ymin, xmax, ymax = prob.terrain.bounds
    inset = min(prob.terrain.resolution * 1e-3, 1e-3 * (xmax - xmin))
    box = (xmin + inset, ymin + inset, xmax - inset, ymax - inset)
    start, goal = enc.start[:2], enc.goal[:2]
    centres = np.array([d.center for d in discs], dtype=float).reshape(-1, 2)
    radii = np.array([d.radius for d in discs], dtype=float)

    def around(margins: np.ndarray) -> np.ndarray | None:
        """The exact path around the inflated discs as a polyline (k, 2), or None."""
        _inside_start_or_goal(up, discs, margins)
        sp = shortest_path_among_discs(start, goal, centres, radii + margins, box)
        return None if sp is None else sp.polyline(2.0 * np.pi / arc_sides)

    tight = around(np.full(len(discs), 1e-6) * radii)
    dense_w, dense_rep = (None, None) if tight is None else _dense_route(up, tight, band)
    gap = enc.axis_length / (enc.n_waypoints + 1)
    margins = _initial_margins(discs, gap)
    x = np.clip(0.5 * (enc.lower + enc.upper), enc.lower, enc.upper)
    x[: enc.n_waypoints] = 0.0  # the straight line, if no path is found at all
    used = margins
    best: tuple[tuple[int, int, float], np.ndarray, np.ndarray] | None = None
    stop = f"still infeasible after {attempts} attempts"
    tried = 0
    while tried < attempts:
        tried += 1
        path = around(margins)
        if path is None:
            stop = "no path around the inflated footprints"
            break
        cand = _encode_track(up, path, band)
        rep = prob.report(cand)
        cost = float(prob.evaluate(cand[None]).cost[0])
        rank = (0 if rep.feasible else 1, len(rep.violated), cost)
        if best is None or rank < best[0]:
            best = (rank, cand, margins.copy())
        if rep.feasible:
            break
        if not _grow(margins, discs, rep, enc.decode(cand), prob.limits.max_turn):
            stop = "margins cannot mend " + ", ".join(rep.violated)
            break
    if best is not None:
        x, used = best[1], best[2]
    rep = prob.report(x)
    ev = prob.evaluate(x[None])
    return ReferenceRoute(
        feasible=rep.feasible,
        x=x,
        waypoints=enc.decode(x),
        report=rep,
        objective_violations=int(ev.violations[0]),
        cost=float(ev.cost[0]),
        dense_waypoints=dense_w,
        dense_report=dense_rep,
        lower_bound=bound,
        obstacles=tuple(d.name for d in discs),
        margins=used,
        attempts=tried,
        seconds=time.perf_counter() - t0,
        note="" if rep.feasible else f"{stop}; returned route violates {', '.join(rep.violated)}",
    )


_CACHE: weakref.WeakKeyDictionary[RouteProblem, ReferenceRoute] = weakref.WeakKeyDictionary()


def cached_reference_route(up: UavProblem) -> ReferenceRoute:
    """:func:`reference_route` of ``up``, computed once per problem object."""
    ref = _CACHE.get(up.problem)
    if ref is None:
        ref = reference_route(up)
        _CACHE[up.problem] = ref
    return ref


def warm_start_seeds(up: UavProblem) -> np.ndarray:
    """Decision vectors to seed the optimizer's first moths with: shape (1, 2*D).

    The encoded reference route (feasible or, if none was found, the last tried).
    """
    return cached_reference_route(up).x[None, :].copy()


__all__ = [
    "Disc",
    "LowerBound",
    "ReferenceRoute",
    "assign_altitudes",
    "cached_reference_route",
    "flight_band",
    "footprint_discs",
    "horizontal_lower_bound",
    "reference_route",
    "warm_start_seeds",
]
