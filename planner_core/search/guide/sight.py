"""Line-of-sight radars in the guide planner: the seen volume as an obstacle with altitude.

A radar's seen volume is the part of its range sphere above its planning
surface (:mod:`planner_core.problem.sight`); a route may cross the range below
the surface. The guide's two tests learn it here:

- a segment (:func:`segment_sight_ok`, called by
  :func:`planner_core.search.guide.validity.segment_ok`): its chord inside the
  range sphere grown by ``m_threat`` (closed form) is traced cell by cell over
  the planning surface (:func:`planner_core.problem.kernels._segment_exact_py`)
  and must stay at least ``m_threat`` below it;
- a node's box (:func:`sight_occupancy`): blocked when the box meets the grown
  range sphere and its top comes within ``m_threat`` of the lowest planning
  surface over its cell (exact: the minimum of a bilinear surface over a
  rectangle, as the terrain's).

The radars ride in the world's ``params`` after its 12 scalars (so that every
compiled test keeps its signature): ``params[12]`` the number ``R`` of radars,
then ``R`` rows ``x, y, z, range``, then the ``R`` planning rasters on the DEM's
grid, flattened (the DEM's shape is the heights').
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from planner_core.problem.kernels import _segment_exact
from planner_core.problem.sight import Sight, _chord

if TYPE_CHECKING:
    from planner_core.search.guide.lattice import Lattice

from planner_core.model.jit import kernel

#: Index in a world's ``params`` where the line-of-sight block starts.
SIGHT_OFFSET = 12


def sight_block(sight: Sight | None) -> np.ndarray:
    """The ``params`` tail that carries ``sight`` (``[0]`` when there is none)."""
    if sight is None or not len(sight):
        return np.zeros(1)
    return np.concatenate([[float(len(sight))], sight.radars.ravel(), sight.rasters.ravel()])


def _segment_sight_ok_py(
    ax: float,
    ay: float,
    az: float,
    ddx: float,
    ddy: float,
    ddz: float,
    heights: np.ndarray,
    params: np.ndarray,
    m_thr: float,
) -> bool:
    """Whether segment ``a + t d`` keeps ``m_thr`` below every radar's planning surface in range."""
    if params.shape[0] <= SIGHT_OFFSET:
        return True
    nr = int(params[SIGHT_OFFSET])
    if nr == 0:
        return True
    ny, nx = heights.shape
    x0, y0, dx, dy = params[0], params[1], params[2], params[3]
    base = SIGHT_OFFSET + 1 + 4 * nr
    for q in range(nr):
        radar = params[SIGHT_OFFSET + 1 + 4 * q : SIGHT_OFFSET + 5 + 4 * q].copy()
        radar[3] += m_thr
        t0, t1 = _chord(ax, ay, az, ddx, ddy, ddz, radar)
        if t0 > t1:
            continue
        raster = params[base + q * ny * nx : base + (q + 1) * ny * nx].reshape((ny, nx))
        sx = ax + t0 * ddx
        sy = ay + t0 * ddy
        _, hi, _ = _segment_exact(
            raster,
            (sx - x0) / dx,
            (sy - y0) / dy,
            (t1 - t0) * ddx / dx,
            (t1 - t0) * ddy / dy,
            az + t0 * ddz,
            (t1 - t0) * ddz,
        )
        if not hi <= -m_thr:
            return False
    return True


segment_sight_ok = kernel(_segment_sight_ok_py)


def sight_occupancy(
    heights_shape: tuple[int, int],
    params: np.ndarray,
    m_thr: float,
    x0: float,
    y0: float,
    h: float,
    nx: int,
    ny: int,
    z: np.ndarray,
    half_dz: float,
    cell_min: object,
) -> np.ndarray:
    """(ny, nx, L) bool: the node boxes the radars in ``params`` see (module docstring).

    ``cell_min(raster, fxa, fxb, fya, fyb)`` gives the exact (min, max) of a
    bilinear raster over a rectangle in grid units (the occupancy's ground test).
    """
    out = np.zeros((ny, nx, z.shape[0]), dtype=bool)
    if params.shape[0] <= SIGHT_OFFSET or int(params[SIGHT_OFFSET]) == 0:
        return out
    nr = int(params[SIGHT_OFFSET])
    gy, gx = heights_shape
    tx0, ty0, tdx, tdy = params[0], params[1], params[2], params[3]
    base = SIGHT_OFFSET + 1 + 4 * nr
    half = 0.5 * h
    cx = x0 + np.arange(nx) * h
    cy = y0 + np.arange(ny) * h
    for q in range(nr):
        sx, sy, sz, r = params[SIGHT_OFFSET + 1 + 4 * q : SIGHT_OFFSET + 5 + 4 * q]
        raster = params[base + q * gy * gx : base + (q + 1) * gy * gx].reshape((gy, gx))
        ex = np.maximum(np.abs(sx - cx) - half, 0.0)
        ey = np.maximum(np.abs(sy - cy) - half, 0.0)
        e2 = ey[:, None] ** 2 + ex[None, :] ** 2  # (ny, nx)
        rr = (r + m_thr) ** 2
        for j, i in zip(*np.nonzero(e2 <= rr), strict=True):
            lo, _ = cell_min(  # type: ignore[operator]
                raster,
                (cx[i] - half - tx0) / tdx,
                (cx[i] + half - tx0) / tdx,
                (cy[j] - half - ty0) / tdy,
                (cy[j] + half - ty0) / tdy,
            )
            ez = np.maximum(np.abs(sz - z) - half_dz, 0.0)
            in_range = e2[j, i] + ez * ez <= rr
            out[j, i] |= in_range & (z + half_dz > lo - m_thr)
    return out


def radars_seeing(
    world_params: np.ndarray,
    heights_shape: tuple[int, int],
    lat: Lattice,
    nodes: np.ndarray,
    m_thr: float,
    cell_min: object,
    names: tuple[str, ...],
) -> list[str]:
    """Names of the radars (in ``params``' order, named ``names``) that see a box of ``nodes``."""
    if world_params.shape[0] <= SIGHT_OFFSET or int(world_params[SIGHT_OFFSET]) == 0:
        return []
    nr = int(world_params[SIGHT_OFFSET])
    gy, gx = heights_shape
    base = SIGHT_OFFSET + 1 + 4 * nr
    out = []
    for q in range(nr):
        one = np.concatenate(
            [
                world_params[:SIGHT_OFFSET],
                [1.0],
                world_params[SIGHT_OFFSET + 1 + 4 * q : SIGHT_OFFSET + 5 + 4 * q],
                world_params[base + q * gy * gx : base + (q + 1) * gy * gx],
            ]
        )
        seen = sight_occupancy(
            heights_shape,
            one,
            m_thr,
            lat.x0,
            lat.y0,
            lat.h,
            lat.nx,
            lat.ny,
            np.ascontiguousarray(lat.z, dtype=np.float64),
            lat.half_dz,
            cell_min,
        ).reshape(-1)
        if np.any(seen[np.asarray(nodes, dtype=np.int64)]):
            out.append(names[q])
    return out
