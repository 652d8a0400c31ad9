"""Line of sight over the terrain: a ground radar's shadow surface, computed once and cached.

A line-of-sight radar (a ``radar`` or ``sam`` threat with ``line_of_sight``)
*sees* a point ``p`` when ``p`` lies within ``radius`` of the antenna ``a`` (3D
distance) and the straight segment ``a -> p`` stays strictly above the bilinear
ground everywhere between them. With ``earth_curvature`` the ground along the
ray is lowered by the 4/3 effective-earth refraction model, the parabolic form
``s^2 / (2 k R_e)`` (``s`` the horizontal distance from the antenna,
``k = 4/3``, ``R_e = 6 371 km``), and the target's own altitude likewise.

Seeing is monotone in altitude: the higher ``p`` above a ground point, the
steeper the ray, so every ground point ``(x, y)`` has a *lowest visible
altitude* ``z*(x, y)`` (the ray grazing the highest obstruction, or the
ground itself at the target): ``p`` is seen iff it is in range and
``z > z*(x, y)``. With ``s = t D`` (``D`` the horizontal distance to the
target, ``t`` in ``(0, 1]``) and ``g(t)`` the (curvature-lowered) ground
along the ray,

    z*(x, y) = a_z + sup_t (g(t) - a_z) / t + D^2 / (2 k R_e).

:func:`shadow_surface` computes ``z*`` at every DEM grid point inside the
radar's range (the *shadow raster*) and :meth:`ShadowSurface.lowest_visible`
interpolates it bilinearly, on the DEM's own grid, so that a route segment is
traced against it exactly the way terrain clearance is
(:func:`planner_core.problem.kernels._segment_exact_py`).

Accuracy
--------
- At a grid point the raster is exact up to floating-point rounding (about
  1e-9 m relative): the ray is cut at every grid line it crosses; inside a cell
  the bilinear ground along the ray is a quadratic ``q0 + q1 t + q2 t^2``, so
  ``(g - a_z) / t = (q0 - a_z) / t + q1 + q2 t`` peaks at a piece's end or at
  ``t = sqrt((q0 - a_z) / q2)``, closed form (the ray's first 1e-9 is left out:
  an antenna exactly on the ground does not hide behind its own foot).
- Between grid points the raster is the bilinear interpolation of its corners,
  so the resolution is the DEM's. The interpolation error is not bounded by the
  terrain's slope alone: just behind a ridge crest the true shadow altitude
  changes by up to ``(D / s_ridge) * (ridge height change across a cell)`` over
  one cell. It is estimated, not bounded: each raster also computes the exact
  shadow at its cells' centres (where bilinear interpolation is farthest from
  the corners) and keeps the largest excess ``e`` of the interpolated altitude
  over the exact one; the planner keeps ``margin = 1.5 e + 1 m`` below the
  raster (:meth:`ShadowSurface.planning_raster`), and the feasibility report
  checks the final route against the exact per-point shadow too
  (:meth:`ShadowSurface.exact_lowest_visible`). Measured on 200 x 200 DEMs with
  a 30 km radar (tests/test_line_of_sight.py): smooth hills ``e`` = 5 m, the
  interpolated altitude within 0.8 m of the exact one at 99 % of random points
  and 7.9 m at worst; rough terrain (50 m of white noise per cell) ``e`` = 16 m,
  9.8 m at 99 % and 17.6 m at worst; in both no random point lies more than
  ``margin`` below the interpolated raster and yet is seen. The verdict at the
  grid points agrees with GDAL's ``gdal_viewshed`` at more than 99 % of them.
- The 4/3 model is the usual parabolic approximation; its own error against a
  spherical earth is below 1e-4 of the drop within 1000 km.

Grid points outside the range box (farther than ``radius`` plus one cell from
the antenna, horizontally) hold +inf: no point in range lies in a cell that
touches them.
"""

from __future__ import annotations

import hashlib
import math
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner_core.errors import ThreatError
from planner_core.model.jit import kernel
from planner_core.model.terrain import Terrain
from planner_core.model.terrain.lines import cell_ground, first_crossing

__all__ = [
    "EARTH_RADIUS_M",
    "MARGIN_FACTOR",
    "MARGIN_FLOOR_M",
    "REFRACTION_K",
    "ShadowSurface",
    "curvature_coefficient",
    "shadow_surface",
]

EARTH_RADIUS_M = 6_371_000.0
REFRACTION_K = 4.0 / 3.0
#: The planner keeps ``MARGIN_FACTOR * e + MARGIN_FLOOR_M`` below the bilinear raster,
#: ``e`` the raster's largest interpolation error at its cells' centres (see Accuracy).
MARGIN_FACTOR = 1.5
MARGIN_FLOOR_M = 1.0
#: How many shadow rasters :func:`shadow_surface` keeps (least recently used dropped).
CACHE_SIZE = 32

FloatArray = NDArray[np.float64]


def curvature_coefficient(earth_curvature: bool) -> float:
    """``1 / (2 k R_e)`` (1/m) with the 4/3 model, or 0 for a flat earth."""
    return 1.0 / (2.0 * REFRACTION_K * EARTH_RADIUS_M) if earth_curvature else 0.0


def _ray_sup_py(
    heights: np.ndarray, fx0: float, fy0: float, dfx: float, dfy: float, az: float, kd2: float
) -> float:
    """``sup_t (g(t) - az) / t`` over ``t`` in ``(1e-9, 1]`` along one ray (module docstring).

    The ray runs from grid coordinates ``(fx0, fy0)`` by ``(dfx, dfy)``; ``kd2``
    is ``kappa * D^2`` (the curvature drop at the target). Beyond the grid the
    nearest cell's surface is extended.
    """
    tx, stepx = first_crossing(fx0, dfx)
    ty, stepy = first_crossing(fy0, dfy)
    best = -np.inf
    t = 1e-9
    while t < 1.0:
        tn = min(tx, ty, 1.0)
        if tn > t:
            tm = 0.5 * (t + tn)
            a0, a1, a2 = cell_ground(heights, fx0, fy0, dfx, dfy, tm)
            q0 = a0 - az
            q1 = a1
            q2 = a2 - kd2
            va = q0 / t + q1 + q2 * t
            vb = q0 / tn + q1 + q2 * tn
            best = max(best, va, vb)
            if q2 != 0.0:
                ratio = q0 / q2
                if ratio > 0.0:
                    ts = math.sqrt(ratio)
                    if t < ts < tn:
                        best = max(best, q0 / ts + q1 + q2 * ts)
        if tn >= 1.0:
            break
        t = tn
        if tx <= tn:
            tx += stepx
        if ty <= tn:
            ty += stepy
    return best


_ray_sup = kernel(_ray_sup_py)


def _lowest_visible_py(
    heights: np.ndarray,
    fax: float,
    fay: float,
    az: float,
    dx: float,
    dy: float,
    kappa: float,
    fx: np.ndarray,
    fy: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out[i]``: the lowest visible altitude over grid coordinates ``(fx[i], fy[i])``."""
    for i in range(fx.shape[0]):
        dfx = fx[i] - fax
        dfy = fy[i] - fay
        ex = dfx * dx
        ey = dfy * dy
        d2 = ex * ex + ey * ey
        kd2 = kappa * d2
        if d2 == 0.0:
            out[i] = az  # the antenna itself: everything above it is seen
            continue
        out[i] = az + _ray_sup(heights, fax, fay, dfx, dfy, az, kd2) + kd2


_lowest_visible = kernel(_lowest_visible_py)


def _terrain_key(terrain: Terrain) -> str:
    h = np.ascontiguousarray(terrain.heights, dtype=np.float64)
    digest = hashlib.blake2b(h.tobytes(), digest_size=16)
    digest.update(np.array([terrain.x0, terrain.y0, terrain.dx, terrain.dy, *h.shape]).tobytes())
    return digest.hexdigest()


@dataclass(frozen=True, eq=False)
class ShadowSurface:
    """One line-of-sight radar's shadow raster over a DEM's grid.

    Attributes
    ----------
    name : str
        The threat's name (reports: ``threat:<name>``).
    kind : {"radar", "sam"}
    antenna : tuple of 3 float
        ``(x, y, z)`` of the antenna, metres (``z`` above MSL).
    radius : float
        Range, metres (3D distance from the antenna).
    kappa : float
        ``1 / (2 k R_e)`` with earth curvature, else 0.
    raster : ndarray, shape (ny, nx)
        Lowest visible altitude at each DEM grid point (+inf outside the range box).
    terrain : Terrain
        The DEM it was computed over (its ``x0, y0, dx, dy`` place the raster).
    margin : float
        What the planner keeps below the raster, metres (module docstring).
    """

    name: str
    kind: str
    antenna: tuple[float, float, float]
    radius: float
    kappa: float
    raster: FloatArray
    terrain: Terrain = field(repr=False)
    margin: float = MARGIN_FLOOR_M

    def _grid(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        t = self.terrain
        fx = (np.asarray(x, dtype=np.float64) - t.x0) / t.dx
        fy = (np.asarray(y, dtype=np.float64) - t.y0) / t.dy
        return np.broadcast_arrays(fx, fy)

    def lowest_visible(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """The raster interpolated bilinearly at ``(x, y)`` (same shape), metres."""
        fx, fy = self._grid(x, y)
        ny, nx = self.raster.shape
        fx = np.clip(fx, 0.0, nx - 1.0)
        fy = np.clip(fy, 0.0, ny - 1.0)
        j = np.minimum(fx.astype(np.intp), nx - 2)
        r = np.minimum(fy.astype(np.intp), ny - 2)
        u = fx - j
        v = fy - r
        h = self.raster
        with np.errstate(invalid="ignore"):
            south = h[r, j] + u * (h[r, j + 1] - h[r, j])
            north = h[r + 1, j] + u * (h[r + 1, j + 1] - h[r + 1, j])
            out = south + v * (north - south)
        return np.where(np.isnan(out), np.inf, out)

    def exact_lowest_visible(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """The exact lowest visible altitude at ``(x, y)`` (a ray each), same shape, metres."""
        fx, fy = self._grid(x, y)
        shape = fx.shape
        t = self.terrain
        out = np.empty(fx.size)
        _lowest_visible(
            np.ascontiguousarray(t.heights, dtype=np.float64),
            (self.antenna[0] - t.x0) / t.dx,
            (self.antenna[1] - t.y0) / t.dy,
            self.antenna[2],
            t.dx,
            t.dy,
            self.kappa,
            np.ascontiguousarray(fx.ravel()),
            np.ascontiguousarray(fy.ravel()),
            out,
        )
        return out.reshape(shape)

    def in_range(self, p: ArrayLike) -> NDArray[np.bool_]:
        """Whether points ``p`` (..., 3) are within ``radius`` of the antenna."""
        q = np.asarray(p, dtype=np.float64) - np.asarray(self.antenna)
        return np.einsum("...k,...k->...", q, q) <= self.radius * self.radius

    def seen(self, p: ArrayLike, *, exact: bool = True) -> NDArray[np.bool_]:
        """Whether points ``p`` (..., 3) are seen: in range and above the shadow.

        ``exact``: against the exact per-point shadow (a ray each); else against
        the bilinear raster.
        """
        pts = np.asarray(p, dtype=np.float64)
        shadow = (self.exact_lowest_visible if exact else self.lowest_visible)(
            pts[..., 0], pts[..., 1]
        )
        return self.in_range(pts) & (pts[..., 2] > shadow)

    def planning_raster(self) -> FloatArray:
        """The raster lowered by :attr:`margin`: the surface the planner keeps below."""
        return self.raster - self.margin


def _compute_raster(
    terrain: Terrain, antenna: tuple[float, float, float], radius: float, kappa: float
) -> tuple[FloatArray, float]:
    """The shadow raster and the largest (interpolated - exact) altitude at cell centres."""
    h = np.ascontiguousarray(terrain.heights, dtype=np.float64)
    ny, nx = h.shape
    fax = (antenna[0] - terrain.x0) / terrain.dx
    fay = (antenna[1] - terrain.y0) / terrain.dy
    jj = np.arange(nx)
    rr = np.arange(ny)
    # the range box: every grid point within radius + one cell diagonal, horizontally
    reach = radius + math.hypot(terrain.dx, terrain.dy)
    ex = (jj - fax) * terrain.dx
    ey = (rr - fay) * terrain.dy
    near = ex[None, :] ** 2 + ey[:, None] ** 2 <= reach * reach
    raster = np.full((ny, nx), np.inf)
    r_idx, j_idx = np.nonzero(near)
    out = np.empty(r_idx.size)
    _lowest_visible(
        h,
        fax,
        fay,
        antenna[2],
        terrain.dx,
        terrain.dy,
        kappa,
        j_idx.astype(np.float64),
        r_idx.astype(np.float64),
        out,
    )
    raster[r_idx, j_idx] = out
    raster.flags.writeable = False
    # the interpolation error, estimated where it is largest: at cell centres
    ci, cj = np.nonzero(near[:-1, :-1] & near[1:, :-1] & near[:-1, 1:] & near[1:, 1:])
    exact = np.empty(ci.size)
    _lowest_visible(
        h, fax, fay, antenna[2], terrain.dx, terrain.dy, kappa, cj + 0.5, ci + 0.5, exact
    )
    corners = raster[ci, cj] + raster[ci + 1, cj] + raster[ci, cj + 1] + raster[ci + 1, cj + 1]
    interp = 0.25 * corners
    error = float(np.max(interp - exact, initial=0.0))
    return raster, error


_CACHE: OrderedDict[tuple[object, ...], tuple[FloatArray, float]] = OrderedDict()


def shadow_surface(
    terrain: Terrain,
    antenna: tuple[float, float, float],
    radius: float,
    *,
    earth_curvature: bool = False,
    name: str = "",
    kind: str = "radar",
) -> ShadowSurface:
    """The shadow raster of a radar at ``antenna`` over ``terrain``, from the cache if computed.

    The cache is keyed by a digest of the DEM's heights and grid, the antenna,
    the range and the curvature model, so that every UAV of a mission, the
    report and the outputs share one raster per DEM and radar.

    Raises
    ------
    ThreatError
        When the antenna is off the map or below the ground.
    """
    ax, ay, az = (float(v) for v in antenna)
    if not bool(terrain.contains(np.array(ax), np.array(ay))):
        raise ThreatError("center", f"the antenna ({ax:.1f}, {ay:.1f}) is outside the map")
    ground = float(terrain.elevation(np.array(ax), np.array(ay)))
    if not np.isfinite(ground):
        raise ThreatError("center", "the DEM has no data under the antenna")
    if az < ground - 1e-6:
        raise ThreatError(
            "center", f"the antenna altitude {az:.1f} m is below the ground ({ground:.1f} m)"
        )
    kappa = curvature_coefficient(earth_curvature)
    key = (_terrain_key(terrain), ax, ay, az, float(radius), kappa)
    cached = _CACHE.get(key)
    if cached is None:
        cached = _compute_raster(terrain, (ax, ay, az), float(radius), kappa)
        _CACHE[key] = cached
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    raster, error = cached
    margin = MARGIN_FACTOR * error + MARGIN_FLOOR_M
    return ShadowSurface(name, kind, (ax, ay, az), float(radius), kappa, raster, terrain, margin)
