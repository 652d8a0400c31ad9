"""Line-of-sight radars in the objective and the report: a route's exposure above shadow surfaces.

A line-of-sight radar (:mod:`planner_core.model.line_of_sight`) sees the part of
a route that is within its range and above its shadow surface. The planner
keeps below the *planning surface*, the shadow raster lowered by the raster's
interpolation margin (:meth:`ShadowSurface.planning_raster`), so that the
final route is unseen by the exact per-point test too.

Per segment and radar, the part of the segment in range is the closed-form
chord of the range sphere; over it, the height above the planning surface
``g(t) = z(t) - S(x(t), y(t))`` is sampled at the DEM's spacing the way terrain
clearance is (:func:`planner_core.problem.kernels._terrain_terms_py`); a sample
above the surface makes the segment seen, and only where every sample is below
but within ``(lipschitz + |dz|/length) * step / 2`` of the surface is the chord
traced exactly, cell by cell
(:func:`planner_core.problem.kernels._segment_exact_py` over the raster), so the
seen / unseen verdict is exact over the bilinear planning surface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner_core.errors import InputError, ThreatError
from planner_core.model.jit import kernel
from planner_core.model.line_of_sight import ShadowSurface, shadow_surface
from planner_core.model.mission import Mission, SphereThreat
from planner_core.model.terrain import Terrain
from planner_core.model.threats import segment_sphere_clearance
from planner_core.problem.kernels import _segment_exact

__all__ = ["Exposure", "Sight", "build_sight", "sight_threat_names"]


def _chord_py(
    ax: float, ay: float, az: float, ddx: float, ddy: float, ddz: float, radar: np.ndarray
) -> tuple[float, float]:
    """``[t0, t1]`` of segment ``a + t d`` inside the range sphere (``t0 >= t1``: none)."""
    fx = ax - radar[0]
    fy = ay - radar[1]
    fz = az - radar[2]
    r = radar[3]
    aa = ddx * ddx + ddy * ddy + ddz * ddz
    bb = fx * ddx + fy * ddy + fz * ddz
    cc = fx * fx + fy * fy + fz * fz - r * r
    if aa == 0.0:
        return (0.0, 1.0) if cc <= 0.0 else (1.0, 0.0)
    disc = bb * bb - aa * cc
    if disc < 0.0:
        return 1.0, 0.0
    sq = math.sqrt(disc)
    return max((-bb - sq) / aa, 0.0), min((-bb + sq) / aa, 1.0)


_chord = kernel(_chord_py)


def _sight_terms_py(
    w: np.ndarray,
    rasters: np.ndarray,
    radars: np.ndarray,
    lipschitz: np.ndarray,
    x0: float,
    y0: float,
    dx: float,
    dy: float,
    spacing: float,
    max_samples: int,
    out: np.ndarray,
) -> None:
    """Per route and radar (pop, R, 3): exposure height, exposed length, max height (m).

    Column 0: the sum over segments of ``max(0, max g)`` over the segment's chord
    in range (``g`` the height above the planning surface: the samples' maximum
    where one of them is above the surface, so the verdict is certain, else the
    exact maximum where the samples come within the bound of it); column 1: the
    chord's length whose samples are above the surface, at least column 0 where
    the samples miss a short exposure (so it is 0 exactly when the route is unseen); column 2: the
    largest ``g`` over the route's chords in range, as column 0 computes it
    (-inf: never in range).
    """
    pop, n, _ = w.shape
    nr = radars.shape[0]
    _, ny, nx = rasters.shape
    fx_max = nx - 1.0
    fy_max = ny - 1.0
    for p in range(pop):
        for q in range(nr):
            out[p, q, 0] = 0.0
            out[p, q, 1] = 0.0
            out[p, q, 2] = -np.inf
        for m in range(n - 1):
            ax = w[p, m, 0]
            ay = w[p, m, 1]
            az = w[p, m, 2]
            ddx = w[p, m + 1, 0] - ax
            ddy = w[p, m + 1, 1] - ay
            ddz = w[p, m + 1, 2] - az
            for q in range(nr):
                t0, t1 = _chord(ax, ay, az, ddx, ddy, ddz, radars[q])
                if not t0 < t1 and not (t0 == t1 and ddx == 0.0 and ddy == 0.0):
                    continue
                sx = ax + t0 * ddx
                sy = ay + t0 * ddy
                sz = az + t0 * ddz
                ex = (t1 - t0) * ddx
                ey = (t1 - t0) * ddy
                ez = (t1 - t0) * ddz
                hlen = math.sqrt(ex * ex + ey * ey)
                slen = math.sqrt(hlen * hlen + ez * ez)
                k = int(math.ceil(hlen / spacing))  # noqa: RUF046 (numba: an int)
                if k < 1:
                    k = 1
                if k > max_samples:
                    k = max_samples
                inv_k = 1.0 / k
                fx0 = (sx - x0) / dx
                fy0 = (sy - y0) / dy
                hi = -np.inf
                above = 0
                for i in range(k + 1):
                    fx = min(max(fx0 + i * inv_k * ex / dx, 0.0), fx_max)
                    fy = min(max(fy0 + i * inv_k * ey / dy, 0.0), fy_max)
                    j = min(int(fx), nx - 2)
                    r = min(int(fy), ny - 2)
                    u = fx - j
                    v = fy - r
                    h00 = rasters[q, r, j]
                    h01 = rasters[q, r, j + 1]
                    h10 = rasters[q, r + 1, j]
                    h11 = rasters[q, r + 1, j + 1]
                    south = h00 + u * (h01 - h00)
                    north = h10 + u * (h11 - h10)
                    g = sz + i * inv_k * ez - (south + v * (north - south))
                    if g > 0.0 and i < k:
                        above += 1
                    hi = max(hi, g)
                slack = np.inf
                if hlen > 0.0:
                    slack = 0.5 * (lipschitz[q] + abs(ez) / hlen) * hlen * inv_k
                if -slack < hi <= 0.0:  # the samples pass, but only just: trace exactly
                    _, ex_hi, _ = _segment_exact(rasters[q], fx0, fy0, ex / dx, ey / dy, sz, ez)
                    hi = ex_hi
                out[p, q, 2] = max(out[p, q, 2], hi)
                if hi > 0.0:
                    out[p, q, 0] += hi
                    out[p, q, 1] += max(above * inv_k * slen, hi)


sight_terms_kernel = kernel(_sight_terms_py)


@dataclass(frozen=True)
class Exposure:
    """Whether one line-of-sight radar sees a route, and how much of it (feasibility report).

    ``seen``: some point of the route is in range and above the planning surface
    (the shadow raster minus its margin), or above the exact per-point shadow.
    ``exposed_m``: the length of route seen, by the exact per-point shadow,
    sampled at an eighth of the DEM's spacing. ``clearance_m``: the least
    height of the route below the planning surface while in range (negative:
    above it); for a route never in range, its distance from the range sphere.
    """

    name: str
    kind: str
    seen: bool
    exposed_m: float
    clearance_m: float


@dataclass(frozen=True, eq=False)
class Sight:
    """A mission's line-of-sight radars packed for the kernels.

    ``rasters`` (R, ny, nx): the planning surfaces; ``radars`` (R, 4): antenna
    ``x, y, z`` and range; ``lipschitz`` (R,): the steepest slope of each
    planning surface over its cells in range.
    """

    surfaces: tuple[ShadowSurface, ...]
    rasters: np.ndarray
    radars: np.ndarray
    lipschitz: np.ndarray

    @classmethod
    def build(cls, surfaces: tuple[ShadowSurface, ...]) -> Sight:
        if not surfaces:
            return cls((), np.zeros((0, 2, 2)), np.zeros((0, 4)), np.zeros(0))
        t = surfaces[0].terrain
        rasters = np.ascontiguousarray(np.stack([s.planning_raster() for s in surfaces]))
        radars = np.array([[*s.antenna, s.radius] for s in surfaces], dtype=float)
        lips = []
        for r in rasters:
            with np.errstate(invalid="ignore"):
                gx = np.abs(np.diff(r, axis=1)) / t.dx
                gy = np.abs(np.diff(r, axis=0)) / t.dy
            sx = float(np.max(gx[np.isfinite(gx)], initial=0.0))
            sy = float(np.max(gy[np.isfinite(gy)], initial=0.0))
            lips.append(math.hypot(sx, sy))
        return cls(surfaces, rasters, radars, np.array(lips))

    def __len__(self) -> int:
        return len(self.surfaces)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.surfaces)

    @property
    def radii(self) -> np.ndarray:
        return self.radars[:, 3].copy()

    def terms(self, w: np.ndarray, spacing: float, max_samples: int) -> np.ndarray:
        """Per route and radar (pop, R, 3): see :func:`_sight_terms_py`."""
        t = self.surfaces[0].terrain
        out = np.empty((w.shape[0], len(self.surfaces), 3))
        sight_terms_kernel(
            np.ascontiguousarray(w, dtype=np.float64),
            self.rasters,
            self.radars,
            self.lipschitz,
            t.x0,
            t.y0,
            t.dx,
            t.dy,
            float(spacing),
            int(max_samples),
            out,
        )
        return out

    def exposures(self, w: np.ndarray) -> tuple[Exposure, ...]:
        """The report's exposure of the route ``w`` (n, 3) to every radar."""
        from planner_core.problem.encoding import densify

        if not self.surfaces:
            return ()
        w = np.asarray(w, dtype=float)
        t = self.surfaces[0].terrain
        terms = self.terms(w[None], t.resolution / 8.0, 1 << 20)[0]
        pts = densify(w, t.resolution / 8.0)
        mid = 0.5 * (pts[1:] + pts[:-1])
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        out = []
        for q, s in enumerate(self.surfaces):
            seen = s.seen(mid) if len(mid) else np.zeros(0, dtype=bool)
            exposed = float(seg[seen].sum())
            clearance = float(-terms[q, 2])
            if not np.isfinite(clearance):  # never in range: how far out of it
                clearance = float(
                    segment_sphere_clearance(w[:-1], w[1:], s.antenna, s.radius).min()
                )
            out.append(
                Exposure(
                    s.name,
                    s.kind,
                    bool(terms[q, 2] > 0.0 or exposed > 0.0),
                    exposed,
                    clearance,
                )
            )
        return tuple(out)

    def seen_segments(self, w: np.ndarray) -> np.ndarray:
        """Whether some radar sees each segment of the route ``w`` (n, 3): (n - 1,) bool.

        A segment is seen when the report would say so of it alone (:meth:`exposures`).
        """
        w = np.asarray(w, dtype=float)
        return np.array(
            [any(e.seen for e in self.exposures(w[i : i + 2])) for i in range(len(w) - 1)],
            dtype=bool,
        )


def sight_threat_names(mission: Mission) -> list[tuple[int, str]]:
    """``(index, name)`` of the mission's line-of-sight threats (default names as elsewhere)."""
    return [
        (i, t.name or f"{t.kind}{i + 1}")
        for i, t in enumerate(mission.threats)
        if isinstance(t, SphereThreat) and t.line_of_sight
    ]


def build_sight(mission: Mission, terrain: Terrain) -> Sight:
    """The shadow surfaces of the mission's line-of-sight threats over ``terrain`` (cached).

    ``mast_m`` puts the antenna that high above the bilinear ground at
    ``center[:2]``; else ``center[2]`` is its altitude.

    Raises
    ------
    InputError
        ``threats[i].center`` when the antenna is off the map or below the ground.
    """
    surfaces = []
    for i, name in sight_threat_names(mission):
        t = mission.threats[i]
        assert isinstance(t, SphereThreat)
        x, y, z = (float(v) for v in t.center)
        if t.mast_m is not None:
            ground = float(terrain.elevation(np.array(x), np.array(y), out_of_map="nan"))
            if not np.isfinite(ground):
                raise InputError(f"threats[{i}].center", "the antenna is off the map")
            z = ground + float(t.mast_m)
        try:
            surfaces.append(
                shadow_surface(
                    terrain,
                    (x, y, z),
                    t.radius_m,
                    earth_curvature=t.earth_curvature,
                    name=name,
                    kind=t.kind,
                )
            )
        except ThreatError as exc:
            raise InputError(f"threats[{i}].{exc.field}", exc.reason) from None
    return Sight.build(tuple(surfaces))
