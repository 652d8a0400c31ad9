"""Exact shortest paths in the plane among discs: a visibility graph of tangents and arcs.

The free space is a map rectangle minus open discs (which may overlap). A
shortest path in it is made of straight segments tangent to the circles
(bitangents, and tangents from the start and to the goal) and arcs of the
circles between tangent points. :func:`shortest_path_among_discs` finds it by
Dijkstra on the graph of those tangent points, with the tangent segments that
cross no disc and the arcs as edges; its :class:`DiscPath` can be sampled as a
polyline that stays outside the discs (:meth:`DiscPath.polyline`). Segments
may touch a disc: only its open interior, shrunk by a tolerance, blocks.
The reference planner (:mod:`planner_core.search.reference`) uses it for the
lower bound and the reference route around the threat footprints.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planner_core.errors import InputError
from planner_core.search.graph import shortest_path

#: Default tolerance, as a fraction of the map's larger side, by which obstacles shrink.
RELATIVE_EPS = 1e-9


@dataclass(frozen=True)
class DiscPath:
    """A shortest path among discs: tangent segments and arcs of the discs' circles.

    ``vertices`` ``(k, 2)`` are the start, the tangent points in order and the goal.
    Leg ``i`` (``k - 1`` of them) runs from vertex ``i`` to vertex ``i + 1``: a
    straight segment when ``arc_radius[i] == 0``, else an arc of the circle of centre
    ``arc_center[i]`` and radius ``arc_radius[i]`` from the angle ``arc_start[i]`` by
    the signed angle ``arc_span[i]`` (radians, positive counter-clockwise).
    """

    length: float
    vertices: np.ndarray  # (k, 2)
    arc_center: np.ndarray  # (k - 1, 2)
    arc_radius: np.ndarray  # (k - 1,)
    arc_start: np.ndarray  # (k - 1,)
    arc_span: np.ndarray  # (k - 1,)

    def polyline(self, max_angle: float = 2.0 * np.pi / 256) -> np.ndarray:
        """The path as a polyline ``(m, 2)`` that never enters the open discs.

        Each arc becomes part of its circle's *circumscribed* polygon: ``n`` edges of
        angle ``span / n <= max_angle``, each tangent to the circle (the arc's end
        points are tangent points of the first and last edge, so the straight legs
        continue without a kink). The polyline is at most ``1 / cos(max_angle / 2)``
        times as long along each arc.
        """
        if not 0.0 < max_angle <= np.pi / 2:
            raise InputError("max_angle", f"must be in (0, pi/2], got {max_angle}")
        n = np.where(self.arc_radius > 0, np.ceil(np.abs(self.arc_span) / max_angle), 0)
        n = n.astype(int)
        leg = np.repeat(np.arange(n.size), n)  # (total,) the leg of each arc vertex
        first = np.cumsum(n) - n
        j = np.arange(leg.size) - first[leg]
        h = self.arc_span[leg] / n[leg]
        ang = self.arc_start[leg] + (j + 0.5) * h
        rho = self.arc_radius[leg] / np.cos(h / 2.0)
        pts = self.arc_center[leg] + rho[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
        # vertex i goes before the arc vertices of leg i: order by (leg, 0 for vertex, j + 1)
        key_v = np.arange(len(self.vertices)) * (leg.size + 1.0)
        key_a = leg * (leg.size + 1.0) + j + 1.0
        allp = np.vstack([self.vertices, pts])
        return allp[np.argsort(np.concatenate([key_v, key_a]), kind="stable")]


def segments_clear_of_discs(
    a: np.ndarray, b: np.ndarray, centres: np.ndarray, radii: np.ndarray, tol: float = 0.0
) -> np.ndarray:
    """Whether each segment ``a -> b`` ``(m, 2)`` keeps out of every open disc.

    A segment whose distance to a centre is at least ``radius - tol`` is clear of
    that disc (so tangent segments are). Returns ``(m,)`` bool.
    """
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    r = np.asarray(radii, dtype=float).reshape(-1)
    ok = np.ones(len(a), dtype=bool)
    if len(c) == 0 or len(a) == 0:
        return ok
    o = c.mean(axis=0)  # a local origin keeps the expanded squares accurate
    a, b, c = a - o, b - o, c - o
    lim = np.square(np.maximum(r - tol, 0.0))[None, :]
    cc = (c * c).sum(axis=1)[None, :]
    step = max(1, 4_000_000 // len(c))
    for i in range(0, len(a), step):  # chunks bound the (chunk, discs) temporaries
        p, d = a[i : i + step], b[i : i + step] - a[i : i + step]
        dd = np.maximum((d * d).sum(axis=1), 1e-300)[:, None]
        fd = (p * d).sum(axis=1)[:, None] - d @ c.T  # (p - c) . d
        ff = (p * p).sum(axis=1)[:, None] - 2.0 * (p @ c.T) + cc  # |p - c|^2
        t = np.clip(-fd / dd, 0.0, 1.0)
        dist2 = ff + t * (2.0 * fd + t * dd)  # |p + t d - c|^2
        ok[i : i + step] = (dist2 >= lim).all(axis=1)
    return ok


#: Nearest discs of each disc a segment is tested against before all the others.
_NEAR = 6


def _clear_near_first(
    a: np.ndarray,
    b: np.ndarray,
    da: np.ndarray,
    db: np.ndarray,
    c: np.ndarray,
    r: np.ndarray,
    tol: float,
) -> np.ndarray:
    """:func:`segments_clear_of_discs` of segments ``(m, 2)`` that end on discs ``da``,
    ``db`` (``< 0``: the start or goal), testing the nearest discs of those first.

    Most candidate tangents are blocked by a neighbour of their end discs, so a
    first pass against ``2 * _NEAR`` discs per segment leaves few for the full test.
    Returns ``(m,)`` bool, the same as the full test.
    """
    k = len(c)
    if k <= 4 * _NEAR or len(a) == 0:
        return segments_clear_of_discs(a, b, c, r, tol)
    gap = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1)) - r[None, :]
    near = np.argsort(gap, axis=1)[:, :_NEAR]  # (k, _NEAR), each disc itself first
    cand = np.concatenate([near[np.maximum(da, 0)], near[np.maximum(db, 0)]], axis=1)
    cs, rs = c[cand], r[cand]  # (m, 2 * _NEAR, 2), (m, 2 * _NEAR)
    d = b - a
    f = a[:, None, :] - cs
    dd = np.maximum((d * d).sum(axis=1), 1e-300)[:, None]
    fd = np.einsum("mqj,mj->mq", f, d)
    tt = np.clip(-fd / dd, 0.0, 1.0)
    q = f + tt[..., None] * d[:, None, :]
    ok = ((q * q).sum(axis=2) >= np.square(np.maximum(rs - tol, 0.0))).all(axis=1)
    out = np.zeros(len(a), dtype=bool)
    out[ok] = segments_clear_of_discs(a[ok], b[ok], c, r, tol)
    return out


def _arcs_blocked(
    q: int,
    th0: np.ndarray,
    span: np.ndarray,
    c: np.ndarray,
    r: np.ndarray,
    tol: float,
    bounds: tuple[float, float, float, float] | None,
) -> np.ndarray:
    """Whether each arc ``[th0, th0 + span]`` (CCW) of circle ``q`` enters another open
    disc or leaves ``bounds``: ``(a,)`` bool."""
    blocked = np.zeros(len(th0), dtype=bool)
    dv = c - c[q]
    d = np.hypot(dv[:, 0], dv[:, 1])
    other = np.arange(len(c)) != q
    if np.any(other & (d + r[q] <= r - tol)):
        return np.ones(len(th0), dtype=bool)  # circle q lies wholly inside another disc
    # discs that cut circle q (neither disjoint from it nor inside it)
    cut = other & (d < r[q] + r - tol) & (d + r > r[q] + tol)
    if cut.any():
        dj, rj = d[cut], r[cut]
        phi = np.arctan2(dv[cut, 1], dv[cut, 0])
        cos_a = (r[q] ** 2 + dj**2 - rj**2) / (2.0 * r[q] * dj)
        half = np.arccos(np.clip(cos_a, -1.0, 1.0)) - tol / r[q]
        live = half > 0
        phi, half = phi[live], half[live]
        # the open interval (phi - half, phi + half) of circle q lies inside disc j
        lo = np.mod(phi[None, :] - half[None, :] - th0[:, None], 2 * np.pi)
        blocked |= np.any((lo < span[:, None]) | (lo + 2 * half[None, :] > 2 * np.pi), axis=1)
    if bounds is not None:
        xmin, ymin, xmax, ymax = bounds
        cx, cy = c[q]
        th1 = th0 + span
        ex = cx + r[q] * np.cos(np.stack([th0, th1]))
        ey = cy + r[q] * np.sin(np.stack([th0, th1]))
        for psi, limit, coord, sign in (
            (0.0, xmax, ex, 1.0),
            (0.5 * np.pi, ymax, ey, 1.0),
            (np.pi, xmin, ex, -1.0),
            (1.5 * np.pi, ymin, ey, -1.0),
        ):
            centre = cx if coord is ex else cy
            reach = np.where(
                np.mod(psi - th0, 2 * np.pi) <= span,
                centre + sign * r[q],
                (np.max if sign > 0 else np.min)(coord, axis=0),
            )
            blocked |= sign * (reach - limit) > tol
    return blocked


def shortest_path_among_discs(
    start: Sequence[float],
    goal: Sequence[float],
    centres: np.ndarray,
    radii: np.ndarray,
    bounds: tuple[float, float, float, float] | None = None,
    tol: float | None = None,
) -> DiscPath | None:
    """The exact shortest path from ``start`` to ``goal`` around open discs (in ``bounds``).

    The discs ``(k, 2)``, ``(k,)`` may overlap. The path is made of segments tangent
    to the circles (and from the start and to the goal) and arcs of the circles: a
    graph of every such segment that crosses no open disc, and of the arcs between
    consecutive tangent points on each circle that enter no other disc, searched with
    Dijkstra. With ``bounds`` ``(xmin, ymin, xmax, ymax)`` tangent points outside
    them are dropped and arcs leaving them are blocked (segments between points
    inside stay inside, and shortest paths never bend on the map's edge).

    Parameters
    ----------
    start, goal : (2,) points, m.
    centres : (k, 2) disc centres, m.
    radii : (k,) radii, m, > 0.
    bounds : optional rectangle the path must stay in.
    tol : metres by which every disc shrinks for the blocking tests (default
        ``RELATIVE_EPS`` times the scene's size), so that touching is never blocking.

    Returns
    -------
    DiscPath, or None when the goal cannot be reached.
    """
    s = np.asarray(start, dtype=float).reshape(2)
    g = np.asarray(goal, dtype=float).reshape(2)
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    r = np.asarray(radii, dtype=float).reshape(-1)
    if r.shape[0] != c.shape[0]:
        raise InputError("radii", f"needs one radius per centre, got {r.shape[0]} for {len(c)}")
    if np.any(~np.isfinite(r) | (r <= 0)):
        raise InputError("radii", "must be finite and > 0")
    if tol is None:
        ext = np.vstack([s, g, c - r[:, None], c + r[:, None]])
        if bounds is not None:
            ext = np.vstack([ext, np.reshape(bounds, (2, 2))])
        tol = RELATIVE_EPS * float(np.max(ext.max(axis=0) - ext.min(axis=0)))
    if bounds is not None:
        xmin, ymin, xmax, ymax = bounds
        for p in (s, g):
            if not (xmin - tol <= p[0] <= xmax + tol and ymin - tol <= p[1] <= ymax + tol):
                return None
    k = len(c)

    def result(nodes: np.ndarray, legs_q: np.ndarray, a0: np.ndarray, sp: np.ndarray) -> DiscPath:
        rad = np.where(legs_q >= 0, r[np.maximum(legs_q, 0)] if k else 0.0, 0.0)
        ctr = c[np.maximum(legs_q, 0)] if k else np.zeros((len(legs_q), 2))
        ctr = np.where((legs_q >= 0)[:, None], ctr, 0.0)
        seg = np.hypot(*np.diff(nodes, axis=0).T)
        length = float(np.where(legs_q >= 0, rad * np.abs(sp), seg).sum())
        return DiscPath(length, nodes, ctr, rad, a0, sp)

    if segments_clear_of_discs(s[None], g[None], c, r, tol)[0]:
        return result(np.vstack([s, g]), np.array([-1]), np.zeros(1), np.zeros(1))
    # candidate segments: end points a, b; disc of a (-1 start, -2 goal) and of b; angles
    seg_a, seg_b, disc_a, ang_a, disc_b, ang_b = [], [], [], [], [], []
    for label, p in ((0, s), (1, g)):
        v = p - c
        d = np.hypot(v[:, 0], v[:, 1])
        idx = np.flatnonzero(d > r)
        beta = np.arctan2(v[idx, 1], v[idx, 0])
        alpha = np.arccos(np.clip(r[idx] / d[idx], -1.0, 1.0))
        for sign in (1.0, -1.0):
            th = beta + sign * alpha
            seg_a.append(np.repeat(p[None], len(idx), axis=0))
            seg_b.append(c[idx] + r[idx, None] * np.column_stack([np.cos(th), np.sin(th)]))
            disc_a.append(np.full(len(idx), -1 - label))
            ang_a.append(np.zeros(len(idx)))
            disc_b.append(idx)
            ang_b.append(th)
    i, j = np.triu_indices(k, 1)
    dv = c[j] - c[i]
    d = np.hypot(dv[:, 0], dv[:, 1])
    phi = np.arctan2(dv[:, 1], dv[:, 0])
    for inner in (False, True):
        cosv = ((r[i] + r[j]) if inner else (r[i] - r[j])) / np.maximum(d, 1e-300)
        ok = np.abs(cosv) < 1.0
        alpha = np.arccos(np.clip(cosv, -1.0, 1.0))
        for sign in (1.0, -1.0):
            th = phi + sign * alpha
            th_b = th + np.pi if inner else th
            u = np.column_stack([np.cos(th), np.sin(th)])
            ub = np.column_stack([np.cos(th_b), np.sin(th_b)])
            seg_a.append((c[i] + r[i][:, None] * u)[ok])
            seg_b.append((c[j] + r[j][:, None] * ub)[ok])
            disc_a.append(i[ok])
            ang_a.append(th[ok])
            disc_b.append(j[ok])
            ang_b.append(th_b[ok])
    a, b = np.vstack(seg_a), np.vstack(seg_b)
    da, db = np.concatenate(disc_a), np.concatenate(disc_b)
    aa, ab = np.concatenate(ang_a), np.concatenate(ang_b)
    keep = np.ones(len(a), dtype=bool)
    if bounds is not None:
        xmin, ymin, xmax, ymax = bounds
        for p in (a, b):
            keep &= (p[:, 0] >= xmin - tol) & (p[:, 0] <= xmax + tol)
            keep &= (p[:, 1] >= ymin - tol) & (p[:, 1] <= ymax + tol)
    keep[keep] = _clear_near_first(a[keep], b[keep], da[keep], db[keep], c, r, tol)
    a, b, da, db, aa, ab = a[keep], b[keep], da[keep], db[keep], aa[keep], ab[keep]

    # nodes: 0 = start, 1 = goal, then each segment's end on a disc (two per disc-disc segment)
    m = len(a)
    on_a = da >= 0
    node_a = np.where(da == -2, 1, 0)
    node_a[on_a] = 2 + np.arange(int(on_a.sum()))
    node_b = 2 + int(on_a.sum()) + np.arange(m)
    n_nodes = 2 + int(on_a.sum()) + m
    xy = np.zeros((n_nodes, 2))
    xy[0], xy[1], xy[node_a[on_a]], xy[node_b] = s, g, a[on_a], b
    seg_len = np.hypot(*(b - a).T)
    rows, cols, wts = [node_a, node_b], [node_b, node_a], [seg_len, seg_len]
    e_q, e_a0, e_sp = [np.full(2 * m, -1)], [np.zeros(2 * m)], [np.zeros(2 * m)]
    # arcs between consecutive nodes on each circle, unless they enter another disc
    disc_of = np.concatenate([da[on_a], db])
    ang_of = np.mod(np.concatenate([aa[on_a], ab]), 2 * np.pi)
    node_of = np.concatenate([node_a[on_a], node_b])
    by_disc = np.argsort(disc_of, kind="stable")
    cuts = np.searchsorted(disc_of[by_disc], np.arange(k + 1))
    for q in range(k):  # one small vectorized block per disc
        sel = by_disc[cuts[q] : cuts[q + 1]]
        if len(sel) < 2:
            continue
        order = sel[np.argsort(ang_of[sel])]
        th0 = ang_of[order]
        span = np.mod(np.roll(th0, -1) - th0, 2 * np.pi)
        if len(order) == 2:  # both ways round between the same two nodes
            span = np.array([span[0], 2 * np.pi - span[0]])
        free = ~_arcs_blocked(q, th0, span, c, r, tol, bounds)
        n0, n1 = node_of[order][free], np.roll(node_of[order], -1)[free]
        w = np.maximum(r[q] * span[free], 1e-9)
        rows += [n0, n1]
        cols += [n1, n0]
        wts += [w, w]
        e_q += [np.full(2 * len(w), q)]
        e_a0 += [th0[free], th0[free] + span[free]]
        e_sp += [span[free], -span[free]]
    rr, cc, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(wts)
    eq, ea0, esp = np.concatenate(e_q), np.concatenate(e_a0), np.concatenate(e_sp)
    ww = np.maximum(ww, 1e-9)  # no zero-length edges (as scipy's csgraph needed)
    # duplicate (row, col) pairs: keep the shortest (a sparse matrix would sum them)
    key = rr.astype(np.int64) * n_nodes + cc
    order = np.lexsort((ww, key))
    first = np.ones(len(key), dtype=bool)
    first[1:] = key[order][1:] != key[order][:-1]
    order = order[first]
    key, ww, eq, ea0, esp = key[order], ww[order], eq[order], ea0[order], esp[order]
    walk = shortest_path(n_nodes, key, ww, 0, 1)
    if walk is None:
        return None
    nodes = np.array(walk)
    e = np.searchsorted(key, nodes[:-1].astype(np.int64) * n_nodes + nodes[1:])
    return result(xy[nodes], eq[e], ea0[e], esp[e])
