"""Why there is no route: lift one constraint at a time and name the one that blocks.

- Range: a route was found but is too long. When the horizontal lower bound
  (the exact shortest way around the footprints no altitude in the band avoids,
  :func:`planner_core.search.reference.horizontal_lower_bound`) already exceeds
  what ``max_range_m`` allows, that is a proof; otherwise the statement gives the
  guide's length and the bound, and says the guide found nothing shorter.
- Ceiling: with a ``max_altitude_m``, the lattice is searched again with the band
  reaching over every threat; if a route then exists, the ceiling blocks, and the
  statement gives the lowest altitude that route needs and the threats it
  overflies.
- Threats: the lattice is searched with the threats' nodes allowed at a high
  price per node; the threats that cheapest route still crosses are the ones that
  close the way (a wall with no gap, or a gap no pitch-limited climb can use).
- Terrain: what remains (the band cannot clear the ground anywhere across).
- Start and goal: no free lattice node is reachable from them within the pitch
  limit (they sit in a pocket of terrain or threats).
- Smoothing: the lattice found a way, but no smoothing of it meets every limit
  (the lattice's own turns are not the route's); the statement gives the taut
  way's length, its sharpest turn and steepest pitch against the limits and the
  lower bound against the range. The same when the priced search of the threats
  step crosses no threat (the lattice had a way): never an empty list of threats.

The priced search of the threats step is bounded (:data:`MAX_EXPANSIONS`: it
explores the whole reachable lattice before it pays for a threat, which took 7-14 s
on a blocked 80 km map); when it gives up, the same priced search runs over the
map's cells instead (:func:`_priced_cells`: a cell costs its width, one that only
threats close at every altitude of the band that width plus
:data:`THREAT_PRICE_M`, one the terrain closes at every altitude is impassable;
no pitch), and the threats it crosses are named.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from planner_core.model.jit import kernel
from planner_core.model.threats import Cylinder, Sphere
from planner_core.model.zones import Zone, touches_xy
from planner_core.problem.scenario import UavProblem
from planner_core.search.guide.lattice import Lattice, LatticePath, distance_field, search
from planner_core.search.guide.occupancy import THREAT, _cell_ground_py, box_threats, occupancy
from planner_core.search.guide.results import NoGuide
from planner_core.search.guide.sight import radars_seeing
from planner_core.search.guide.validity import COMFORT, World
from planner_core.search.reference import footprint_discs, horizontal_lower_bound
from planner_core.search.visibility import segments_clear_of_discs

#: Extra cost of entering a node inside a threat in the diagnosis search, m.
THREAT_PRICE_M = 1.0e7
#: The priced 3-D search gives up after this many expansions (about a second); the
#: threats are then named by the priced 2-D search over the map's cells.
MAX_EXPANSIONS = 150_000


def _km(m: float, digits: int = 1) -> str:
    return f"{m / 1000.0:.{digits}f} km"


def _digits(allowed: float, *lengths: float) -> int:
    """Decimals (of km) that tell each length from the allowed one: 1, or 3 when close."""
    return 1 if all(abs(x - allowed) >= 100.0 for x in lengths) else 3


def _touched(up: UavProblem, lb_path: np.ndarray | None, band: tuple[float, float]) -> list[str]:
    """Names of the footprint discs the lower bound's path bends around (its tangent points)."""
    if lb_path is None or len(lb_path) < 3:
        return []
    discs = footprint_discs(up.problem.threats, band, "min")
    names = []
    for d in discs:
        gap = np.abs(np.hypot(*(lb_path[1:-1] - np.array(d.center)).T) - d.radius)
        if gap.size and gap.min() <= 1e-6 * max(d.radius, 1.0) + 1e-3:
            names.append(d.name)
    return names


def _range(up: UavProblem, route: np.ndarray, t0: float) -> NoGuide:
    limits = up.problem.limits
    allowed = 0.5 * limits.max_range
    d = np.diff(route, axis=0)
    length = float(np.linalg.norm(d, axis=1).sum())
    lb = horizontal_lower_bound(up)
    touched = _touched(up, lb.path, lb.band)
    details: dict[str, float | str] = {
        "route_length_m": length,
        "lower_bound_m": float(lb.length),
        "allowed_length_m": allowed,
        "max_range_m": float(limits.max_range),
        "obstacles": ", ".join(touched),
    }
    way = f"the shortest way around {', '.join(touched)}" if touched else "the straight line"
    if lb.length > allowed:
        n = _digits(allowed, lb.length)
        statement = (
            f"{way} is {_km(lb.length, n)}; max_range_m {limits.max_range:.0f} allows "
            f"{_km(allowed, n)} (2 x length <= max_range_m)"
        )
        details["proof"] = "lower bound"
    else:
        n = _digits(allowed, length, lb.length)
        statement = (
            f"the shortest route found is {_km(length, n)} ({way} is {_km(lb.length, n)}, "
            f"no route is shorter); max_range_m {limits.max_range:.0f} allows "
            f"{_km(allowed, n)}"
        )
        details["proof"] = "none"
    return NoGuide("range", statement, details, time.perf_counter() - t0, route=route)


def _top(t: Sphere | Cylinder | Zone, terrain_top: float = np.inf) -> float:
    """The highest altitude of a threat, m (a zone's AGL ceiling over the highest ground)."""
    if isinstance(t, Zone):
        if t.upper is None:
            return np.inf
        return t.upper + (terrain_top if t.upper_ref == "agl" else 0.0)
    return t.height if isinstance(t, Cylinder) else t.center[2] + t.radius


def _unlimited(world: World, band: tuple[float, float]) -> tuple[World, tuple[float, float]]:
    """The world without the ceiling, and a band that reaches over every threat."""
    tops = [band[1]]
    for t in world.threats.threats:
        if isinstance(t, Cylinder):
            tops.append(t.height + 100.0)
        elif isinstance(t, Sphere):
            tops.append(t.center[2] + t.radius + 100.0)
        elif isinstance(t, Zone) and t.upper is not None:  # an unlimited zone: no way over
            tops.append(_top(t, world.terrain.max_elevation) + 100.0)
    limits = dataclasses.replace(world.limits, max_altitude=None)
    hi = max(tops)
    if limits.max_agl is not None:
        hi = min(hi, world.terrain.max_elevation + limits.max_agl)
    return World.build(world.terrain, world.threats, limits, world.sight), (
        band[0],
        max(hi, band[1]),
    )


def _crossings_py(walled: np.ndarray, nx: int, ny: int, goal_cells: np.ndarray) -> np.ndarray:
    """Per cell, the fewest walled cells a path of 8-connected cells enters to a goal cell.

    A 0-1 breadth-first search from the goal cells (``walled`` (ny * nx,) bool).
    """
    n = nx * ny
    dist = np.full(n, np.inf)
    # a deque in a ring: 0-cost moves go to the front; it never holds a cell more than
    # twice (its entries' distances differ by at most 1), so 2n + 8 slots suffice
    cap = 2 * n + 8
    queue = np.empty(cap, dtype=np.int64)
    head = 0
    count = 0
    for c in goal_cells:
        if dist[c] > 0.0:
            dist[c] = 0.0
            queue[(head + count) % cap] = c
            count += 1
    while count > 0:
        u = queue[head]
        head = (head + 1) % cap
        count -= 1
        w = 1.0 if walled[u] else 0.0
        ui = u % nx
        uj = u // nx
        for dj in range(-1, 2):
            for di in range(-1, 2):
                vi = ui + di
                vj = uj + dj
                if (di == 0 and dj == 0) or vi < 0 or vj < 0 or vi >= nx or vj >= ny:
                    continue
                v = vj * nx + vi
                if dist[u] + w < dist[v] and count < cap:
                    dist[v] = dist[u] + w
                    if w == 0.0:
                        head = (head - 1) % cap
                        queue[head] = v
                    else:
                        queue[(head + count) % cap] = v
                    count += 1
    return dist


_crossings_kernel = kernel(_crossings_py)


def _crossings(code: np.ndarray, soft: np.ndarray, lat: Lattice, g_nodes: np.ndarray) -> np.ndarray:
    """Per cell (nx * ny,), a lower bound on the threat nodes any path to the goal enters.

    A column without a node that is soft and free of threats can only be crossed
    through a threat node; the fewest such columns on the way to a goal cell bound
    the priced nodes from below, so ``THREAT_PRICE_M`` times it keeps the threat
    search's heuristic admissible and steers it past the start's side of a wall
    (without it, every node closer than one price is expanded first).
    """
    walled = ~np.any(soft & ((code & THREAT) == 0), axis=2).reshape(-1)
    cells = np.unique(g_nodes // lat.layers).astype(np.int64)
    return _crossings_kernel(np.ascontiguousarray(walled), lat.nx, lat.ny, cells)


def _max_turn_pitch(w: np.ndarray) -> tuple[float, float]:
    """The sharpest turn and the steepest pitch of a polyline (n, 3), degrees."""
    d = np.diff(w, axis=0)
    h = np.hypot(d[:, 0], d[:, 1])
    pitch = float(np.degrees(np.arctan2(np.abs(d[:, 2]), h)).max()) if len(d) else 0.0
    if len(d) < 2:
        return 0.0, pitch
    u, v = d[:-1, :2], d[1:, :2]
    den = h[:-1] * h[1:]
    cos = np.where(den > 0, (u * v).sum(axis=1) / np.where(den > 0, den, 1.0), 1.0)
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))).max()), pitch


def _unbuilt(
    up: UavProblem, world: World, lat: Lattice, path: LatticePath | None, t0: float
) -> NoGuide:
    """The lattice had a way, but no route meeting every limit was built from it."""
    from planner_core.search.guide.planner import _Ends, _polyline
    from planner_core.search.guide.smoothing import pull

    limits = up.problem.limits
    lb = horizontal_lower_bound(up)
    touched = _touched(up, lb.path, lb.band)
    allowed = 0.5 * limits.max_range
    max_turn = float(np.degrees(limits.max_turn))
    max_pitch = float(np.degrees(limits.max_pitch))
    details: dict[str, float | str] = {
        "cell_m": lat.h,
        "lower_bound_m": float(lb.length),
        "allowed_length_m": allowed,
        "max_turn_deg": max_turn,
        "max_pitch_deg": max_pitch,
        "obstacles": ", ".join(touched),
    }
    way = f"the shortest way around {', '.join(touched)}" if touched else "the straight line"
    bound = f"{way} is {_km(lb.length)}; max_range_m {limits.max_range:.0f} allows {_km(allowed)}"
    if path is None:
        statement = (
            f"no route meeting every limit was found at the guide's resolution (cells of "
            f"{lat.h:.0f} m; max_turn_deg {max_turn:g}, max_pitch_deg {max_pitch:g}); {bound}"
        )
        return NoGuide("map", statement, details, time.perf_counter() - t0)
    ends = _Ends(world, up)
    taut = pull(_polyline(lat, ends, path), world, COMFORT, ends.first, ends.last)
    turn, pitch = _max_turn_pitch(taut)
    length = float(np.linalg.norm(np.diff(taut, axis=0), axis=1).sum())
    details.update(way_length_m=length, way_turn_deg=turn, way_pitch_deg=pitch)
    if turn > max_turn:
        constraint, what = "turn", f"a turn of {turn:.1f} deg; max_turn_deg is {max_turn:g}"
    elif pitch > max_pitch:
        constraint, what = "pitch", f"a pitch of {pitch:.1f} deg; max_pitch_deg is {max_pitch:g}"
    else:
        constraint = "map"
        what = (
            f"a turn of {turn:.1f} deg and a pitch of {pitch:.1f} deg, within the limits, but "
            f"it could not be smoothed into a valid route at cells of {lat.h:.0f} m"
        )
    statement = f"the only way the guide planner found ({_km(length)}) needs {what}; {bound}"
    return NoGuide(constraint, statement, details, time.perf_counter() - t0)


def diagnose(
    up: UavProblem,
    world: World,
    band: tuple[float, float],
    lat: Lattice | None,
    free: np.ndarray | None,
    failure: str,
    route: np.ndarray | None,
    t0: float,
    *,
    path: LatticePath | None = None,
) -> NoGuide:
    """The NoGuide of a failed plan (see the module docstring)."""
    from planner_core.search.guide.planner import _Ends, lattice_candidate

    limits = up.problem.limits
    if route is not None:
        return _range(up, route, t0)
    if lat is None or free is None:
        return NoGuide("map", "no route was built", {}, time.perf_counter() - t0)
    if failure == "smoothing":
        return _unbuilt(up, world, lat, path, t0)
    where = {"start": up.encoding.start, "goal": up.encoding.goal}.get(failure)
    if where is not None:
        return NoGuide(
            "map",
            f"no lattice node within {12 * lat.h:.0f} m of the {failure} "
            f"({where[0]:.0f}, {where[1]:.0f}, {where[2]:.0f}) can be reached within the "
            f"pitch limit of {np.degrees(limits.max_pitch):.1f} deg",
            {"cell_m": lat.h},
            time.perf_counter() - t0,
        )
    if limits.max_altitude is not None:
        w2, band2 = _unlimited(world, band)
        lat2 = Lattice.build(world.terrain.bounds, band2, limits.max_pitch, lat.h)
        free2 = occupancy(w2, lat2, COMFORT) == 0
        route2, _, _ = lattice_candidate(w2, _Ends(w2, up), lat2, free2)
        if route2 is not None:
            need = float(route2[:, 2].max())
            ceiling = float(limits.max_altitude)
            g_top = world.terrain.max_elevation
            over = [
                k
                for k in overflown(world, route2)
                if _top(world.threats.threats[k], g_top) > ceiling
            ]
            if over:
                names = ", ".join(world.threats.names[k] for k in over)
                tops = ", ".join(f"{_top(world.threats.threats[k], g_top):.0f} m" for k in over)
                statement = (
                    f"every way at or below the ceiling is closed; the shortest way over "
                    f"crosses {names} (top {tops}) and climbs to {need:.0f} m; "
                    f"max_altitude_m is {ceiling:.0f} m"
                )
            else:
                statement = (
                    f"every way at or below the ceiling is closed (within the pitch limit of "
                    f"{np.degrees(limits.max_pitch):.1f} deg); the shortest way found climbs "
                    f"to {need:.0f} m; max_altitude_m is {ceiling:.0f} m"
                )
            return NoGuide(
                "ceiling",
                statement,
                {"needed_altitude_m": need, "max_altitude_m": ceiling},
                time.perf_counter() - t0,
                route=route2,
            )
    code = occupancy(world, lat, COMFORT)
    soft = (code & ~np.uint8(THREAT)) == 0
    extra = np.where((code & THREAT) != 0, THREAT_PRICE_M, 0.0).reshape(-1)
    ends = _Ends(world, up)
    from planner_core.search.guide.planner import _connect

    s_nodes, s_cost = _connect(world, lat, soft, ends.start, ends.first, to_goal=False)
    g_nodes, g_cost = _connect(world, lat, soft, ends.goal, ends.last, to_goal=True)
    if s_nodes.size and g_nodes.size:
        field = distance_field(lat, soft, (g_nodes, g_cost), ends.goal)
        field = field + THREAT_PRICE_M * _crossings(code, soft, lat, g_nodes)
        path = search(
            lat,
            soft,
            world,
            (ends.start, ends.goal),
            (s_nodes, s_cost),
            (g_nodes, g_cost),
            (COMFORT, ends.first, ends.last),
            extra=extra,
            any_angle=False,
            field=field,
            max_expansions=MAX_EXPANSIONS,
        )
        crossed = None
        if path is not None:
            crossed = path.nodes[extra[path.nodes] > 0]
        else:
            crossed = _priced_cells(lat, code, ends.start, ends.goal)
        if crossed is not None:
            hit = box_threats(world, lat, crossed, COMFORT)
            names = [world.threats.names[i] for i in sorted(hit)]
            if world.sight is not None:  # line-of-sight radars: their seen volumes
                names += radars_seeing(
                    world.params,
                    world.heights.shape,
                    lat,
                    crossed,
                    COMFORT.threat,
                    _cell_ground_py,
                    world.sight.names,
                )
            if not names:  # the lattice had a way around every threat
                return _unbuilt(up, world, lat, path, t0)
            lo, hi = band
            return NoGuide(
                "threat:" + names[0] if len(names) == 1 else "threat:" + ",".join(names),
                f"no way around or over {', '.join(names)} inside the map at altitudes "
                f"{lo:.0f}-{hi:.0f} m within the pitch limit of "
                f"{np.degrees(limits.max_pitch):.1f} deg",
                {"threats": ", ".join(names), "band_low_m": lo, "band_high_m": hi},
                time.perf_counter() - t0,
            )
    lo, hi = band
    return NoGuide(
        "terrain",
        f"the terrain closes every way at altitudes {lo:.0f}-{hi:.0f} m "
        f"(min_agl_m {limits.min_agl:g}, pitch limit {np.degrees(limits.max_pitch):.1f} deg)",
        {"band_low_m": lo, "band_high_m": hi},
        time.perf_counter() - t0,
    )


def _priced_cells(
    lat: Lattice, code: np.ndarray, start: np.ndarray, goal: np.ndarray
) -> np.ndarray | None:
    """The threat nodes of the cheapest priced way over the map's cells, or None.

    Cells are joined to their 8 neighbours; entering one costs the step's length,
    plus :data:`THREAT_PRICE_M` when every node of the cell is blocked and threats
    block some; a cell the terrain (or the band) closes at every altitude cannot be
    entered. Returns the threat-blocked nodes of the crossed cells (None: no way).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    ny, nx, _ = code.shape
    free_cell = (code == 0).any(axis=2)
    threat_only = (code & ~np.uint8(THREAT)) == 0  # per node: nothing but threats blocks
    soft_cell = threat_only.any(axis=2)
    price = np.where(free_cell, 0.0, np.where(soft_cell, THREAT_PRICE_M, np.inf)).reshape(-1)
    idx = np.arange(nx * ny).reshape(ny, nx)
    rows, cols, weights = [], [], []
    for dj, di in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = idx[max(0, -dj) : ny - max(0, dj), max(0, -di) : nx - max(0, di)].ravel()
        b = idx[max(0, dj) : ny + min(0, dj) or None, max(0, di) : nx + min(0, di) or None]
        b = b.ravel()
        step = lat.h * float(np.hypot(di, dj))
        for u, v in ((a, b), (b, a)):
            ok = np.isfinite(price[v]) & np.isfinite(price[u])
            rows.append(u[ok])
            cols.append(v[ok])
            weights.append(step + price[v[ok]])
    graph = coo_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
        shape=(nx * ny, nx * ny),
    ).tocsr()

    def cell(p: np.ndarray) -> int:
        i = min(max(round((p[0] - lat.x0) / lat.h), 0), nx - 1)
        j = min(max(round((p[1] - lat.y0) / lat.h), 0), ny - 1)
        return int(j * nx + i)

    s, g = cell(start), cell(goal)
    dist, pred = dijkstra(graph, indices=s, return_predecessors=True)
    if not np.isfinite(dist[g]):
        return None
    way = [g]
    while way[-1] != s and pred[way[-1]] >= 0:
        way.append(int(pred[way[-1]]))
    cells = np.array([c for c in way if not free_cell.reshape(-1)[c]], dtype=np.int64)
    if cells.size == 0:
        return np.zeros(0, dtype=np.int64)
    j, i = np.divmod(cells, nx)
    blocked = (code[j, i] & THREAT) != 0  # (cells, L)
    cj, k = np.nonzero(blocked)
    return np.asarray(lat.index(i[cj], j[cj], k), dtype=np.int64)


def overflown(world: World, route: np.ndarray) -> list[int]:
    """ThreatSet indices of the threats whose footprint the route's ground track crosses."""
    out = []
    a, b = route[:-1, :2], route[1:, :2]
    for k, t in enumerate(world.threats.threats):
        if isinstance(t, Zone):
            packed = t.packed()
            if any(touches_xy(packed, 0, *p, *q, 0.0) for p, q in zip(a, b, strict=True)):
                out.append(k)
            continue
        c = np.array(t.center[:2], dtype=float)
        if not segments_clear_of_discs(a, b, c[None], np.array([t.radius])).all():
            out.append(k)
    return out
