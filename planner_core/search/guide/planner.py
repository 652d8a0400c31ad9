"""The guide planner: candidates built valid, the shortest kept, or the reason none exists."""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from planner_core.model.zones import Zone
from planner_core.problem.objective import feasibility_report
from planner_core.problem.scenario import UavProblem
from planner_core.search.guide.lattice import (
    Lattice,
    LatticePath,
    distance_field,
    search,
)
from planner_core.search.guide.occupancy import occupancy
from planner_core.search.guide.results import GuideRoute, NoGuide
from planner_core.search.guide.smoothing import fillet, pull, relax, subdivide, valid_route
from planner_core.search.guide.validity import (
    COMFORT,
    FINAL,
    Margins,
    World,
    endpoint_margins,
    fan_valid,
)
from planner_core.search.reference import assign_altitudes, flight_band, footprint_discs
from planner_core.search.visibility import shortest_path_among_discs

#: Cells across the map's longer side at most (the lattice's default resolution).
DEFAULT_CELLS = 300
#: Cells across the map's longer side when a narrow gap asks for finer cells.
MAX_CELLS = 420
#: Cells per narrowest gap between threat footprints.
CELLS_PER_GAP = 3.0
#: Inflation of the search's heuristic (weighted A*): the field already fixes the way
#: through the maze; the weight only breaks the ties between the layers.
SEARCH_WEIGHT = 1.05
#: Rounds of midpoint insertion and relaxation after the first relaxation.
SUBDIVISIONS = 3
#: Connection radii (in cells) tried, in turn, for the start and goal.
CONNECT_RADII = (2, 5, 12)


def cell_size(world: World, band: tuple[float, float], cells: int = DEFAULT_CELLS) -> float:
    """The lattice's cell side, m: the map over ``cells``, finer for a narrow gap.

    The narrowest gap between two threat footprints (largest cuts over the band)
    should span :data:`CELLS_PER_GAP` cells, down to the map over :data:`MAX_CELLS`.
    """
    xmin, ymin, xmax, ymax = world.terrain.bounds
    span = max(xmax - xmin, ymax - ymin)
    h = span / cells
    discs = footprint_discs(world.threats, band, "max")
    gaps: list[np.ndarray] = []
    if len(discs) > 1:
        c = np.array([d.center for d in discs])
        r = np.array([d.radius for d in discs])
        gap = np.hypot(*(c[:, None] - c[None]).transpose(2, 0, 1)) - r[:, None] - r[None]
        gaps.append(gap[np.triu_indices(len(discs), 1)])
    gaps.append(zone_gaps(world.threats.zones, discs))
    gap = np.concatenate(gaps)
    gap = gap[gap > 0]
    if gap.size:
        h = min(h, max(float(gap.min()) / CELLS_PER_GAP, span / MAX_CELLS))
    return h


def _ring_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Least distance between the boundaries of two rings (k, 2), from vertices to edges."""

    def vertex_edge(p: np.ndarray, ring: np.ndarray) -> float:
        q0, q1 = ring, np.roll(ring, -1, axis=0)
        e = q1 - q0
        t = np.clip(
            ((p[:, None] - q0[None]) * e[None]).sum(-1) / np.maximum((e * e).sum(-1), 1e-12),
            0.0,
            1.0,
        )
        foot = q0[None] + t[..., None] * e[None]
        return float(np.hypot(*(p[:, None] - foot).transpose(2, 0, 1)).min())

    return min(vertex_edge(a, b), vertex_edge(b, a))


def zone_gaps(zones: tuple[Zone, ...], discs: list[Any]) -> np.ndarray:
    """Gaps (m) between the zones' outer rings and from them to the footprint discs.

    Vertex-to-edge distances: exact between disjoint polygons (0 or less for
    overlapping ones, which the caller drops), so that a narrow gap between two
    zones, or a zone and a cylinder, gets its cells like one between discs.
    """
    rings = [np.asarray(z.polygon, dtype=float) for z in zones]
    out = []
    for i, a in enumerate(rings):
        for b in rings[i + 1 :]:
            out.append(_ring_distance(a, b))
        for d in discs:
            c = np.asarray(d.center, dtype=float)[None]
            out.append(_ring_distance(c, a) - d.radius)
    return np.asarray(out, dtype=float)


def _connect(
    world: World,
    lat: Lattice,
    free: np.ndarray,
    p: np.ndarray,
    margins: Margins,
    *,
    to_goal: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """Free nodes joined to ``p`` by a valid segment, and the segments' lengths.

    Nodes within :data:`CONNECT_RADII` cells are tried, the nearest ring first.
    ``to_goal``: the segments run from the node to ``p`` (the route's direction).
    """
    i0 = round((p[0] - lat.x0) / lat.h)
    j0 = round((p[1] - lat.y0) / lat.h)
    tan_p = margins.pitch * math.tan(world.limits.max_pitch)
    for radius in CONNECT_RADII:
        ii = np.arange(max(i0 - radius, 0), min(i0 + radius, lat.nx - 1) + 1)
        jj = np.arange(max(j0 - radius, 0), min(j0 + radius, lat.ny - 1) + 1)
        gi, gj, gk = np.meshgrid(ii, jj, np.arange(lat.layers), indexing="ij")
        nodes = lat.index(gi.ravel(), gj.ravel(), gk.ravel())
        nodes = nodes[free.reshape(-1)[nodes]]
        if nodes.size == 0:
            continue
        pts = lat.centre(nodes)
        hd = np.hypot(pts[:, 0] - p[0], pts[:, 1] - p[1])
        reach = np.abs(pts[:, 2] - p[2]) <= tan_p * hd
        nodes, pts = nodes[reach], pts[reach]
        if nodes.size == 0:
            continue
        ok = fan_valid(world, p, pts, margins, reverse=to_goal)
        if ok.any():
            return nodes[ok], np.linalg.norm(pts[ok] - p, axis=1)
    return np.zeros(0, dtype=np.int64), np.zeros(0)


class _Ends:
    """The start and goal with their margins (comfortable for the search, final for checks)."""

    def __init__(self, world: World, up: UavProblem) -> None:
        self.start = np.asarray(up.encoding.start, dtype=float)
        self.goal = np.asarray(up.encoding.goal, dtype=float)
        self.first = endpoint_margins(world, self.start, COMFORT)
        self.last = endpoint_margins(world, self.goal, COMFORT)
        self.first_f = endpoint_margins(world, self.start, FINAL)
        self.last_f = endpoint_margins(world, self.goal, FINAL)


def _finish(world: World, ends: _Ends, w: np.ndarray) -> np.ndarray | None:
    """The smoothed, filleted route from a valid polyline ``w``, or None if it fails a check.

    String pulling, then relaxation with :data:`SUBDIVISIONS` rounds of midpoints
    inserted (more vertices let a taut path follow a curved obstacle), then fillets.
    The most refined stage that passes the final check is returned.
    """
    w = pull(w, world, COMFORT, ends.first, ends.last)
    w = relax(w, world, COMFORT, ends.first, ends.last)
    stages = [w]
    for _ in range(SUBDIVISIONS):
        w = relax(subdivide(w), world, COMFORT, ends.first, ends.last)
        stages.append(w)
    for cand in reversed(stages):
        cand = fillet(cand, world, FINAL, ends.first_f, ends.last_f)
        if valid_route(cand, world, FINAL, ends.first_f, ends.last_f):
            return cand
    return None


def lattice_candidate(
    world: World, ends: _Ends, lat: Lattice, free: np.ndarray
) -> tuple[np.ndarray | None, LatticePath | None, str]:
    """The lattice route (smoothed), the raw lattice path, and what failed if anything."""
    s_nodes, s_cost = _connect(world, lat, free, ends.start, ends.first, to_goal=False)
    if s_nodes.size == 0:
        return None, None, "start"
    g_nodes, g_cost = _connect(world, lat, free, ends.goal, ends.last, to_goal=True)
    if g_nodes.size == 0:
        return None, None, "goal"
    field = distance_field(lat, free, (g_nodes, g_cost), ends.goal)
    if not np.isfinite(field[s_nodes // lat.layers]).any():
        return None, None, "path"
    args = (
        lat,
        free,
        world,
        (ends.start, ends.goal),
        (s_nodes, s_cost),
        (g_nodes, g_cost),
        (COMFORT, ends.first, ends.last),
    )
    path = search(*args, field=field, weight=SEARCH_WEIGHT)
    if path is None:
        return None, None, "path"
    best = _finish(world, ends, _polyline(lat, ends, path))
    return best, path, "" if best is not None else "smoothing"


def _polyline(lat: Lattice, ends: _Ends, path: LatticePath) -> np.ndarray:
    return np.vstack([ends.start, lat.centre(path.nodes), ends.goal])


def _length(w: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(w, axis=0), axis=1).sum())


def disc_candidate(world: World, ends: _Ends, band: tuple[float, float]) -> np.ndarray | None:
    """The exact shortest way around the largest footprints, with LP altitudes, if valid."""
    discs = footprint_discs(world.threats, band, "max")
    grow = 4.0 * COMFORT.threat
    centres = np.array([d.center for d in discs], dtype=float).reshape(-1, 2)
    radii = np.array([d.radius for d in discs], dtype=float) + grow
    for p in (ends.start, ends.goal):  # the ends stay outside the grown discs
        if len(radii):
            room = np.hypot(centres[:, 0] - p[0], centres[:, 1] - p[1]) * (1 - 1e-9)
            radii = np.minimum(radii, np.maximum(room, 1e-6))
    xmin, ymin, xmax, ymax = world.terrain.bounds
    inset = 1e-6 * max(xmax - xmin, ymax - ymin)
    box = (xmin + inset, ymin + inset, xmax - inset, ymax - inset)
    sp = shortest_path_among_discs(ends.start[:2], ends.goal[:2], centres, radii, box)
    if sp is None:
        return None
    xy = sp.polyline(2.0 * np.pi / 256)
    n_inner = xy.shape[0] - 2
    bounds = np.tile(np.array(band, dtype=float), (max(n_inner, 0), 1))
    lim = world.limits
    # the LP keeps the comfortable margins, so that the smoothing may start from it
    snug = dataclasses.replace(
        lim,
        min_agl=lim.min_agl + 2.0 * COMFORT.agl,
        max_agl=None if lim.max_agl is None else lim.max_agl - 2.0 * COMFORT.band,
        max_pitch=math.atan(COMFORT.pitch * math.tan(lim.max_pitch)),
    )
    z, slack = assign_altitudes(
        xy, float(ends.start[2]), float(ends.goal[2]), world.terrain, snug, bounds
    )
    if not math.isfinite(slack) or slack > 0:
        return None
    w = np.column_stack([xy, z])
    if not valid_route(w, world, COMFORT, ends.first, ends.last):
        return None
    return _finish(world, ends, w)


def plan_guide(
    up: UavProblem, *, deadline: float | None = None, cells: int = DEFAULT_CELLS
) -> GuideRoute | NoGuide:
    """A feasible route for one UAV, built valid (see the package docstring), or NoGuide.

    ``deadline`` (a ``time.perf_counter()`` value) is accepted for the caller's budget;
    the lattice search runs to the end, the optional candidates are skipped after it.
    """
    from planner_core.search.guide.diagnosis import diagnose

    t0 = time.perf_counter()
    prob = up.problem
    world = World.build(prob.terrain, prob.threats, prob.limits, prob.sight)
    ends = _Ends(world, up)
    direct = np.vstack([ends.start, ends.goal])
    candidates: list[tuple[str, np.ndarray]] = []
    details: dict[str, float | str] = {}
    if valid_route(direct, world, FINAL, ends.first_f, ends.last_f):
        candidates.append(("direct", direct))
    band = flight_band(up.encoding, prob.terrain, prob.limits)
    lat = None
    free = None
    path = None
    failure = ""
    if not candidates:
        lat = Lattice.build(
            prob.terrain.bounds, band, prob.limits.max_pitch, cell_size(world, band, cells)
        )
        code = occupancy(world, lat, COMFORT)
        free = code == 0
        w, path, failure = lattice_candidate(world, ends, lat, free)
        details.update(cell_m=lat.h, layers=float(lat.layers), dz_m=lat.dz)
        if path is not None:
            details["expansions"] = float(path.expansions)
        if w is not None:
            candidates.append(("lattice", w))
        if deadline is None or time.perf_counter() < deadline:
            wd = disc_candidate(world, ends, band)
            if wd is not None:
                candidates.append(("discs", wd))
    best: tuple[float, str, np.ndarray] | None = None
    for method, w in candidates:
        rep = feasibility_report(w, prob.terrain, prob.threats, prob.limits, sight=prob.sight)
        wrong = [v for v in rep.violated if v != "range"]  # the range is judged below
        if wrong:  # a construction bug: never hand it out
            details[f"rejected_{method}"] = ", ".join(wrong)
            continue
        if best is None or rep.length_m < best[0]:
            best = (rep.length_m, method, w)
    seconds = time.perf_counter() - t0
    if best is not None and 2.0 * best[0] <= prob.limits.max_range:
        rep = feasibility_report(best[2], prob.terrain, prob.threats, prob.limits, sight=prob.sight)
        return GuideRoute(best[2], rep, best[1], seconds, details)
    return diagnose(
        up,
        world,
        band,
        lat,
        free,
        failure,
        None if best is None else best[2],
        t0,
        path=path,
    )
