"""From a valid polyline to a short one: string pulling, vertex relaxation, turn fillets.

Every step keeps the polyline valid because it only ever accepts a change whose
new segments pass the exact segment test (:mod:`planner_core.search.guide.validity`):

- :func:`pull`: greedy string pulling. From each kept vertex, the farthest later
  vertex reachable by one valid segment (scanning forward until the first
  failure) becomes the next one.
- :func:`relax`: vertex relaxation. Each interior vertex moves towards the
  nearest point of the segment joining its neighbours (the whole way, or a half,
  a quarter, ... of it), or is dropped when its neighbours see each other; rounds
  repeat until the length stops falling. The result is taut at the test's margins.
- :func:`fillet`: the turn limit holds at every vertex. A corner sharper than the
  limit is replaced by ``n`` vertices close to it, each turning ``1/n`` of the
  corner (the limit has no minimum segment length); the fillet starts and ends
  ``e`` metres (horizontally) from the corner on its two segments and ``e``
  shrinks until its segments are valid. A taut path keeps a margin from every
  obstacle, so a small enough fillet always fits unless the corner is at the pitch
  limit too (then the fillet is also tried level at the corner's altitude).

The smoothing runs with the comfortable margins, the fillets with the final
ones: the difference is the room a fillet needs to cut a corner.
"""

from __future__ import annotations

import math

import numpy as np

from planner_core.model.jit import kernel
from planner_core.search.guide.validity import (
    Margins,
    World,
    segment_ok,
    segments_valid,
    turn_angles,
)

#: Rounds of vertex relaxation at most.
RELAX_ROUNDS = 60
#: Halvings of a relaxation step before a vertex is left where it is.
RELAX_HALVINGS = 7


def _pull_py(
    w: np.ndarray,
    heights: np.ndarray,
    params: np.ndarray,
    spheres: np.ndarray,
    cylinders: np.ndarray,
    zones: np.ndarray,
    margins: np.ndarray,
    first: np.ndarray,
    last: np.ndarray,
) -> np.ndarray:
    """Indices of the vertices greedy string pulling keeps (start and goal included)."""
    n = w.shape[0]
    keep = np.empty(n, dtype=np.int64)
    keep[0] = 0
    m = 1
    i = 0
    while i < n - 1:
        best = i + 1
        for j in range(i + 2, n):
            mm = first if i == 0 else (last if j == n - 1 else margins)
            if i == 0 and j == n - 1:
                mm = np.minimum(first, last)
            if segment_ok(
                w[i, 0],
                w[i, 1],
                w[i, 2],
                w[j, 0],
                w[j, 1],
                w[j, 2],
                heights,
                params,
                spheres,
                cylinders,
                zones,
                mm,
            ):
                best = j
            else:
                break
        keep[m] = best
        m += 1
        i = best
    return keep[:m]


def _relax_py(
    w: np.ndarray,
    heights: np.ndarray,
    params: np.ndarray,
    spheres: np.ndarray,
    cylinders: np.ndarray,
    zones: np.ndarray,
    margins: np.ndarray,
    first: np.ndarray,
    last: np.ndarray,
    rounds: int,
    halvings: int,
) -> np.ndarray:
    """Vertex relaxation of ``w`` (n, 3) in place; returns the mask of kept vertices."""
    n = w.shape[0]
    alive = np.ones(n, dtype=np.bool_)
    for _ in range(rounds):
        gain = 0.0
        total = 0.0
        prev = 0
        i = 1
        while i < n - 1:
            if not alive[i]:
                i += 1
                continue
            nxt = i + 1
            while not alive[nxt]:
                nxt += 1
            a = w[prev]
            b = w[nxt]
            p = w[i]
            la = math.sqrt(((p - a) ** 2).sum())
            lb = math.sqrt(((b - p) ** 2).sum())
            total += la + lb
            # drop the vertex when its neighbours see each other
            mm = margins
            if prev == 0 and nxt == n - 1:
                mm = np.minimum(first, last)
            elif prev == 0:
                mm = first
            elif nxt == n - 1:
                mm = last
            if segment_ok(
                a[0], a[1], a[2], b[0], b[1], b[2], heights, params, spheres, cylinders, zones, mm
            ):
                alive[i] = False
                gain += la + lb - math.sqrt(((b - a) ** 2).sum())
                i = nxt
                continue
            d = b - a
            dd = (d * d).sum()
            t = 0.0
            if dd > 0.0:
                t = min(max(((p - a) * d).sum() / dd, 0.0), 1.0)
            target = a + t * d
            step = 1.0
            for _h in range(halvings):
                q = p + step * (target - p)
                ma = first if prev == 0 else margins
                mb = last if nxt == n - 1 else margins
                if segment_ok(
                    a[0],
                    a[1],
                    a[2],
                    q[0],
                    q[1],
                    q[2],
                    heights,
                    params,
                    spheres,
                    cylinders,
                    zones,
                    ma,
                ) and segment_ok(
                    q[0],
                    q[1],
                    q[2],
                    b[0],
                    b[1],
                    b[2],
                    heights,
                    params,
                    spheres,
                    cylinders,
                    zones,
                    mb,
                ):
                    na = math.sqrt(((q - a) ** 2).sum())
                    nb = math.sqrt(((b - q) ** 2).sum())
                    if na + nb < la + lb:
                        gain += la + lb - na - nb
                        w[i, 0] = q[0]
                        w[i, 1] = q[1]
                        w[i, 2] = q[2]
                    break
                step *= 0.5
            prev = i
            i = nxt
        if total <= 0.0 or gain <= 1e-7 * total:
            break
    return alive


_pull_kernel = kernel(_pull_py)
_relax_kernel = kernel(_relax_py)


def _args(world: World, m: Margins, first: Margins, last: Margins) -> tuple[np.ndarray, ...]:
    return (
        world.heights,
        world.params,
        world.spheres,
        world.cylinders,
        world.zones,
        world.margins(m),
        world.margins(first),
        world.margins(last),
    )


def pull(w: np.ndarray, world: World, m: Margins, first: Margins, last: Margins) -> np.ndarray:
    """Greedy string pulling of a valid polyline ``w`` (n, 3): a sub-sequence of its vertices."""
    w = np.ascontiguousarray(w, dtype=np.float64)
    keep = _pull_kernel(w, *_args(world, m, first, last))
    return w[keep]


def relax(w: np.ndarray, world: World, m: Margins, first: Margins, last: Margins) -> np.ndarray:
    """Vertex relaxation of a valid polyline ``w`` (n, 3) (a new array)."""
    w = np.array(w, dtype=np.float64, order="C")
    alive = _relax_kernel(w, *_args(world, m, first, last), RELAX_ROUNDS, RELAX_HALVINGS)
    return w[alive]


def subdivide(w: np.ndarray) -> np.ndarray:
    """``w`` (n, 3) with the midpoint of every segment inserted: (2n - 1, 3).

    A segment's halves are valid where it is (every test is a property of its points
    or its slope).
    """
    out = np.empty((2 * w.shape[0] - 1, 3))
    out[0::2] = w
    out[1::2] = 0.5 * (w[:-1] + w[1:])
    return out


def _fillet_points(
    q: np.ndarray, v: np.ndarray, nxt: np.ndarray, e: float, n: int, level: bool
) -> np.ndarray | None:
    """``n`` vertices replacing corner ``v`` (from ``q``, towards ``nxt``): (n, 3) or None.

    The first lies on ``q -> v`` and the last on ``v -> nxt``, each ``e`` m from ``v``
    horizontally; the ``n - 1`` segments between them turn by equal angles. Altitudes
    follow the two segments (``level``: all at ``v``'s altitude), linear in the
    horizontal distance along the fillet.
    """
    hin = float(np.hypot(*(v[:2] - q[:2])))
    hout = float(np.hypot(*(nxt[:2] - v[:2])))
    if hin <= e or hout <= e or n < 2:
        return None
    p1 = v + (q - v) * (e / hin)
    p2 = v + (nxt - v) * (e / hout)
    if level:
        p1[2] = v[2]
        p2[2] = v[2]
    u_in = (v[:2] - q[:2]) / hin
    u_out = (nxt[:2] - v[:2]) / hout
    cross = u_in[0] * u_out[1] - u_in[1] * u_out[0]
    theta = math.acos(min(max(float(u_in @ u_out), -1.0), 1.0))
    phi = math.copysign(theta / n, cross if cross != 0 else 1.0)
    ks = np.arange(1, n)
    ang = ks * phi
    dirs = np.column_stack(
        [
            u_in[0] * np.cos(ang) - u_in[1] * np.sin(ang),
            u_in[0] * np.sin(ang) + u_in[1] * np.cos(ang),
        ]
    )
    chord = p2[:2] - p1[:2]
    s = dirs.sum(axis=0)
    ls = float(np.hypot(*s))
    if ls <= 0:
        return None
    seg = float(np.hypot(*chord)) / ls
    xy = p1[:2] + np.vstack([np.zeros(2), np.cumsum(dirs * seg, axis=0)])
    xy[-1] = p2[:2]
    dist = np.concatenate([[0.0], np.cumsum(np.full(n - 1, seg))])
    frac = dist / dist[-1]
    z = p1[2] + frac * (p2[2] - p1[2])
    return np.column_stack([xy, z])


def fillet(w: np.ndarray, world: World, m: Margins, first: Margins, last: Margins) -> np.ndarray:
    """``w`` (n, 3) with every corner sharper than the turn limit filleted (see the module).

    A corner that no fillet fits is left as it is (the route then fails the turn limit
    and the caller knows it from the check).
    """
    max_turn = world.limits.max_turn * (1.0 - 1e-9)
    turns = turn_angles(w)
    if not np.any(turns > max_turn):
        return w
    out = [w[0]]
    n = w.shape[0]
    for i in range(1, n - 1):
        v = w[i]
        q = out[-1]
        nxt = w[i + 1]
        theta = float(turn_angles(np.vstack([q, v, nxt]))[0])
        if theta <= max_turn:
            out.append(v)
            continue
        k = math.ceil(theta / max_turn)
        # the new vertices take every turn: k of them, each theta / k
        hin = float(np.hypot(*(v[:2] - q[:2])))
        hout = float(np.hypot(*(nxt[:2] - v[:2])))
        e = 0.4 * min(hin, hout)
        placed = None
        while e > 1e-3 and placed is None:
            for level in (False, True):
                pts = _fillet_points(q, v, nxt, e, k, level)
                if pts is None:
                    continue
                chain = np.vstack([q, pts, nxt])
                mm = [m] * (chain.shape[0] - 1)
                if len(out) == 1:
                    mm[0] = first
                if i + 1 == n - 1:
                    mm[-1] = last
                ok = all(
                    segment_ok(*chain[s], *chain[s + 1], *_kernel_args(world, mm[s]))
                    for s in range(chain.shape[0] - 1)
                )
                if ok and np.all(turn_angles(chain)[1:-1] <= max_turn):
                    placed = pts
                    break
            e *= 0.25
        if placed is None:
            out.append(v)
        else:
            out.extend(placed)
    out.append(w[-1])
    return np.array(out)


def _kernel_args(world: World, m: Margins) -> tuple[np.ndarray, ...]:
    return (
        world.heights,
        world.params,
        world.spheres,
        world.cylinders,
        world.zones,
        world.margins(m),
    )


def valid_route(w: np.ndarray, world: World, m: Margins, first: Margins, last: Margins) -> bool:
    """Whether every segment of ``w`` passes the test and every turn the limit."""
    ok = segments_valid(world, w, m)
    if w.shape[0] > 2:
        ok[0] = segments_valid(world, w[:2], first)[0]
        ok[-1] = segments_valid(world, w[-2:], last)[0]
    else:
        both = Margins(
            min(first.agl, last.agl),
            min(first.band, last.band),
            min(first.threat, last.threat),
            min(first.pitch, last.pitch),
        )
        ok = segments_valid(world, w, both)
    turns_ok = bool(np.all(turn_angles(w) <= world.limits.max_turn * (1.0 - 1e-9)))
    return bool(np.all(ok)) and turns_ok
