"""Which lattice nodes are free: terrain and threats over each node's box, compiled.

A node's *box* is its cell (side ``h``) times the altitudes ``z[k] +- half_dz``:
every point of an edge's half next to the node lies in it. The node is free when
the whole box is valid:

- terrain: its bottom is at least ``min_agl + margin`` above the highest bilinear
  ground in the cell, and (with a band) its top at most ``max_agl - margin`` above
  the lowest. Both extremes are exact: a bilinear patch is linear along every
  axis-parallel line, so over a rectangle it peaks at a corner of the rectangle's
  pieces cut by the DEM's grid lines; those corners are all evaluated;
- threats: the box misses every sphere grown by the margin (distance from the
  centre to the box) and every no-fly cylinder grown by the margin in radius and
  top (the box's bottom above the grown top, or the cell's distance from the axis
  beyond the grown radius), every airspace zone grown by the margin
  horizontally and vertically: the cell's square farther than the margin from the
  polygon (:func:`planner_core.model.zones.square_near`), or the box wholly above
  the highest grown ceiling over the cell or below the lowest grown floor (an AGL
  limit at the cell's exact ground extremes; a zone the band lets a route pass
  over or under blocks only the layers it occupies), and no line-of-sight radar's
  seen volume (:func:`planner_core.search.guide.sight.sight_occupancy`).

The ceiling needs no test: layers stop at the band's top, and a segment's
highest point is one of its ends. :func:`occupancy` returns a code per node: 0
free, else the sum of :data:`LOW` (terrain), :data:`HIGH` (band) and
:data:`THREAT`, so that the diagnosis can lift one kind of obstacle at a time.
"""

from __future__ import annotations

import math

import numpy as np

from planner_core.model.jit import kernel
from planner_core.model.zones import HEADER, offsets, square_near
from planner_core.search.guide.lattice import Lattice
from planner_core.search.guide.sight import sight_occupancy
from planner_core.search.guide.validity import Margins, World

LOW = 1
HIGH = 2
THREAT = 4


def _bilinear(heights: np.ndarray, fx: float, fy: float) -> float:
    ny, nx = heights.shape
    fx = min(max(fx, 0.0), nx - 1.0)
    fy = min(max(fy, 0.0), ny - 1.0)
    j = min(int(fx), nx - 2)
    r = min(int(fy), ny - 2)
    u = fx - j
    v = fy - r
    south = heights[r, j] + u * (heights[r, j + 1] - heights[r, j])
    north = heights[r + 1, j] + u * (heights[r + 1, j + 1] - heights[r + 1, j])
    return south + v * (north - south)


def _cell_ground_py(
    heights: np.ndarray, fxa: float, fxb: float, fya: float, fyb: float
) -> tuple[float, float]:
    """Exact (min, max) of the bilinear ground over ``[fxa, fxb] x [fya, fyb]`` (grid units)."""
    lo = np.inf
    hi = -np.inf
    ja = int(math.floor(fxa)) + 1  # noqa: RUF046 (numba: an int)
    jb = int(math.ceil(fxb)) - 1  # noqa: RUF046 (numba: an int)
    ra = int(math.floor(fya)) + 1  # noqa: RUF046 (numba: an int)
    rb = int(math.ceil(fyb)) - 1  # noqa: RUF046 (numba: an int)
    nxs = max(jb - ja + 1, 0) + 2
    nys = max(rb - ra + 1, 0) + 2
    for a in range(nxs):
        if a == 0:
            fx = fxa
        elif a == nxs - 1:
            fx = fxb
        else:
            fx = float(ja + a - 1)
        for b in range(nys):
            if b == 0:
                fy = fya
            elif b == nys - 1:
                fy = fyb
            else:
                fy = float(ra + b - 1)
            g = _bilinear(heights, fx, fy)
            lo = min(lo, g)
            hi = max(hi, g)
    return lo, hi


def _occupancy_py(
    heights: np.ndarray,
    params: np.ndarray,
    spheres: np.ndarray,
    cylinders: np.ndarray,
    zones: np.ndarray,
    margins: np.ndarray,
    x0: float,
    y0: float,
    h: float,
    nx: int,
    ny: int,
    z: np.ndarray,
    half_dz: float,
    code: np.ndarray,
) -> None:
    """Fill ``code`` (ny, nx, L) uint8 with each node's blocking kinds (0: free)."""
    tx0, ty0, tdx, tdy = params[0], params[1], params[2], params[3]
    min_agl, max_agl = params[4], params[5]
    n_layers = z.shape[0]
    half = 0.5 * h
    m_thr = margins[2]
    for j in range(ny):
        cy = y0 + j * h
        for i in range(nx):
            cx = x0 + i * h
            glo, ghi = _cell_ground_py(
                heights,
                (cx - half - tx0) / tdx,
                (cx + half - tx0) / tdx,
                (cy - half - ty0) / tdy,
                (cy + half - ty0) / tdy,
            )
            for k in range(n_layers):
                c = 0
                if z[k] - half_dz - ghi - min_agl < margins[0]:
                    c |= LOW
                if max_agl - (z[k] + half_dz - glo) < margins[1]:
                    c |= HIGH
                code[j, i, k] = c
            # threats: distance from the centre to the box
            for s in range(spheres.shape[0]):
                ex = max(abs(spheres[s, 0] - cx) - half, 0.0)
                ey = max(abs(spheres[s, 1] - cy) - half, 0.0)
                rr = spheres[s, 3] + m_thr
                e2 = ex * ex + ey * ey
                if e2 > rr * rr:
                    continue
                for k in range(n_layers):
                    ez = max(abs(spheres[s, 2] - z[k]) - half_dz, 0.0)
                    if e2 + ez * ez <= rr * rr:
                        code[j, i, k] |= THREAT
            for q in range(cylinders.shape[0]):
                ex = max(abs(cylinders[q, 0] - cx) - half, 0.0)
                ey = max(abs(cylinders[q, 1] - cy) - half, 0.0)
                rr = cylinders[q, 2] + m_thr
                if ex * ex + ey * ey > rr * rr:
                    continue
                top = cylinders[q, 3] + m_thr
                for k in range(n_layers):
                    if z[k] - half_dz <= top:
                        code[j, i, k] |= THREAT
            off = 0
            while off < zones.shape[0]:
                if square_near(zones, off, cx, cy, half, m_thr):
                    lo, hi = _zone_extent(zones, off, glo, ghi, m_thr)
                    for k in range(n_layers):
                        if z[k] + half_dz >= lo and z[k] - half_dz <= hi:
                            code[j, i, k] |= THREAT
                off += HEADER + 4 * int(zones[off])


def _zone_extent_py(
    zones: np.ndarray, off: int, glo: float, ghi: float, m: float
) -> tuple[float, float]:
    """The lowest grown floor and the highest grown ceiling of a zone over ground in [glo, ghi]."""
    lo = zones[off + 1] + (glo if zones[off + 2] != 0.0 else 0.0) - m
    hi = zones[off + 3] + (ghi if zones[off + 4] != 0.0 else 0.0) + m
    return lo, hi


_bilinear = kernel(_bilinear)
_cell_ground_py = kernel(_cell_ground_py)
_zone_extent = kernel(_zone_extent_py)
occupancy_kernel = kernel(_occupancy_py)


def occupancy(world: World, lat: Lattice, margins: Margins) -> np.ndarray:
    """Each node's blocking code, shape (ny, nx, L) uint8 (0: free); see the module."""
    code = np.zeros((lat.ny, lat.nx, lat.layers), dtype=np.uint8)
    occupancy_kernel(
        world.heights,
        world.params,
        world.spheres,
        world.cylinders,
        world.zones,
        world.margins(margins),
        lat.x0,
        lat.y0,
        lat.h,
        lat.nx,
        lat.ny,
        np.ascontiguousarray(lat.z, dtype=np.float64),
        lat.half_dz,
        code,
    )
    seen = sight_occupancy(
        world.heights.shape,
        world.params,
        margins.threat,
        lat.x0,
        lat.y0,
        lat.h,
        lat.nx,
        lat.ny,
        np.ascontiguousarray(lat.z, dtype=np.float64),
        lat.half_dz,
        _cell_ground_py,
    )
    code[seen] |= THREAT
    return code


def box_threats(world: World, lat: Lattice, nodes: np.ndarray, margins: Margins) -> set[int]:
    """ThreatSet indices of the threats whose grown solid meets the boxes of ``nodes``."""
    pts = lat.centre(nodes)
    half, hz, m = 0.5 * lat.h, lat.half_dz, margins.threat
    hit: set[int] = set()
    ns = world.spheres.shape[0]
    for row, (sx, sy, sz, r) in enumerate(world.spheres):
        e = np.maximum(np.abs(pts - [sx, sy, sz]) - [half, half, hz], 0.0)
        if np.any((e * e).sum(axis=1) <= (r + m) ** 2):
            hit.add(int(world.order[row]))
    for row, (cx, cy, r, top) in enumerate(world.cylinders):
        e = np.maximum(np.abs(pts[:, :2] - [cx, cy]) - half, 0.0)
        inside = ((e * e).sum(axis=1) <= (r + m) ** 2) & (pts[:, 2] - hz <= top + m)
        if np.any(inside):
            hit.add(int(world.order[ns + row]))
    nc = world.cylinders.shape[0]
    heights, params = world.heights, world.params
    for row, off in enumerate(offsets(world.zones)):
        for x, y, z in pts:
            glo, ghi = _cell_ground_py(
                heights,
                (x - half - params[0]) / params[2],
                (x + half - params[0]) / params[2],
                (y - half - params[1]) / params[3],
                (y + half - params[1]) / params[3],
            )
            lo, hi = _zone_extent(world.zones, int(off), glo, ghi, m)
            if z + hz >= lo and z - hz <= hi and square_near(world.zones, int(off), x, y, half, m):
                hit.add(int(world.order[ns + nc + row]))
                break
    return hit
