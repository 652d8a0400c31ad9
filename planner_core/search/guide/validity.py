"""Exact validity of one route segment, compiled: the guide planner's only test of a move.

A segment ``a -> b`` is *valid* with margins ``(m_agl, m_band, m_threat)`` when

- its height above the bilinear ground is at least ``min_agl + m_agl`` and (with a
  band) at most ``max_agl - m_band`` everywhere: traced cell by cell with
  :func:`planner_core.problem.kernels._segment_exact`, called with the very
  arguments the feasibility report passes it, so the two agree to the last bit;
- it keeps out of every sphere grown by ``m_threat`` (closed-form distance from
  the centre to the segment) and out of every no-fly cylinder grown by
  ``m_threat`` in radius and top (closed form, the part of the segment at or
  below the grown top); a point outside the grown solid has a signed distance of
  more than ``m_threat`` to the threat, so the report's clearance is positive;
- it keeps out of every airspace zone grown by ``m_threat`` horizontally and
  vertically, the exact test of :func:`planner_core.model.zones.zones_touch`
  (the one the report's zone clearance is the bisection of);
- it keeps ``m_threat`` below every line-of-sight radar's planning surface while
  in its range (:func:`planner_core.search.guide.sight.segment_sight_ok`);
- its pitch ``atan2(|dz|, horizontal length)`` is at most the limit:
  ``|dz| <= tan_pitch * horizontal length`` (``tan_pitch`` a hair below the limit);
- both ends lie inside the map rectangle and at or below the ceiling (a
  segment's highest point is an end point).

Turns are a property of two segments; :func:`turn_ok` checks them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner_core.model.jit import kernel
from planner_core.model.terrain import Terrain
from planner_core.model.threats import Cylinder, Sphere, ThreatSet
from planner_core.model.zones import Zone, pack, zones_touch
from planner_core.problem.kernels import _cylinder_rho, _segment_exact
from planner_core.problem.objective import UavLimits
from planner_core.problem.sight import Sight
from planner_core.search.guide.sight import segment_sight_ok, sight_block

#: Relative slack below the pitch limit's tangent, so the report's degrees comparison holds.
PITCH_SLACK = 1e-9


@dataclass(frozen=True)
class Margins:
    """Safety margins of a segment test: terrain (m), band (m), threats (m), pitch factor."""

    agl: float
    band: float
    threat: float
    pitch: float  # fraction of tan(max_pitch) a segment may use, <= 1 - PITCH_SLACK


#: Margins of the route the guide returns: tiny, the exact test does the rest.
FINAL = Margins(agl=0.05, band=0.05, threat=0.01, pitch=1.0 - PITCH_SLACK)
#: Margins of the search and the smoothing: room for the final fillets to cut corners.
COMFORT = Margins(agl=1.0, band=1.0, threat=2.0, pitch=0.97)


@dataclass(frozen=True, eq=False)
class World:
    """Everything a segment test needs, packed for the compiled kernels.

    ``params`` is ``[x0, y0, dx, dy, min_agl, max_agl (inf: none), ceiling (inf: none),
    tan_pitch, xmin, ymin, xmax, ymax]`` followed by the line-of-sight radars' block
    (:mod:`planner_core.search.guide.sight`); ``spheres`` (S, 4) rows ``x, y, z, r``;
    ``cylinders`` (C, 4) rows ``x, y, r, top``; ``zones`` the zones packed by
    :func:`planner_core.model.zones.pack` (their AGL limits over ``heights``, whose
    grid is ``params[:4]``); ``order`` the threat index of each packed row, spheres,
    cylinders, then zones.
    """

    heights: np.ndarray
    params: np.ndarray
    spheres: np.ndarray
    cylinders: np.ndarray
    zones: np.ndarray
    order: np.ndarray  # (S + C + Z,) ThreatSet index of each packed row
    terrain: Terrain
    threats: ThreatSet
    limits: UavLimits
    sight: Sight | None = None

    @classmethod
    def build(
        cls, terrain: Terrain, threats: ThreatSet, limits: UavLimits, sight: Sight | None = None
    ) -> World:
        sph = [(i, t) for i, t in enumerate(threats.threats) if isinstance(t, Sphere)]
        cyl = [(i, t) for i, t in enumerate(threats.threats) if isinstance(t, Cylinder)]
        spheres = np.array([[*t.center, t.radius] for _, t in sph], dtype=float).reshape(-1, 4)
        cylinders = np.array(
            [[*t.center, t.radius, t.height] for _, t in cyl], dtype=float
        ).reshape(-1, 4)
        xmin, ymin, xmax, ymax = terrain.bounds
        params = np.array(
            [
                terrain.x0,
                terrain.y0,
                terrain.dx,
                terrain.dy,
                limits.min_agl,
                np.inf if limits.max_agl is None else limits.max_agl,
                np.inf if limits.max_altitude is None else limits.max_altitude,
                math.tan(limits.max_pitch),
                xmin,
                ymin,
                xmax,
                ymax,
            ]
        )
        params = np.concatenate([params, sight_block(sight)])
        zon = [(i, t) for i, t in enumerate(threats.threats) if isinstance(t, Zone)]
        order = np.array([i for i, _ in (*sph, *cyl, *zon)], dtype=np.int64)
        heights = np.ascontiguousarray(terrain.heights, dtype=np.float64)
        zones = pack([t for _, t in zon])
        return cls(
            heights, params, spheres, cylinders, zones, order, terrain, threats, limits, sight
        )

    def without(self, threat_rows: np.ndarray) -> World:
        """The same world without the packed threat rows ``threat_rows`` (bool mask, S + C + Z)."""
        ns = self.spheres.shape[0]
        nc = self.cylinders.shape[0]
        keep = ~np.asarray(threat_rows, dtype=bool)
        kept_zones = [self.threats.threats[int(k)] for k in self.order[ns + nc :][keep[ns + nc :]]]
        return World(
            self.heights,
            self.params,
            self.spheres[keep[:ns]],
            self.cylinders[keep[ns : ns + nc]],
            pack(kept_zones),  # type: ignore[arg-type]
            self.order[keep],
            self.terrain,
            self.threats,
            self.limits,
            self.sight,
        )

    def margins(self, m: Margins) -> np.ndarray:
        """``[m_agl, m_band, m_threat, tan_pitch_allowed]`` for the kernels."""
        return np.array([m.agl, m.band, m.threat, m.pitch * self.params[7]])


def _segment_ok_py(
    ax: float,
    ay: float,
    az: float,
    bx: float,
    by: float,
    bz: float,
    heights: np.ndarray,
    params: np.ndarray,
    spheres: np.ndarray,
    cylinders: np.ndarray,
    zones: np.ndarray,
    margins: np.ndarray,
) -> bool:
    """Whether segment ``a -> b`` is valid (see the module docstring)."""
    x0, y0, dx, dy = params[0], params[1], params[2], params[3]
    min_agl, max_agl, ceiling = params[4], params[5], params[6]
    if not (params[8] <= ax <= params[10] and params[9] <= ay <= params[11]):
        return False
    if not (params[8] <= bx <= params[10] and params[9] <= by <= params[11]):
        return False
    if az > ceiling or bz > ceiling:
        return False
    ddx = bx - ax
    ddy = by - ay
    ddz = bz - az
    hh = ddx * ddx + ddy * ddy
    hlen = math.sqrt(hh)
    if abs(ddz) > margins[3] * hlen:
        return False
    m_thr = margins[2]
    dd = hh + ddz * ddz
    for s in range(spheres.shape[0]):
        cx = spheres[s, 0] - ax
        cy = spheres[s, 1] - ay
        cz = spheres[s, 2] - az
        t = 0.0
        if dd > 0.0:
            t = min(max((cx * ddx + cy * ddy + cz * ddz) / dd, 0.0), 1.0)
        ex = ddx * t - cx
        ey = ddy * t - cy
        ez = ddz * t - cz
        if math.sqrt(ex * ex + ey * ey + ez * ez) <= spheres[s, 3] + m_thr:
            return False
    for c in range(cylinders.shape[0]):  # outside the cylinder grown by m_thr
        top = cylinders[c, 3] + m_thr
        rho = _cylinder_rho(ax, ay, az, ddx, ddy, ddz, cylinders[c, 0], cylinders[c, 1], top)
        if rho <= cylinders[c, 2] + m_thr:
            return False
    if zones.shape[0] and zones_touch(zones, ax, ay, az, bx, by, bz, heights, params[:4], m_thr):
        return False
    lo_agl, hi_agl, _ = _segment_exact(
        heights, (ax - x0) / dx, (ay - y0) / dy, (bx - ax) / dx, (by - ay) / dy, az, ddz
    )
    if not lo_agl - min_agl >= margins[0]:
        return False
    if not max_agl - hi_agl >= margins[1]:
        return False
    return segment_sight_ok(ax, ay, az, ddx, ddy, ddz, heights, params, m_thr)


segment_ok = kernel(_segment_ok_py)


def _path_ok_py(
    w: np.ndarray,
    heights: np.ndarray,
    params: np.ndarray,
    spheres: np.ndarray,
    cylinders: np.ndarray,
    zones: np.ndarray,
    margins: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out[i]``: whether segment ``w[i] -> w[i + 1]`` of the polyline ``w`` (n, 3) is valid."""
    for i in range(w.shape[0] - 1):
        out[i] = segment_ok(
            w[i, 0],
            w[i, 1],
            w[i, 2],
            w[i + 1, 0],
            w[i + 1, 1],
            w[i + 1, 2],
            heights,
            params,
            spheres,
            cylinders,
            zones,
            margins,
        )


path_ok_kernel = kernel(_path_ok_py)


def _fan_ok_py(
    a: np.ndarray,
    pts: np.ndarray,
    reverse: bool,
    heights: np.ndarray,
    params: np.ndarray,
    spheres: np.ndarray,
    cylinders: np.ndarray,
    zones: np.ndarray,
    margins: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out[i]``: whether segment ``a -> pts[i]`` (``reverse``: ``pts[i] -> a``) is valid."""
    for i in range(pts.shape[0]):
        p = a
        q = pts[i]
        if reverse:
            p = pts[i]
            q = a
        out[i] = segment_ok(
            p[0], p[1], p[2], q[0], q[1], q[2], heights, params, spheres, cylinders, zones, margins
        )


fan_ok_kernel = kernel(_fan_ok_py)


def segments_valid(world: World, w: np.ndarray, margins: Margins) -> np.ndarray:
    """Whether each segment of the polyline ``w`` (n, 3) is valid: (n - 1,) bool."""
    w = np.ascontiguousarray(w, dtype=np.float64)
    out = np.zeros(max(w.shape[0] - 1, 0), dtype=np.bool_)
    path_ok_kernel(
        w,
        world.heights,
        world.params,
        world.spheres,
        world.cylinders,
        world.zones,
        world.margins(margins),
        out,
    )
    return out


def fan_valid(
    world: World, a: np.ndarray, pts: np.ndarray, margins: Margins, *, reverse: bool = False
) -> np.ndarray:
    """Whether each segment ``a -> pts[i]`` (``reverse``: ``pts[i] -> a``) is valid: (m,) bool."""
    pts = np.ascontiguousarray(pts, dtype=np.float64).reshape(-1, 3)
    out = np.zeros(pts.shape[0], dtype=np.bool_)
    fan_ok_kernel(
        np.ascontiguousarray(a, dtype=np.float64),
        pts,
        reverse,
        world.heights,
        world.params,
        world.spheres,
        world.cylinders,
        world.zones,
        world.margins(margins),
        out,
    )
    return out


def turn_angles(w: np.ndarray) -> np.ndarray:
    """Horizontal turn (rad) at each interior vertex of ``w`` (n, 3): (n - 2,).

    The report's formula: ``arccos(u.v / (|u||v|))``, 0 where a segment has no
    horizontal extent.
    """
    d = np.diff(np.asarray(w, dtype=float)[:, :2], axis=0)
    u, v = d[:-1], d[1:]
    den = np.hypot(u[:, 0], u[:, 1]) * np.hypot(v[:, 0], v[:, 1])
    dot = (u * v).sum(axis=1)
    cos = np.where(den > 0, dot / np.where(den > 0, den, 1.0), 1.0)
    return np.arccos(np.clip(cos, -1.0, 1.0))


def endpoint_margins(world: World, p: np.ndarray, m: Margins) -> Margins:
    """``m`` shrunk so that a segment from the start or goal ``p`` can pass the test.

    A start flown exactly at ``min_agl`` (or touching a threat's margin) cannot keep
    a margin it does not have itself; the margins shrink to half its own slack.
    """
    x0, y0, dx, dy = world.params[:4]
    lo, hi, _ = _segment_exact(
        world.heights, (p[0] - x0) / dx, (p[1] - y0) / dy, 0.0, 0.0, float(p[2]), 0.0
    )
    agl_slack = max(lo - world.limits.min_agl, 0.0)
    band_slack = np.inf if world.limits.max_agl is None else max(world.limits.max_agl - hi, 0.0)
    thr = m.threat
    if len(world.threats):
        c = float(world.threats.clearance(p[None], p[None]).min())
        thr = min(thr, max(0.5 * c, 0.0))
    return Margins(
        agl=min(m.agl, 0.5 * agl_slack),
        band=min(m.band, 0.5 * band_slack),
        threat=thr,
        pitch=m.pitch,
    )
