"""Compiled kernels for the objective's hot loop (numba), with their numpy references.

The terrain terms of the objective sample every route segment at the DEM's
spacing: about 20,000 bilinear lookups per population of 30 routes with 40
waypoints, thousands of times per second. In numpy the index arithmetic and
the temporaries cost more than the lookups themselves (about 1 ms per
population); compiled, the same loop runs in a small fraction of that.
``terrain_terms_numpy`` is the same computation in plain numpy: the tests check
the kernel against it, and it is used when numba is not importable.
"""

from __future__ import annotations

import math

import numpy as np

from planner_core.model.jit import kernel
from planner_core.model.terrain.lines import cell_ground, first_crossing


def _terrain_terms_py(
    w: np.ndarray,
    heights: np.ndarray,
    x0: float,
    y0: float,
    dx: float,
    dy: float,
    spacing: float,
    max_samples: int,
    min_agl: float,
    max_agl: float,
    lipschitz: float,
    out: np.ndarray,
) -> None:
    """Per route (pop, 3): sum of segment mean AGL, clearance deficit, band excess (m).

    ``w`` is (pop, n, 3) waypoints. The mean AGL of a segment is sampled at
    ``k = clip(ceil(horizontal length / spacing), 1, max_samples)`` fractions
    ``i / k``. The deficit and the excess are EXACT over the bilinear ground:
    the sum over segments of ``max(0, min_agl - min AGL)`` and of
    ``max(0, max AGL - max_agl)``. A segment's samples (and its end) bound its
    exact extremes within ``(lipschitz + |dz|/length) * step / 2``, ``lipschitz``
    being the ground's steepest slope; only segments whose samples come that
    close to a limit are traced cell by cell (:func:`_segment_exact_py`).
    ``max_agl`` may be +inf (no band). Points off the map take the nearest cell.
    """
    pop, n, _ = w.shape
    ny, nx = heights.shape
    fx_max = nx - 1.0
    fy_max = ny - 1.0
    inv_dx = 1.0 / dx
    inv_dy = 1.0 / dy
    for p in range(pop):
        mean_sum = 0.0
        deficit = 0.0
        excess = 0.0
        for m in range(n - 1):
            ax = w[p, m, 0]
            ay = w[p, m, 1]
            az = w[p, m, 2]
            ddx = w[p, m + 1, 0] - ax
            ddy = w[p, m + 1, 1] - ay
            ddz = w[p, m + 1, 2] - az
            hlen = math.sqrt(ddx * ddx + ddy * ddy)
            k = int(math.ceil(hlen / spacing))  # noqa: RUF046 (numba: an int, not a float)
            if k < 1:
                k = 1
            if k > max_samples:
                k = max_samples
            inv_k = 1.0 / k
            fx0 = (ax - x0) * inv_dx
            fy0 = (ay - y0) * inv_dy
            sfx = ddx * inv_dx * inv_k
            sfy = ddy * inv_dy * inv_k
            sz = ddz * inv_k
            seg_sum = 0.0
            lo = np.inf
            hi = -np.inf
            for i in range(k + 1):  # i = k: the segment's end, for the bound only
                fx = min(max(fx0 + i * sfx, 0.0), fx_max)
                fy = min(max(fy0 + i * sfy, 0.0), fy_max)
                j = min(int(fx), nx - 2)
                r = min(int(fy), ny - 2)
                u = fx - j
                v = fy - r
                h00 = heights[r, j]
                h01 = heights[r, j + 1]
                h10 = heights[r + 1, j]
                h11 = heights[r + 1, j + 1]
                south = h00 + u * (h01 - h00)
                north = h10 + u * (h11 - h10)
                agl = az + i * sz - (south + v * (north - south))
                if i < k:
                    seg_sum += agl
                lo = min(lo, agl)
                hi = max(hi, agl)
            mean_sum += seg_sum * inv_k
            slack = 0.5 * (lipschitz + abs(ddz) / hlen) * hlen * inv_k if hlen > 0.0 else np.inf
            near_low = min_agl <= lo < min_agl + slack
            near_high = max_agl - slack < hi <= max_agl
            if near_low or near_high:  # the samples clear the limit, but only just
                # the same arithmetic as _terrain_exact_py, so that the objective
                # and the feasibility report agree to the last bit
                ex_lo, ex_hi, _ = _segment_exact(
                    heights,
                    (ax - x0) / dx,
                    (ay - y0) / dy,
                    (w[p, m + 1, 0] - ax) / dx,
                    (w[p, m + 1, 1] - ay) / dy,
                    az,
                    ddz,
                )
                if near_low:
                    lo = ex_lo
                if near_high:
                    hi = ex_hi
            if lo < min_agl:
                deficit += min_agl - lo
            if hi > max_agl:
                excess += hi - max_agl
        out[p, 0] = mean_sum
        out[p, 1] = deficit
        out[p, 2] = excess


terrain_terms_kernel = kernel(_terrain_terms_py)


def terrain_terms_numpy(
    w: np.ndarray,
    terrain_sample: object,
    heights: np.ndarray,
    grid: tuple[float, float, float, float],
    spacing: float,
    max_samples: int,
    min_agl: float,
    max_agl: float,
    lipschitz: float,
) -> np.ndarray:
    """The kernel's result computed in numpy instead (the tests compare the two): (pop, 3).

    Samples in numpy (variable counts via ``np.repeat``); the segments that need
    it are traced with :func:`_segment_exact_py` one by one. ``terrain_sample(x, y)``
    is the terrain's clamping bilinear lookup and ``grid`` is ``(x0, y0, dx, dy)``.
    """
    pop, n, _ = w.shape
    m = n - 1
    x0, y0, dx, dy = grid
    d = w[:, 1:, :] - w[:, :-1, :]
    h = np.hypot(d[..., 0], d[..., 1]).ravel()
    counts = np.clip(np.ceil(h / spacing), 1, max_samples).astype(np.intp)
    per = counts + 1  # samples i = 0 .. k, the last one only bounds the extremes
    total = int(per.sum())
    ends = np.cumsum(per)
    seg = np.repeat(np.arange(pop * m), per)
    i = np.arange(total) - np.repeat(ends - per, per)
    k = np.repeat(counts, per)
    a = w[:, :-1, :].reshape(-1, 3)[seg]
    dd = d.reshape(-1, 3)[seg]
    pts = a + (i / k)[:, None] * dd
    agl = pts[:, 2] - terrain_sample(pts[:, 0], pts[:, 1])  # type: ignore[operator]
    inner = i < k
    mean = np.bincount(seg[inner], agl[inner] / k[inner], minlength=pop * m)
    lo = np.minimum.reduceat(agl, ends - per)
    hi = np.maximum.reduceat(agl, ends - per)
    dz = np.abs(d[..., 2]).ravel()
    with np.errstate(divide="ignore", invalid="ignore"):
        slack = np.where(h > 0, 0.5 * (lipschitz + dz / h) * h / counts, np.inf)
        near_low = (lo >= min_agl) & (lo < min_agl + slack)
        near_high = (hi <= max_agl) & (hi > max_agl - slack)  # inf - inf: nan, False
    starts = w[:, :-1, :].reshape(-1, 3)
    deltas = d.reshape(-1, 3)
    for s_ in np.nonzero(near_low | near_high)[0]:
        ax, ay, az = starts[s_]
        ex_lo, ex_hi, _ = _segment_exact_py(
            heights,
            (ax - x0) / dx,
            (ay - y0) / dy,
            deltas[s_, 0] / dx,
            deltas[s_, 1] / dy,
            az,
            deltas[s_, 2],
        )
        if near_low[s_]:
            lo[s_] = ex_lo
        if near_high[s_]:
            hi[s_] = ex_hi
    out = np.empty((pop, 3))
    out[:, 0] = mean.reshape(pop, m).sum(axis=1)
    out[:, 1] = np.maximum(min_agl - lo, 0.0).reshape(pop, m).sum(axis=1)
    out[:, 2] = np.maximum(hi - max_agl, 0.0).reshape(pop, m).sum(axis=1)
    return out


def _cylinder_rho_py(
    ax: float,
    ay: float,
    az: float,
    dx: float,
    dy: float,
    dz: float,
    cx: float,
    cy: float,
    top: float,
) -> float:
    """Least horizontal distance to the axis ``(cx, cy)`` over the part of the segment
    ``a + t d`` (``t`` in [0, 1]) at or below ``top``; +inf when it is wholly above."""
    lo = 0.0
    hi = 1.0
    if dz == 0.0:
        if az > top:
            return np.inf
    else:
        t_top = (top - az) / dz
        if dz > 0.0:
            hi = min(hi, t_top)
        else:
            lo = max(lo, t_top)
        if lo > hi:
            return np.inf
    fx = cx - ax
    fy = cy - ay
    hh = dx * dx + dy * dy
    t = lo
    if hh > 0.0:
        t = min(max((fx * dx + fy * dy) / hh, lo), hi)
    ex = dx * t - fx
    ey = dy * t - fy
    return math.sqrt(ex * ex + ey * ey)


_cylinder_rho = kernel(_cylinder_rho_py)


def _threat_depths_py(
    w: np.ndarray,
    spheres: np.ndarray,
    cylinders: np.ndarray,
    out: np.ndarray,
) -> None:
    """Per route and threat, the sum over segments of the intrusion depth (m).

    ``w`` is (pop, n, 3) waypoints, ``spheres`` (S, 4) rows ``x, y, z, r``,
    ``cylinders`` (C, 4) rows ``x, y, r, top``; ``out`` (pop, S + C) is
    overwritten, spheres first. A segment's depth into a sphere is
    ``max(0, r - distance(centre, segment))``; into a cylinder
    ``max(0, r - min horizontal distance to the axis)`` over the part of the
    segment at or below the top (closed form, as
    :meth:`planner_core.model.threats.ThreatSet.intrusion_depth`).
    """
    pop, n, _ = w.shape
    ns = spheres.shape[0]
    nc = cylinders.shape[0]
    for p in range(pop):
        for k in range(ns + nc):
            out[p, k] = 0.0
        for m in range(n - 1):
            ax = w[p, m, 0]
            ay = w[p, m, 1]
            az = w[p, m, 2]
            dx = w[p, m + 1, 0] - ax
            dy = w[p, m + 1, 1] - ay
            dz = w[p, m + 1, 2] - az
            hh = dx * dx + dy * dy
            dd = hh + dz * dz
            for s in range(ns):
                cx = spheres[s, 0] - ax
                cy = spheres[s, 1] - ay
                cz = spheres[s, 2] - az
                t = 0.0
                if dd > 0.0:
                    t = (cx * dx + cy * dy + cz * dz) / dd
                    t = min(max(t, 0.0), 1.0)
                ex = dx * t - cx
                ey = dy * t - cy
                ez = dz * t - cz
                depth = spheres[s, 3] - math.sqrt(ex * ex + ey * ey + ez * ez)
                if depth > 0.0:
                    out[p, s] += depth
            for c in range(nc):
                rho = _cylinder_rho(
                    ax, ay, az, dx, dy, dz, cylinders[c, 0], cylinders[c, 1], cylinders[c, 3]
                )
                depth = cylinders[c, 2] - rho
                if depth > 0.0:
                    out[p, ns + c] += depth


# Without numba the same loop runs uncompiled: one computation of the threat term.
threat_depths_kernel = kernel(_threat_depths_py)


def _geometry_terms_py(
    w: np.ndarray, max_pitch: float, max_turn: float, max_altitude: float, out: np.ndarray
) -> None:
    """Per route (pop, 4): 3D length, summed pitch excess, summed turn excess (rad),
    summed excess of the interior waypoints over ``max_altitude`` (m; +inf: none).

    Pitch of a segment is ``atan2(|dz|, horizontal length)``; the turn at an
    interior waypoint is the angle between the horizontal directions of its two
    segments, ``arccos(u.v / (|u||v|))`` (0 where a segment has no horizontal
    extent), as in :mod:`planner_core.problem.objective`.
    """
    pop, n, _ = w.shape
    for p in range(pop):
        length = 0.0
        pitch_ex = 0.0
        turn_ex = 0.0
        ceil_ex = 0.0
        px = 0.0
        py = 0.0
        ph = 0.0
        for m in range(n - 1):
            dx = w[p, m + 1, 0] - w[p, m, 0]
            dy = w[p, m + 1, 1] - w[p, m, 1]
            dz = w[p, m + 1, 2] - w[p, m, 2]
            h = math.sqrt(dx * dx + dy * dy)
            length += math.sqrt(h * h + dz * dz)
            pitch = math.atan2(abs(dz), h)
            if pitch > max_pitch:
                pitch_ex += pitch - max_pitch
            if m > 0:
                if ph > 0.0 and h > 0.0:
                    c = (px * dx + py * dy) / (ph * h)
                    c = min(max(c, -1.0), 1.0)
                    turn = math.acos(c)
                    if turn > max_turn:
                        turn_ex += turn - max_turn
                z = w[p, m, 2]
                if z > max_altitude:
                    ceil_ex += z - max_altitude
            px = dx
            py = dy
            ph = h
        out[p, 0] = length
        out[p, 1] = pitch_ex
        out[p, 2] = turn_ex
        out[p, 3] = ceil_ex


geometry_terms_kernel = kernel(_geometry_terms_py)


def _segment_exact_py(
    heights: np.ndarray,
    fx0: float,
    fy0: float,
    dfx: float,
    dfy: float,
    az: float,
    ddz: float,
) -> tuple[float, float, float]:
    """Min, max and mean over ``t`` in [0, 1] of the height above the bilinear ground.

    The segment runs from grid coordinates ``(fx0, fy0)`` (fractional column and
    row) by ``(dfx, dfy)``, its altitude from ``az`` by ``ddz``. It is cut where
    it crosses grid lines; inside a cell the bilinear surface along a line is a
    quadratic in ``t``, so the height above ground ``g(t)`` is one too, and its
    extremes and integral over each piece are closed form. Beyond the grid the
    nearest cell's surface is extended.
    """
    tx, stepx = first_crossing(fx0, dfx)
    ty, stepy = first_crossing(fy0, dfy)
    seg_min = np.inf
    seg_max = -np.inf
    integral = 0.0
    t = 0.0
    while t < 1.0:
        tn = min(tx, ty, 1.0)
        if tn > t:
            tm = 0.5 * (t + tn)
            a0, a1, a2 = cell_ground(heights, fx0, fy0, dfx, dfy, tm)
            g0 = az - a0
            g1 = ddz - a1
            g2 = -a2
            ga = g0 + t * (g1 + t * g2)
            gb = g0 + tn * (g1 + tn * g2)
            lo = min(ga, gb)
            hi = max(ga, gb)
            if g2 != 0.0:
                tv = -g1 / (2.0 * g2)
                if t < tv < tn:
                    gv = g0 + tv * (g1 + tv * g2)
                    lo = min(lo, gv)
                    hi = max(hi, gv)
            seg_min = min(seg_min, lo)
            seg_max = max(seg_max, hi)
            integral += (
                g0 * (tn - t) + g1 * (tn * tn - t * t) * 0.5 + g2 * (tn * tn * tn - t * t * t) / 3.0
            )
        if tn >= 1.0:
            break
        t = tn
        if tx <= tn:
            tx += stepx
        if ty <= tn:
            ty += stepy
    return seg_min, seg_max, integral


_segment_exact = kernel(_segment_exact_py)


def _terrain_exact_py(
    w: np.ndarray,
    heights: np.ndarray,
    x0: float,
    y0: float,
    dx: float,
    dy: float,
    min_agl: float,
    max_agl: float,
    out: np.ndarray,
) -> None:
    """Exact terrain terms of every route over the bilinear DEM, per route (pop, 5).

    Columns: the sum over segments of the segment's mean AGL, the sum over
    segments of ``max(0, min_agl - min AGL)``, the sum over segments of
    ``max(0, max AGL - max_agl)`` (0 when ``max_agl`` is +inf), the route's
    minimum AGL and its maximum AGL (see :func:`_segment_exact_py`).
    """
    pop, n, _ = w.shape
    for p in range(pop):
        mean_sum = 0.0
        deficit = 0.0
        excess = 0.0
        route_min = np.inf
        route_max = -np.inf
        for m in range(n - 1):
            ax = w[p, m, 0]
            ay = w[p, m, 1]
            lo, hi, mean = _segment_exact(
                heights,
                (ax - x0) / dx,
                (ay - y0) / dy,
                (w[p, m + 1, 0] - ax) / dx,
                (w[p, m + 1, 1] - ay) / dy,
                w[p, m, 2],
                w[p, m + 1, 2] - w[p, m, 2],
            )
            mean_sum += mean
            if lo < min_agl:
                deficit += min_agl - lo
            if hi > max_agl:
                excess += hi - max_agl
            route_min = min(route_min, lo)
            route_max = max(route_max, hi)
        out[p, 0] = mean_sum
        out[p, 1] = deficit
        out[p, 2] = excess
        out[p, 3] = route_min
        out[p, 4] = route_max


terrain_exact_kernel = kernel(_terrain_exact_py)


def _threat_chords_py(
    w: np.ndarray,
    spheres: np.ndarray,
    cylinders: np.ndarray,
    out: np.ndarray,
) -> None:
    """Per route and threat, the length of route inside the threat (m), summed over segments.

    Inputs as :func:`_threat_depths_py` (spheres first in ``out``). A segment
    ``a + t d``, ``t`` in [0, 1], is inside a sphere where ``|a + t d - c| <= r``:
    ``t`` in ``t_c -/+ sqrt((r^2 - m^2) / |d|^2)``, ``t_c`` the foot of the
    perpendicular from the centre and ``m`` the distance of the line from it
    (computed from the foot itself, as
    :func:`planner_core.model.threats.segment_sphere_interval`). Inside a
    cylinder: the same in the horizontal plane, intersected with the part at or
    below the top. The chord is the interval's length times the segment's 3D
    length, so a segment through a sphere's centre has ``2 r`` inside.
    """
    pop, n, _ = w.shape
    ns = spheres.shape[0]
    nc = cylinders.shape[0]
    for p in range(pop):
        for k in range(ns + nc):
            out[p, k] = 0.0
        for m in range(n - 1):
            ax = w[p, m, 0]
            ay = w[p, m, 1]
            az = w[p, m, 2]
            dx = w[p, m + 1, 0] - ax
            dy = w[p, m + 1, 1] - ay
            dz = w[p, m + 1, 2] - az
            hh = dx * dx + dy * dy
            dd = hh + dz * dz
            if dd == 0.0:
                continue
            seg = math.sqrt(dd)
            for s in range(ns):
                fx = ax - spheres[s, 0]
                fy = ay - spheres[s, 1]
                fz = az - spheres[s, 2]
                tc = -(fx * dx + fy * dy + fz * dz) / dd
                qx = fx + tc * dx
                qy = fy + tc * dy
                qz = fz + tc * dz
                r = spheres[s, 3]
                gap = r * r - (qx * qx + qy * qy + qz * qz)
                if gap <= 0.0:
                    continue
                half = math.sqrt(gap / dd)
                t0 = max(tc - half, 0.0)
                t1 = min(tc + half, 1.0)
                if t1 > t0:
                    out[p, s] += (t1 - t0) * seg
            for c in range(nc):
                top = cylinders[c, 3]
                lo = 0.0
                hi = 1.0
                if dz == 0.0:
                    if az > top:
                        continue
                else:
                    t_top = (top - az) / dz
                    if dz > 0.0:
                        hi = min(hi, t_top)
                    else:
                        lo = max(lo, t_top)
                    if lo >= hi:
                        continue
                gx = ax - cylinders[c, 0]
                gy = ay - cylinders[c, 1]
                r = cylinders[c, 2]
                if hh == 0.0:  # vertical: all of [lo, hi] or nothing
                    if gx * gx + gy * gy <= r * r:
                        out[p, ns + c] += (hi - lo) * seg
                    continue
                tc = -(gx * dx + gy * dy) / hh
                qx = gx + tc * dx
                qy = gy + tc * dy
                gap = r * r - (qx * qx + qy * qy)
                if gap <= 0.0:
                    continue
                half = math.sqrt(gap / hh)
                t0 = max(tc - half, lo)
                t1 = min(tc + half, hi)
                if t1 > t0:
                    out[p, ns + c] += (t1 - t0) * seg


threat_chords_kernel = kernel(_threat_chords_py)
