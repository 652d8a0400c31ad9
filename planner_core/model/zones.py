"""Airspace zones: polygon prisms with a floor and a ceiling, each above MSL or the ground.

A :class:`Zone` is the set of points whose ``(x, y)`` lies in a polygon (an
outer ring, optional holes; the closed region, boundary included) and whose
altitude lies between its *floor* and its *ceiling*. Each limit is metres above
mean sea level (``"msl"``) or above the bilinear ground under the point
(``"agl"``); the ceiling may be unlimited (None).

Geometry, all exact (no sampling), compiled with numba and shared by the
feasibility report (:class:`planner_core.model.threats.ThreatSet`), the
objective (:mod:`planner_core.problem.objective`) and the guide planner
(:mod:`planner_core.search.guide`):

- the segment ``p(t) = a + t (b - a)`` is cut where it crosses the DEM's grid
  lines (only when a limit is AGL); on each piece the bilinear ground is a
  quadratic in ``t`` (as in :func:`planner_core.problem.kernels._segment_exact`),
  so ``z(t) - floor(t)`` and ``ceiling(t) - z(t)`` are quadratics whose roots
  give the exact sub-intervals inside the vertical band;
- on each such sub-interval the ground track is cut where it crosses the rings'
  edges; the even-odd rule at each piece's midpoint says inside or outside.

:func:`zone_chord` is the length of a segment inside the zone (the objective's
and the violation measure's amount). :func:`zone_touches` says whether a
segment meets the zone *grown by* ``m``: horizontally within ``m`` of the
polygon and vertically within ``m`` of the band (the floor lowered and the
ceiling raised by ``m``), the growth the guide's margins use for cylinders.
The report's clearance of a zone (:func:`zone_clearance`) is minus the chord
when the segment meets the closed zone, else the largest ``m`` it keeps
(bisection on :func:`zone_touches`, which is monotone in ``m``).

Zones are packed into one flat float64 array for the kernels (:func:`pack`):
per zone a header of :data:`HEADER` values ``[n_edges, floor, floor_is_agl,
ceiling (inf: none), ceiling_is_agl, xmin, ymin, xmax, ymax]`` followed by its
edges, four values ``x0, y0, x1, y1`` each (outer ring and holes together).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from planner_core.errors import ThreatError, finite_number
from planner_core.model.jit import kernel
from planner_core.model.terrain.lines import cell_ground

if TYPE_CHECKING:
    from planner_core.model.terrain import Terrain


__all__ = [
    "HEADER",
    "REFERENCES",
    "Zone",
    "check_ring",
    "pack",
    "zone_chord",
    "zone_clearance",
    "zone_touches",
]

#: Values ahead of a zone's edges in the packed array.
HEADER = 9
#: What a limit is measured from.
REFERENCES: frozenset[str] = frozenset({"msl", "agl"})
#: The clearance reported for a zone farther than this (m) from a segment.
FAR_M = 1.0e6
_CLEARANCE_TOL_M = 1e-7


def _ring(field_name: str, ring: object) -> tuple[tuple[float, float], ...]:
    """A ring as distinct consecutive points, not closed (a repeated first point dropped)."""
    if isinstance(ring, str | bytes) or not isinstance(ring, Iterable):
        raise ThreatError(field_name, f"must be a list of [x, y] points, got {ring!r}")
    pts: list[tuple[float, float]] = []
    for i, p in enumerate(ring):
        if isinstance(p, str | bytes) or not isinstance(p, Iterable):
            raise ThreatError(f"{field_name}[{i}]", f"must be [x, y], got {p!r}")
        xy = list(p)
        if len(xy) != 2:
            raise ThreatError(f"{field_name}[{i}]", f"must be [x, y], got {len(xy)} numbers")
        q = (
            finite_number(f"{field_name}[{i}][0]", xy[0], error=ThreatError),
            finite_number(f"{field_name}[{i}][1]", xy[1], error=ThreatError),
        )
        if not pts or q != pts[-1]:
            pts.append(q)
    if len(pts) > 1 and pts[0] == pts[-1]:
        pts.pop()
    check_ring(field_name, pts)
    return tuple(pts)


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _on(p: tuple[float, float], q: tuple[float, float], r: tuple[float, float]) -> bool:
    """Whether ``r`` (collinear with ``p, q``) lies on the segment ``p q``."""
    return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])


def _segments_meet(
    p1: tuple[float, float],
    p2: tuple[float, float],
    q1: tuple[float, float],
    q2: tuple[float, float],
) -> bool:
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True
    return (
        (d1 == 0 and _on(q1, q2, p1))
        or (d2 == 0 and _on(q1, q2, p2))
        or (d3 == 0 and _on(p1, p2, q1))
        or (d4 == 0 and _on(p1, p2, q2))
    )


def check_ring(field_name: str, pts: Sequence[tuple[float, float]]) -> None:
    """Raise :class:`ThreatError` unless ``pts`` (open ring) is a simple polygon of >= 3 points.

    Simple: no two edges meet except neighbours at their shared vertex, and the
    area is not zero.
    """
    if len(set(pts)) < 3:
        raise ThreatError(field_name, f"needs at least 3 distinct points, got {len(set(pts))}")
    n = len(pts)
    edges = [(pts[i], pts[(i + 1) % n]) for i in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                a, b = edges[i], edges[j]
                shared = a[1] if j == i + 1 else a[0]
                other_a = a[0] if j == i + 1 else a[1]
                other_b = b[1] if j == i + 1 else b[0]
                # neighbours overlap only if they fold back along each other
                if _cross(shared, other_a, other_b) == 0 and (
                    _on(shared, other_a, other_b) or _on(shared, other_b, other_a)
                ):
                    raise ThreatError(field_name, f"edges {i} and {j} overlap")
                continue
            if _segments_meet(*edges[i], *edges[j]):
                raise ThreatError(field_name, f"is self-intersecting (edges {i} and {j} meet)")
    area = 0.5 * sum(_cross((0.0, 0.0), edges[i][0], edges[i][1]) for i in range(n))
    if area == 0.0:
        raise ThreatError(field_name, "has zero area")


def _area(pts: Sequence[tuple[float, float]]) -> float:
    n = len(pts)
    return 0.5 * abs(sum(_cross((0.0, 0.0), pts[i], pts[(i + 1) % n]) for i in range(n)))


@dataclass(frozen=True, eq=False)
class Zone:
    """An airspace zone: a polygon prism between a floor and a ceiling.

    Parameters
    ----------
    polygon : sequence of [x, y]
        The outer ring, metres in the frame; closed or not.
    lower, upper : float, float or None
        Floor and ceiling, metres above ``lower_ref`` / ``upper_ref``; ``upper``
        None: unlimited.
    lower_ref, upper_ref : {"msl", "agl"}
    holes : sequence of rings
        Rings cut out of the polygon (each inside the outer ring).
    ground : Terrain, optional
        The DEM an AGL limit is measured over (required when a limit is AGL).
    kind : {"zone"}
    name : str
    """

    polygon: tuple[tuple[float, float], ...]
    lower: float = 0.0
    upper: float | None = None
    lower_ref: str = "msl"
    upper_ref: str = "msl"
    holes: tuple[tuple[tuple[float, float], ...], ...] = ()
    ground: Terrain | None = field(default=None, repr=False)
    kind: str = "zone"
    name: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "polygon", _ring("polygon", self.polygon))
        holes = tuple(_ring(f"holes[{i}]", h) for i, h in enumerate(self.holes))
        object.__setattr__(self, "holes", holes)
        for ref_field in ("lower_ref", "upper_ref"):
            ref = getattr(self, ref_field)
            if ref not in REFERENCES:
                raise ThreatError(ref_field, f"must be one of {sorted(REFERENCES)}, got {ref!r}")
        object.__setattr__(self, "lower", finite_number("lower", self.lower, error=ThreatError))
        if self.upper is not None:
            up = finite_number("upper", self.upper, error=ThreatError)
            object.__setattr__(self, "upper", up)
            if self.lower_ref == self.upper_ref and up <= self.lower:
                raise ThreatError(
                    "upper", f"{up:g} m is not above the floor ({self.lower:g} m {self.lower_ref})"
                )
        if self.kind != "zone":
            raise ThreatError("kind", f"must be 'zone', got {self.kind!r}")
        if not isinstance(self.name, str):
            raise ThreatError("name", f"must be a string, got {self.name!r}")

    @property
    def upper_ref_or_none(self) -> str | None:
        """``upper_ref``, or None for an unlimited ceiling."""
        return None if self.upper is None else self.upper_ref

    @property
    def rings(self) -> tuple[tuple[tuple[float, float], ...], ...]:
        """The outer ring, then the holes."""
        return (self.polygon, *self.holes)

    @property
    def edges(self) -> np.ndarray:
        """Every ring's edges as rows ``x0, y0, x1, y1``, shape (E, 4)."""
        rows = []
        for ring in self.rings:
            a = np.asarray(ring, dtype=float)
            rows.append(np.hstack([a, np.roll(a, -1, axis=0)]))
        return np.vstack(rows)

    @property
    def area(self) -> float:
        """Area of the polygon minus its holes, m^2."""
        return _area(self.polygon) - sum(_area(h) for h in self.holes)

    @property
    def scale(self) -> float:
        """The radius of a disc of the zone's area, m: the zone's size in relative violations."""
        return max(math.sqrt(self.area / math.pi), 1.0)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the outer ring."""
        a = np.asarray(self.polygon, dtype=float)
        return (
            float(a[:, 0].min()),
            float(a[:, 1].min()),
            float(a[:, 0].max()),
            float(a[:, 1].max()),
        )

    def floor_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The floor's altitude above MSL at points ``(x, y)``."""
        base = 0.0 if self.lower_ref == "msl" else self._ground(x, y)
        return np.asarray(base + self.lower, dtype=float) + np.zeros(np.shape(x))

    def ceiling_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The ceiling's altitude above MSL at points ``(x, y)`` (inf: unlimited)."""
        if self.upper is None:
            return np.full(np.shape(x), np.inf)
        base = 0.0 if self.upper_ref == "msl" else self._ground(x, y)
        return np.asarray(base + self.upper, dtype=float) + np.zeros(np.shape(x))

    def _ground(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        assert self.ground is not None
        return self.ground.elevation(x, y, out_of_map="clip")

    def packed(self) -> np.ndarray:
        """This zone alone in the kernels' layout (see the module docstring)."""
        return pack([self])


def pack(zones: Sequence[Zone]) -> np.ndarray:
    """Zones packed for the kernels: one flat float64 array (see the module docstring)."""
    parts = []
    for z in zones:
        e = z.edges
        xmin, ymin, xmax, ymax = z.bounds
        head = [
            float(e.shape[0]),
            z.lower,
            1.0 if z.lower_ref == "agl" else 0.0,
            np.inf if z.upper is None else z.upper,
            1.0 if z.upper is not None and z.upper_ref == "agl" else 0.0,
            xmin,
            ymin,
            xmax,
            ymax,
        ]
        parts.append(np.asarray(head, dtype=np.float64))
        parts.append(e.ravel())
    out = np.concatenate(parts) if parts else np.zeros(0)
    return np.ascontiguousarray(out, dtype=np.float64)


def offsets(packed: np.ndarray) -> np.ndarray:
    """Start index of each zone's record in a packed array, shape (Z,)."""
    out = []
    k = 0
    while k < packed.shape[0]:
        out.append(k)
        k += HEADER + 4 * int(packed[k])
    return np.asarray(out, dtype=np.int64)


# ---------------------------------------------------------------------------
# Compiled geometry (plain Python when numba is missing)
# ---------------------------------------------------------------------------


def _pip_py(zones: np.ndarray, off: int, x: float, y: float) -> bool:
    """Even-odd rule over every ring of the zone at ``off`` (boundary: either way)."""
    n = int(zones[off])
    inside = False
    base = off + HEADER
    for e in range(n):
        x0 = zones[base + 4 * e]
        y0 = zones[base + 4 * e + 1]
        x1 = zones[base + 4 * e + 2]
        y1 = zones[base + 4 * e + 3]
        if (y0 > y) != (y1 > y):
            xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
            if x < xc:
                inside = not inside
    return inside


def _point_segment_dist(px: float, py: float, x0: float, y0: float, x1: float, y1: float) -> float:
    dx = x1 - x0
    dy = y1 - y0
    dd = dx * dx + dy * dy
    t = 0.0
    if dd > 0.0:
        t = min(max(((px - x0) * dx + (py - y0) * dy) / dd, 0.0), 1.0)
    ex = x0 + t * dx - px
    ey = y0 + t * dy - py
    return math.sqrt(ex * ex + ey * ey)


def _orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def _seg_seg_dist(
    ax: float, ay: float, bx: float, by: float, cx: float, cy: float, dx: float, dy: float
) -> float:
    """Distance between segments ``ab`` and ``cd`` in the plane (0 when they cross)."""
    d1 = _orient(cx, cy, dx, dy, ax, ay)
    d2 = _orient(cx, cy, dx, dy, bx, by)
    d3 = _orient(ax, ay, bx, by, cx, cy)
    d4 = _orient(ax, ay, bx, by, dx, dy)
    if ((d1 > 0.0 > d2) or (d1 < 0.0 < d2)) and ((d3 > 0.0 > d4) or (d3 < 0.0 < d4)):
        return 0.0
    return min(
        _point_segment_dist(ax, ay, cx, cy, dx, dy),
        _point_segment_dist(bx, by, cx, cy, dx, dy),
        _point_segment_dist(cx, cy, ax, ay, bx, by),
        _point_segment_dist(dx, dy, ax, ay, bx, by),
    )


def _sort_in_place(v: np.ndarray, k: int) -> None:
    """Insertion sort of ``v[:k]`` (a handful of values: no allocation)."""
    for i in range(1, k):
        x = v[i]
        j = i - 1
        while j >= 0 and v[j] > x:
            v[j + 1] = v[j]
            j -= 1
        v[j + 1] = x


def _inside_intervals_py(
    zones: np.ndarray,
    off: int,
    ax: float,
    ay: float,
    ddx: float,
    ddy: float,
    s0: float,
    s1: float,
    work: np.ndarray,
) -> int:
    """Cut ``[s0, s1]`` where the ground track crosses an edge: ``work[:k]`` sorted, returns k.

    Between consecutive cuts the track is wholly inside or wholly outside the
    polygon (the even-odd rule at the midpoint says which).
    """
    n = int(zones[off])
    base = off + HEADER
    k = 0
    work[k] = s0
    k += 1
    for e in range(n):
        x0 = zones[base + 4 * e]
        y0 = zones[base + 4 * e + 1]
        ex = zones[base + 4 * e + 2] - x0
        ey = zones[base + 4 * e + 3] - y0
        den = ddx * ey - ddy * ex
        if den == 0.0:
            continue  # parallel: the pieces' midpoints decide
        qx = x0 - ax
        qy = y0 - ay
        t = (qx * ey - qy * ex) / den
        u = (qx * ddy - qy * ddx) / den
        if s0 < t < s1 and 0.0 <= u <= 1.0:
            work[k] = t
            k += 1
    work[k] = s1
    k += 1
    _sort_in_place(work, k)
    return k


def _touches_xy_py(
    zones: np.ndarray, off: int, px: float, py: float, qx: float, qy: float, m: float
) -> bool:
    """Whether the planar segment ``pq`` comes within ``m`` of the polygon (region)."""
    if _pip_py(zones, off, px, py):
        return True
    n = int(zones[off])
    base = off + HEADER
    for e in range(n):
        d = _seg_seg_dist(
            px,
            py,
            qx,
            qy,
            zones[base + 4 * e],
            zones[base + 4 * e + 1],
            zones[base + 4 * e + 2],
            zones[base + 4 * e + 3],
        )
        if d <= m:
            return True
    return False


def _point_box_dist(px: float, py: float, cx: float, cy: float, half: float) -> float:
    ex = max(abs(px - cx) - half, 0.0)
    ey = max(abs(py - cy) - half, 0.0)
    return math.sqrt(ex * ex + ey * ey)


def _square_near_py(
    zones: np.ndarray, off: int, cx: float, cy: float, half: float, m: float
) -> bool:
    """Whether the square of centre ``(cx, cy)``, half side ``half``, is within ``m`` of the zone.

    The polygon (a region) and the square meet when the centre is inside or an
    edge comes within ``m`` of the square: for disjoint convex pieces the least
    distance is from a vertex of one to the other (the edge's ends to the
    square, the square's corners to the edge), and 0 when the edge crosses it.
    """
    if (
        cx + half < zones[off + 5] - m
        or cx - half > zones[off + 7] + m
        or cy + half < zones[off + 6] - m
        or cy - half > zones[off + 8] + m
    ):
        return False
    if _pip_py(zones, off, cx, cy):
        return True
    n = int(zones[off])
    base = off + HEADER
    for e in range(n):
        x0 = zones[base + 4 * e]
        y0 = zones[base + 4 * e + 1]
        x1 = zones[base + 4 * e + 2]
        y1 = zones[base + 4 * e + 3]
        if _point_box_dist(x0, y0, cx, cy, half) <= m or _point_box_dist(x1, y1, cx, cy, half) <= m:
            return True
        # the edge against the square's sides (it may cross without an end inside)
        for sx, sy, tx, ty in (
            (cx - half, cy - half, cx + half, cy - half),
            (cx + half, cy - half, cx + half, cy + half),
            (cx + half, cy + half, cx - half, cy + half),
            (cx - half, cy + half, cx - half, cy - half),
        ):
            if _seg_seg_dist(x0, y0, x1, y1, sx, sy, tx, ty) <= m:
                return True
    return False


def _quad_roots(
    c0: float, c1: float, c2: float, lo: float, hi: float, out: np.ndarray, k: int
) -> int:
    """Append the roots of ``c0 + c1 t + c2 t^2`` strictly inside ``(lo, hi)`` to ``out``."""
    if c2 == 0.0:
        if c1 != 0.0:
            t = -c0 / c1
            if lo < t < hi:
                out[k] = t
                k += 1
        return k
    disc = c1 * c1 - 4.0 * c2 * c0
    if disc < 0.0:
        return k
    sq = math.sqrt(disc)
    q = -0.5 * (c1 + (sq if c1 >= 0.0 else -sq))  # the stable form
    r1 = q / c2
    r2 = c0 / q if q != 0.0 else r1
    if lo < r1 < hi:
        out[k] = r1
        k += 1
    if lo < r2 < hi and r2 != r1:
        out[k] = r2
        k += 1
    return k


def _trace_py(
    zones: np.ndarray,
    off: int,
    ax: float,
    ay: float,
    az: float,
    ddx: float,
    ddy: float,
    ddz: float,
    ta: float,
    tb: float,
    heights: np.ndarray,
    grid: np.ndarray,
    m: float,
    touch: bool,
    roots: np.ndarray,
) -> float:
    """Over ``t`` in ``[ta, tb]``: the measure in the vertical band (``touch`` False), or
    1.0/0.0: whether a point in the band grown by ``m`` is within ``m`` of the polygon.

    The band is traced piece by piece between the DEM's grid lines when a limit is
    AGL (the ground is a quadratic in ``t`` on each piece), in one piece otherwise.
    """
    lower = zones[off + 1] - m
    lower_agl = zones[off + 2] != 0.0
    upper = zones[off + 3] + m
    upper_agl = zones[off + 4] != 0.0
    limited = upper < np.inf
    agl = lower_agl or (upper_agl and limited)
    fx0 = (ax - grid[0]) / grid[2]
    fy0 = (ay - grid[1]) / grid[3]
    dfx = ddx / grid[2]
    dfy = ddy / grid[3]
    if agl and dfx != 0.0:
        tx = ((math.floor(fx0 + dfx * ta) + (1.0 if dfx > 0.0 else 0.0)) - fx0) / dfx
        if tx <= ta:
            tx += abs(1.0 / dfx)
        stepx = abs(1.0 / dfx)
    else:
        tx = np.inf
        stepx = np.inf
    if agl and dfy != 0.0:
        ty = ((math.floor(fy0 + dfy * ta) + (1.0 if dfy > 0.0 else 0.0)) - fy0) / dfy
        if ty <= ta:
            ty += abs(1.0 / dfy)
        stepy = abs(1.0 / dfy)
    else:
        ty = np.inf
        stepy = np.inf
    total = 0.0
    t = ta
    while True:
        tn = min(tx, ty, tb)
        g0 = 0.0
        g1 = 0.0
        g2 = 0.0
        if agl:
            tm = 0.5 * (t + tn)
            g0, g1, g2 = cell_ground(heights, fx0, fy0, dfx, dfy, tm)
        # above the floor: lo0 + lo1 t + lo2 t^2 >= 0; below the ceiling: up0 + ... >= 0
        lo0 = az - lower - (g0 if lower_agl else 0.0)
        lo1 = ddz - (g1 if lower_agl else 0.0)
        lo2 = -(g2 if lower_agl else 0.0)
        up0 = (upper + (g0 if upper_agl else 0.0) - az) if limited else 1.0
        up1 = ((g1 if upper_agl else 0.0) - ddz) if limited else 0.0
        up2 = (g2 if upper_agl else 0.0) if limited else 0.0
        k = 0
        roots[k] = t
        k += 1
        k = _quad_roots(lo0, lo1, lo2, t, tn, roots, k)
        k = _quad_roots(up0, up1, up2, t, tn, roots, k)
        roots[k] = tn
        k += 1
        _sort_in_place(roots, k)
        prev_in = False
        for i in range(k):
            s0 = roots[i]
            this_in = False
            if i + 1 < k and roots[i + 1] > s0:
                s1 = roots[i + 1]
                sm = 0.5 * (s0 + s1)
                this_in = lo0 + sm * (lo1 + sm * lo2) >= 0.0 and up0 + sm * (up1 + sm * up2) >= 0.0
                if this_in:
                    if not touch:
                        total += s1 - s0
                    elif _touches_xy_py(
                        zones, off, ax + s0 * ddx, ay + s0 * ddy, ax + s1 * ddx, ay + s1 * ddy, m
                    ):
                        return 1.0
            # a single point in the band (a tangency, or the band's edge at an end)
            if (
                touch
                and not prev_in
                and not this_in
                and lo0 + s0 * (lo1 + s0 * lo2) >= 0.0
                and up0 + s0 * (up1 + s0 * up2) >= 0.0
                and _touches_xy_py(
                    zones, off, ax + s0 * ddx, ay + s0 * ddy, ax + s0 * ddx, ay + s0 * ddy, m
                )
            ):
                return 1.0
            prev_in = this_in
        if tn >= tb:
            break
        t = tn
        if tx <= tn:
            tx += stepx
        if ty <= tn:
            ty += stepy
    return total


def _zone_segment_py(
    zones: np.ndarray,
    off: int,
    ax: float,
    ay: float,
    az: float,
    bx: float,
    by: float,
    bz: float,
    heights: np.ndarray,
    grid: np.ndarray,
    m: float,
    touch: bool,
) -> float:
    """The chord length inside the zone (``touch`` False, ``m`` 0), or 1.0/0.0: meets it grown by m.

    ``grid`` is ``[x0, y0, dx, dy]`` of ``heights`` (used when a limit is AGL). The
    chord: the ground track's pieces inside the polygon (cut at the edges), each
    traced through the vertical band. The touch test: the band traced over the
    part of the segment in the zone's box grown by ``m``, each piece in the band
    tested against the polygon grown by ``m``.
    """
    ddx = bx - ax
    ddy = by - ay
    ddz = bz - az
    # the t-range where the ground track is inside the zone's box grown by m
    ta = 0.0
    tb = 1.0
    for axis in range(2):
        p0 = ax if axis == 0 else ay
        dp = ddx if axis == 0 else ddy
        bmin = zones[off + 5 + axis] - m
        bmax = zones[off + 7 + axis] + m
        if dp == 0.0:
            if p0 < bmin or p0 > bmax:
                return 0.0
        else:
            t1 = (bmin - p0) / dp
            t2 = (bmax - p0) / dp
            if t1 > t2:
                t1, t2 = t2, t1
            ta = max(ta, t1)
            tb = min(tb, t2)
    if ta > tb:
        return 0.0
    roots = np.empty(6)
    if touch:
        return _trace_py(
            zones, off, ax, ay, az, ddx, ddy, ddz, ta, tb, heights, grid, m, True, roots
        )
    work = np.empty(int(zones[off]) + 2)
    k = _inside_intervals_py(zones, off, ax, ay, ddx, ddy, ta, tb, work)
    inside = 0.0
    for i in range(k - 1):
        s0 = work[i]
        s1 = work[i + 1]
        if s1 > s0:
            sm = 0.5 * (s0 + s1)
            if _pip_py(zones, off, ax + sm * ddx, ay + sm * ddy):
                inside += _trace_py(
                    zones, off, ax, ay, az, ddx, ddy, ddz, s0, s1, heights, grid, 0.0, False, roots
                )
    return inside * math.sqrt(ddx * ddx + ddy * ddy + ddz * ddz)


def _zones_touch_py(
    zones: np.ndarray,
    ax: float,
    ay: float,
    az: float,
    bx: float,
    by: float,
    bz: float,
    heights: np.ndarray,
    grid: np.ndarray,
    m: float,
) -> bool:
    """Whether segment ``a -> b`` meets any packed zone grown by ``m``."""
    k = 0
    while k < zones.shape[0]:
        if _zone_segment_py(zones, k, ax, ay, az, bx, by, bz, heights, grid, m, True) > 0.0:
            return True
        k += HEADER + 4 * int(zones[k])
    return False


def _zone_chords_py(
    w: np.ndarray, zones: np.ndarray, heights: np.ndarray, grid: np.ndarray, out: np.ndarray
) -> None:
    """``out[p, z]``: length of route ``w[p]`` ((pop, n, 3) waypoints) inside packed zone ``z``."""
    pop, n, _ = w.shape
    for p in range(pop):
        k = 0
        col = 0
        while k < zones.shape[0]:
            total = 0.0
            for i in range(n - 1):
                total += _zone_segment_py(
                    zones,
                    k,
                    w[p, i, 0],
                    w[p, i, 1],
                    w[p, i, 2],
                    w[p, i + 1, 0],
                    w[p, i + 1, 1],
                    w[p, i + 1, 2],
                    heights,
                    grid,
                    0.0,
                    False,
                )
            out[p, col] = total
            col += 1
            k += HEADER + 4 * int(zones[k])


_pip_py = kernel(_pip_py)
_point_segment_dist = kernel(_point_segment_dist)
_orient = kernel(_orient)
_seg_seg_dist = kernel(_seg_seg_dist)
_sort_in_place = kernel(_sort_in_place)
_inside_intervals_py = kernel(_inside_intervals_py)
_touches_xy_py = kernel(_touches_xy_py)
_point_box_dist = kernel(_point_box_dist)
_square_near_py = kernel(_square_near_py)
_quad_roots = kernel(_quad_roots)
_trace_py = kernel(_trace_py)
_zone_segment_py = kernel(_zone_segment_py)
_zones_touch_py = kernel(_zones_touch_py)
_zone_chords_py = kernel(_zone_chords_py)

#: Compiled entry points (the guide's segment test and the objective's chords).
zone_segment = _zone_segment_py
zones_touch = _zones_touch_py
zone_chords_kernel = _zone_chords_py
point_in_zone_xy = _pip_py
touches_xy = _touches_xy_py
square_near = _square_near_py


def ground_arrays(terrain: Terrain | None) -> tuple[np.ndarray, np.ndarray]:
    """``(heights, [x0, y0, dx, dy])`` of a terrain for the kernels (a dummy grid if None)."""
    if terrain is None:
        return np.zeros((2, 2)), np.array([0.0, 0.0, 1.0, 1.0])
    heights = np.ascontiguousarray(terrain.heights, dtype=np.float64)
    return heights, np.array([terrain.x0, terrain.y0, terrain.dx, terrain.dy], dtype=np.float64)


def _ground_of(zone: Zone) -> tuple[np.ndarray, np.ndarray]:
    if zone.ground is None and "agl" in (zone.lower_ref, zone.upper_ref_or_none):
        raise ThreatError("ground", f"zone {zone.name!r} has an AGL limit but no terrain")
    return ground_arrays(zone.ground)


# ---------------------------------------------------------------------------
# One zone, many segments (the ThreatSet's reference queries)
# ---------------------------------------------------------------------------


def _each(zone: Zone, p0: np.ndarray, p1: np.ndarray, m: float, touch: bool) -> np.ndarray:
    a = np.asarray(p0, dtype=np.float64).reshape(-1, 3)
    b = np.asarray(p1, dtype=np.float64).reshape(-1, 3)
    packed = zone.packed()
    heights, grid = _ground_of(zone)
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        out[i] = zone_segment(packed, 0, *a[i], *b[i], heights, grid, m, touch)
    return out


def zone_chord(zone: Zone, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Length (m) of each segment ``p0[i] -> p1[i]`` ((N, 3) each) inside the closed zone, (N,)."""
    return _each(zone, p0, p1, 0.0, False)


def zone_touches(zone: Zone, p0: np.ndarray, p1: np.ndarray, m: float = 0.0) -> np.ndarray:
    """Whether each segment meets the zone grown by ``m`` >= 0 (module docstring), (N,) bool."""
    if not (m >= 0.0 and math.isfinite(m)):
        raise ThreatError("m", f"must be finite and >= 0, got {m!r}")
    return _each(zone, p0, p1, m, True) > 0.0


def zone_clearance(zone: Zone, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """The report's signed clearance of each segment from the zone, m, (N,).

    Negative or 0 when the segment meets the closed zone: minus its length
    inside. Positive otherwise: the largest growth ``m`` (horizontal and
    vertical, module docstring) the segment stays clear of, to a relative 1e-7
    (at least 1e-7 m), or :data:`FAR_M` beyond that.
    """
    a = np.asarray(p0, dtype=np.float64).reshape(-1, 3)
    b = np.asarray(p1, dtype=np.float64).reshape(-1, 3)
    packed = zone.packed()
    heights, grid = _ground_of(zone)
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        args = (*a[i], *b[i], heights, grid)
        if zone_segment(packed, 0, *args, 0.0, True) > 0.0:
            out[i] = -zone_segment(packed, 0, *args, 0.0, False)
            continue
        lo, hi = 0.0, 1.0
        while hi < FAR_M and zone_segment(packed, 0, *args, hi, True) == 0.0:
            lo, hi = hi, 2.0 * hi
        if hi >= FAR_M:
            out[i] = FAR_M
            continue
        while hi - lo > _CLEARANCE_TOL_M * max(1.0, lo):
            mid = 0.5 * (lo + hi)
            if zone_segment(packed, 0, *args, mid, True) > 0.0:
                hi = mid
            else:
                lo = mid
        out[i] = lo
    return out
