"""The guide's 3-D lattice and its compiled A* search.

Nodes are the centres of horizontal cells of side ``h`` (``nx`` by ``ny`` inside
the map) at altitude layers ``z[k]`` (``dz`` apart, from the band's bottom to its
top). A move goes to one of the 8 horizontal neighbours and up or down by at most
``climb`` layers, where ``climb * dz`` stays within 90 % of the pitch limit over
the move's horizontal length: every lattice edge respects the pitch limit.

Which nodes are free is :mod:`planner_core.search.guide.occupancy`'s business; it
guarantees that an edge between two free nodes is a valid segment (each half of
the edge lies in its end node's *box*, the cell times ``z[k] +- half_dz``, and
the boxes of free nodes are clear). The search itself is plain A* with the
admissible heuristic ``sqrt(octile(horizontal)^2 + dz^2)`` (each edge is at least
as long as its horizontal and vertical parts, and 8-connected horizontal paths at
least as long as the octile distance), from a set of start nodes with entry costs
to a set of goal nodes with exit costs (the exact segments from the start point
and to the goal point), with an optional extra cost per node (the diagnosis uses
it to price crossing a threat instead of forbidding it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner_core.model.jit import kernel
from planner_core.search.guide.validity import Margins, World, segment_ok

#: Most layers of the lattice; the layer spacing grows to keep within it.
MAX_LAYERS = 96
#: Preferred layer spacing, m.
TARGET_DZ_M = 30.0
#: Most layers one move may climb or descend.
MAX_CLIMB = 2
#: Cells per side of the blocks the heuristic's distance field is computed on.
FIELD_COARSEN = 2
#: Fraction of the pitch limit a lattice edge may use.
EDGE_PITCH_FRACTION = 0.9


@dataclass(frozen=True)
class Lattice:
    """Geometry of the lattice: cell centres ``x0 + i*h``, ``y0 + j*h``, layers ``z``.

    ``climb`` is the most layers a move may change: ``(axis move, diagonal move)``;
    ``half_dz`` the altitude half-range of a node's box (``max(climb) * dz / 2``).
    """

    x0: float
    y0: float
    h: float
    nx: int
    ny: int
    z: np.ndarray  # (L,)
    dz: float
    climb: tuple[int, int]

    @property
    def layers(self) -> int:
        return int(self.z.size)

    @property
    def half_dz(self) -> float:
        return 0.5 * max(self.climb) * self.dz

    @property
    def size(self) -> int:
        return self.nx * self.ny * self.layers

    def centre(self, node: np.ndarray) -> np.ndarray:
        """Points (m, 3) of node indices ``node`` (m,) (``(j*nx + i)*L + k``)."""
        node = np.asarray(node, dtype=np.int64)
        k = node % self.layers
        cell = node // self.layers
        i = cell % self.nx
        j = cell // self.nx
        return np.column_stack([self.x0 + i * self.h, self.y0 + j * self.h, self.z[k]])

    def index(self, i: np.ndarray, j: np.ndarray, k: np.ndarray) -> np.ndarray:
        return (np.asarray(j) * self.nx + np.asarray(i)) * self.layers + np.asarray(k)

    @classmethod
    def build(
        cls,
        bounds: tuple[float, float, float, float],
        band: tuple[float, float],
        max_pitch: float,
        h: float,
    ) -> Lattice:
        """A lattice of cells of side about ``h`` inside ``bounds``, layers over ``band``.

        The cells fill the map (``floor(width / h)`` of them, centred); the layer
        spacing is the smaller of :data:`TARGET_DZ_M` (or what keeps the layers within
        :data:`MAX_LAYERS`) and the climb an axis move may make at 90 % of the pitch
        limit, so that at least one layer per move can always be climbed.
        """
        xmin, ymin, xmax, ymax = bounds
        nx = max(math.floor((xmax - xmin) / h), 1)
        ny = max(math.floor((ymax - ymin) / h), 1)
        x0 = xmin + 0.5 * ((xmax - xmin) - (nx - 1) * h)
        y0 = ymin + 0.5 * ((ymax - ymin) - (ny - 1) * h)
        lo, hi = band
        rise = EDGE_PITCH_FRACTION * h * math.tan(max_pitch)  # per axis move
        span = max(hi - lo, 0.0)
        dz = min(max(TARGET_DZ_M, span / (MAX_LAYERS - 1)), rise)
        n_layers = math.floor(span / dz) + 1 if span > 0 else 1
        z = lo + dz * np.arange(n_layers)
        climb_axis = min(MAX_CLIMB, math.floor(rise / dz + 1e-9))
        climb_diag = min(MAX_CLIMB, math.floor(math.sqrt(2.0) * rise / dz + 1e-9))
        return cls(x0, y0, h, nx, ny, z, dz, (climb_axis, climb_diag))


# ----------------------------------------------------------------------------- search

#: Node flags of the search.
_SEEN = np.uint8(1)
_CLOSED = np.uint8(2)
_VERIFIED = np.uint8(4)
_UNVERIFY = np.uint8(0xFF ^ 4)


def _heap_push(keys: np.ndarray, vals: np.ndarray, n: int, key: float, val: int) -> int:
    i = n
    keys[i] = key
    vals[i] = val
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= keys[i]:
            break
        keys[p], keys[i] = keys[i], keys[p]
        vals[p], vals[i] = vals[i], vals[p]
        i = p
    return n + 1


def _heap_pop(keys: np.ndarray, vals: np.ndarray, n: int) -> int:
    n -= 1
    keys[0] = keys[n]
    vals[0] = vals[n]
    i = 0
    while True:
        a = 2 * i + 1
        if a >= n:
            break
        b = a + 1
        c = b if b < n and keys[b] < keys[a] else a
        if keys[i] <= keys[c]:
            break
        keys[c], keys[i] = keys[i], keys[c]
        vals[c], vals[i] = vals[i], vals[c]
        i = c
    return n


def _neighbours(
    node: int,
    dims: np.ndarray,
    n_layers: int,
    h: float,
    z: np.ndarray,
    out: np.ndarray,
    lengths: np.ndarray,
) -> int:
    """The lattice moves from ``node``: their nodes in ``out``, lengths in ``lengths``; count.

    ``dims`` is ``[nx, ny, climb_axis, climb_diag]``: 8 horizontal neighbours, each up
    or down by at most the climb of its kind of move (see :class:`Lattice`).
    """
    nx = dims[0]
    ny = dims[1]
    k = node % n_layers
    cell = node // n_layers
    i = cell % nx
    j = cell // nx
    count = 0
    for di in range(-1, 2):
        ii = i + di
        if ii < 0 or ii >= nx:
            continue
        for dj in range(-1, 2):
            jj = j + dj
            if (di == 0 and dj == 0) or jj < 0 or jj >= ny:
                continue
            diag = di != 0 and dj != 0
            m = dims[3] if diag else dims[2]
            hd = h * math.sqrt(2.0) if diag else h
            base = (jj * nx + ii) * n_layers
            for dk in range(-m, m + 1):
                kk = k + dk
                if kk < 0 or kk >= n_layers:
                    continue
                vz = z[kk] - z[k]
                out[count] = base + kk
                lengths[count] = math.sqrt(hd * hd + vz * vz)
                count += 1
    return count


def _search_py(
    free: np.ndarray,
    extra: np.ndarray,
    geo: np.ndarray,
    dims: np.ndarray,
    z: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    start_nodes: np.ndarray,
    start_costs: np.ndarray,
    goal_nodes: np.ndarray,
    goal_costs: np.ndarray,
    weight: float,
    any_angle: bool,
    field: np.ndarray,
    max_expansions: int,
    heights: np.ndarray,
    params: np.ndarray,
    spheres: np.ndarray,
    cylinders: np.ndarray,
    zones: np.ndarray,
    m_mid: np.ndarray,
    m_first: np.ndarray,
    m_last: np.ndarray,
    flags: np.ndarray,
    g: np.ndarray,
    parent: np.ndarray,
) -> tuple[int, float, int]:
    """(Lazy Theta*) A* over the lattice: ``(last, cost, expansions)``; ``last`` -2: no path.

    ``free`` (N,) bool; ``extra`` (N,) cost of entering a node, or empty (none);
    ``geo`` ``[x0, y0, h]``, ``dims`` ``[nx, ny, climb_axis, climb_diag]``;
    ``goal_nodes`` sorted, with ``goal_costs`` the lengths of their segments to the
    goal. ``flags`` (N,) uint8 zeros, ``g`` (N,) and ``parent`` (N,) int64 scratch
    (only entries of seen nodes are read, so they need no initialisation): on return
    ``parent`` links each node of the path to its predecessor, -1 being the start
    point, and ``last`` is the node the goal is reached from (-1: the start itself).

    With ``any_angle`` a node's parent may be any earlier node (Lazy Theta*): a
    neighbour is first given its expander's parent, and the segment between them is
    checked exactly (:func:`planner_core.search.guide.validity.segment_ok`) when the
    neighbour is expanded; if it fails, the neighbour falls back to its best closed
    lattice neighbour. The heuristic is then the 3-D distance (consistent for
    straight segments); without it, ``sqrt(octile^2 + dz^2)``. A non-empty ``field``
    (nx * ny,) replaces the horizontal part by a distance to the goal per cell
    (:func:`distance_field`); cells at infinity are never entered. The search gives
    up (no path) after ``max_expansions`` expansions.
    """
    x0 = geo[0]
    y0 = geo[1]
    h = geo[2]
    nx = dims[0]
    ny = dims[1]
    climb_axis = dims[2]
    climb_diag = dims[3]
    n_layers = z.shape[0]
    n = nx * ny * n_layers
    has_extra = extra.shape[0] > 0
    has_field = field.shape[0] > 0
    cap = 1 << 16
    keys = np.empty(cap)
    vals = np.empty(cap, dtype=np.int64)
    size = 0
    sq2 = math.sqrt(2.0)
    m_both = np.minimum(m_first, m_last)
    nbs = np.empty(8 * (2 * max(climb_axis, climb_diag) + 1), dtype=np.int64)
    lens = np.empty(nbs.shape[0])

    def px(node: int) -> float:
        if node < 0:
            return start[0]
        return x0 + ((node // n_layers) % nx) * h

    def py(node: int) -> float:
        if node < 0:
            return start[1]
        return y0 + ((node // n_layers) // nx) * h

    def pz(node: int) -> float:
        if node < 0:
            return start[2]
        return z[node % n_layers]

    def gof(node: int) -> float:
        return 0.0 if node < 0 else g[node]

    def heur(node: int) -> float:
        vz = pz(node) - goal[2]
        if has_field:
            d = field[node // n_layers]
            return math.sqrt(d * d + vz * vz)
        ax = abs(px(node) - goal[0])
        ay = abs(py(node) - goal[1])
        if any_angle:
            return math.sqrt(ax * ax + ay * ay + vz * vz)
        octile = max(ax, ay) + (sq2 - 1.0) * min(ax, ay)
        return math.sqrt(octile * octile + vz * vz)

    def dist(a: int, b: int) -> float:
        ddx = px(a) - px(b)
        ddy = py(a) - py(b)
        ddz = pz(a) - pz(b)
        return math.sqrt(ddx * ddx + ddy * ddy + ddz * ddz)

    def sight(a: int, b: int) -> bool:
        m = m_first if a < 0 else m_mid
        return segment_ok(
            px(a), py(a), pz(a), px(b), py(b), pz(b), heights, params, spheres, cylinders, zones, m
        )

    def sight_goal(a: int) -> bool:
        m = m_both if a < 0 else m_last
        return segment_ok(
            px(a),
            py(a),
            pz(a),
            goal[0],
            goal[1],
            goal[2],
            heights,
            params,
            spheres,
            cylinders,
            zones,
            m,
        )

    for s in range(start_nodes.shape[0]):
        node = start_nodes[s]
        c = start_costs[s] + (extra[node] if has_extra else 0.0)
        if (flags[node] & _SEEN) == 0 or c < g[node]:
            g[node] = c
            parent[node] = -1
            flags[node] |= _SEEN | _VERIFIED
            if size >= cap:
                cap *= 2
                keys = np.concatenate((keys, np.empty(cap - keys.shape[0])))
                vals = np.concatenate((vals, np.empty(cap - vals.shape[0], dtype=np.int64)))
            size = _heap_push(keys, vals, size, c + weight * heur(node), node)
    best = np.inf
    best_last = -2
    expansions = 0
    while size > 0:
        key = keys[0]
        node = vals[0]
        size = _heap_pop(keys, vals, size)
        if node == n or key >= best:
            break
        if flags[node] & _CLOSED:
            continue
        if any_angle and (flags[node] & _VERIFIED) == 0 and not sight(parent[node], node):
            # Lazy Theta*: fall back to the best closed lattice neighbour
            bg = np.inf
            bp = -2
            for q in range(_neighbours(node, dims, n_layers, h, z, nbs, lens)):
                nb = nbs[q]
                if (flags[nb] & _CLOSED) != 0 and free[nb] and g[nb] + lens[q] < bg:
                    bg = g[nb] + lens[q]
                    bp = nb
            g[node] = bg + (extra[node] if has_extra else 0.0)
            parent[node] = bp
        flags[node] |= _CLOSED | _VERIFIED
        expansions += 1
        if expansions > max_expansions:
            return -2, np.inf, expansions
        gn = g[node]
        q = np.searchsorted(goal_nodes, node)
        if q < goal_nodes.shape[0] and goal_nodes[q] == node:
            total = gn + goal_costs[q]
            last = node
            if any_angle:
                p = parent[node]
                alt = gof(p) + math.sqrt(
                    (px(p) - goal[0]) ** 2 + (py(p) - goal[1]) ** 2 + (pz(p) - goal[2]) ** 2
                )
                if alt < total and sight_goal(p):
                    total = alt
                    last = p
            if total < best:
                best = total
                best_last = last
                if size >= cap:
                    cap *= 2
                    keys = np.concatenate((keys, np.empty(cap - keys.shape[0])))
                    vals = np.concatenate((vals, np.empty(cap - vals.shape[0], dtype=np.int64)))
                size = _heap_push(keys, vals, size, total, n)
        p = parent[node]
        gp = gof(p)
        for q in range(_neighbours(node, dims, n_layers, h, z, nbs, lens)):
            nb = nbs[q]
            if not free[nb] or (flags[nb] & _CLOSED) != 0:
                continue
            if has_field and field[nb // n_layers] == np.inf:
                continue
            add = extra[nb] if has_extra else 0.0
            if any_angle:
                c = gp + dist(p, nb) + add
                via = p
            else:
                c = gn + lens[q] + add
                via = node
            if (flags[nb] & _SEEN) == 0 or c < g[nb]:
                g[nb] = c
                parent[nb] = via
                if any_angle:
                    flags[nb] = (flags[nb] | _SEEN) & _UNVERIFY
                else:
                    flags[nb] |= _SEEN | _VERIFIED
                if size >= cap:
                    cap *= 2
                    keys = np.concatenate((keys, np.empty(cap - keys.shape[0])))
                    vals = np.concatenate((vals, np.empty(cap - vals.shape[0], dtype=np.int64)))
                size = _heap_push(keys, vals, size, c + weight * heur(nb), nb)
    return best_last, best, expansions


_heap_push = kernel(_heap_push)
_heap_pop = kernel(_heap_pop)
_neighbours = kernel(_neighbours)
search_kernel = kernel(_search_py)


def _field_py(
    open2d: np.ndarray,
    nx: int,
    ny: int,
    h: float,
    seeds: np.ndarray,
    seed_costs: np.ndarray,
    out: np.ndarray,
) -> None:
    """Any-angle distance over the open cells from ``seeds`` (Lazy Theta* in 2-D), ``out``.

    Each cell's distance runs along straight lines between cell centres that stay in
    open cells (sampled every third of a cell): close to the true shortest distance
    through the open cells, without the up to 8 % of 8-connected steps.
    """
    n = nx * ny
    for c in range(n):
        out[c] = np.inf
    parent = np.empty(n, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    cap = 1 << 14
    keys = np.empty(cap)
    vals = np.empty(cap, dtype=np.int64)
    size = 0
    sq2 = math.sqrt(2.0)

    def sight(a: int, b: int) -> bool:
        ai = a % nx
        aj = a // nx
        bi = b % nx
        bj = b // nx
        di = bi - ai
        dj = bj - aj
        m = int(math.ceil(3.0 * max(abs(di), abs(dj))))  # noqa: RUF046 (numba: an int)
        for q in range(1, m):
            t = q / m
            ii = int(math.floor(ai + t * di + 0.5))  # noqa: RUF046
            jj = int(math.floor(aj + t * dj + 0.5))  # noqa: RUF046
            if not open2d[jj * nx + ii]:
                return False
        return True

    def dist(a: int, b: int) -> float:
        return h * math.hypot((a % nx) - (b % nx), (a // nx) - (b // nx))

    for s in range(seeds.shape[0]):
        c = seeds[s]
        if seed_costs[s] < out[c]:
            out[c] = seed_costs[s]
            parent[c] = c
            if size >= cap:
                cap *= 2
                keys = np.concatenate((keys, np.empty(cap - keys.shape[0])))
                vals = np.concatenate((vals, np.empty(cap - vals.shape[0], dtype=np.int64)))
            size = _heap_push(keys, vals, size, seed_costs[s], c)
    while size > 0:
        d = keys[0]
        c = vals[0]
        size = _heap_pop(keys, vals, size)
        if done[c] or d > out[c]:
            continue
        i = c % nx
        j = c // nx
        p = parent[c]
        if p != c and not sight(p, c):  # lazy: fall back to the best done neighbour
            best = np.inf
            bp = c
            for di in range(-1, 2):
                for dj in range(-1, 2):
                    ii = i + di
                    jj = j + dj
                    if (di == 0 and dj == 0) or ii < 0 or ii >= nx or jj < 0 or jj >= ny:
                        continue
                    nb = jj * nx + ii
                    if done[nb]:
                        v = out[nb] + (h * sq2 if di != 0 and dj != 0 else h)
                        if v < best:
                            best = v
                            bp = nb
            out[c] = best
            parent[c] = bp
            p = bp
        done[c] = True
        for di in range(-1, 2):
            ii = i + di
            if ii < 0 or ii >= nx:
                continue
            for dj in range(-1, 2):
                jj = j + dj
                if (di == 0 and dj == 0) or jj < 0 or jj >= ny:
                    continue
                nb = jj * nx + ii
                if not open2d[nb] or done[nb]:
                    continue
                nd = out[p] + dist(p, nb)
                if nd < out[nb]:
                    out[nb] = nd
                    parent[nb] = p
                    if size >= cap:
                        cap *= 2
                        keys = np.concatenate((keys, np.empty(cap - keys.shape[0])))
                        vals = np.concatenate((vals, np.empty(cap - vals.shape[0], dtype=np.int64)))
                    size = _heap_push(keys, vals, size, nd, nb)


field_kernel = kernel(_field_py)


def distance_field(
    lat: Lattice,
    free: np.ndarray,
    goal_links: tuple[np.ndarray, np.ndarray],
    goal: np.ndarray,
    coarsen: int = FIELD_COARSEN,
) -> np.ndarray:
    """Per cell (nx * ny,), the any-angle distance to the goal over cells with a free node.

    A relaxation of the lattice (any layer, no pitch): a cell it cannot connect to the
    goal has no lattice path to the goal either; elsewhere it is the search's heuristic
    (the maze's shape, which the straight-line distance does not know). It is computed
    on blocks of ``coarsen`` x ``coarsen`` cells (a block is open when one of its cells
    is), which keeps every gap open and costs ``coarsen**3`` times less.
    """
    open2d = free.any(axis=2)  # (ny, nx)
    c = max(int(coarsen), 1)
    cy, cx = -(-lat.ny // c), -(-lat.nx // c)
    pad = np.zeros((cy * c, cx * c), dtype=bool)
    pad[: lat.ny, : lat.nx] = open2d
    blocks = np.ascontiguousarray(pad.reshape(cy, c, cx, c).any(axis=(1, 3)).reshape(-1))
    cell = goal_links[0] // lat.layers
    bi, bj = (cell % lat.nx) // c, (cell // lat.nx) // c
    # block centres, in the frame
    bx = lat.x0 + (bi * c + 0.5 * (c - 1)) * lat.h
    by = lat.y0 + (bj * c + 0.5 * (c - 1)) * lat.h
    out = np.empty(cx * cy)
    field_kernel(
        blocks,
        cx,
        cy,
        lat.h * c,
        np.ascontiguousarray(bj * cx + bi, dtype=np.int64),
        np.hypot(bx - goal[0], by - goal[1]),
        out,
    )
    # bilinear between block centres where the four are finite, else the own block's
    grid = out.reshape(cy, cx)
    fi = (np.arange(lat.nx) - 0.5 * (c - 1)) / c
    fj = (np.arange(lat.ny) - 0.5 * (c - 1)) / c
    i0 = np.clip(np.floor(fi).astype(int), 0, max(cx - 2, 0))
    j0 = np.clip(np.floor(fj).astype(int), 0, max(cy - 2, 0))
    u = np.clip(fi - i0, 0.0, 1.0)[None, :]
    v = np.clip(fj - j0, 0.0, 1.0)[:, None]
    i1 = np.minimum(i0 + 1, cx - 1)
    j1 = np.minimum(j0 + 1, cy - 1)
    with np.errstate(invalid="ignore"):
        f = (
            grid[np.ix_(j0, i0)] * (1 - u) * (1 - v)
            + grid[np.ix_(j0, i1)] * u * (1 - v)
            + grid[np.ix_(j1, i0)] * (1 - u) * v
            + grid[np.ix_(j1, i1)] * u * v
        )
    own = grid[np.ix_(np.arange(lat.ny) // c, np.arange(lat.nx) // c)]
    f = np.where(np.isfinite(f) & np.isfinite(own), f, own)
    return np.ascontiguousarray(f.reshape(-1))


@dataclass(frozen=True)
class LatticePath:
    """The nodes of a lattice path (start side first, the start and goal points not
    included) and its cost (with the end segments)."""

    nodes: np.ndarray  # (m,) int64
    cost: float
    expansions: int


def search(
    lat: Lattice,
    free: np.ndarray,
    world: World,
    ends: tuple[np.ndarray, np.ndarray],
    start_links: tuple[np.ndarray, np.ndarray],
    goal_links: tuple[np.ndarray, np.ndarray],
    margins: tuple[Margins, Margins, Margins],
    *,
    extra: np.ndarray | None = None,
    weight: float = 1.0,
    any_angle: bool = True,
    field: np.ndarray | None = None,
    max_expansions: int = 1 << 62,
) -> LatticePath | None:
    """The cheapest path from the start point to the goal point over the lattice, or None.

    ``start_links`` / ``goal_links``: the free nodes joined to the start / goal by a
    valid segment and the segments' lengths. ``margins``: of the segment test in the
    middle, from the start and to the goal. ``weight`` > 1 inflates the heuristic
    (weighted A*: a path at most ``weight`` times the cheapest, after far fewer
    expansions; whether one is found does not depend on it).
    """
    n = lat.size
    order = np.argsort(goal_links[0], kind="stable")
    g_nodes = np.ascontiguousarray(goal_links[0][order], dtype=np.int64)
    g_costs = np.ascontiguousarray(goal_links[1][order], dtype=np.float64)
    uniq = np.ones(g_nodes.size, dtype=bool)
    uniq[1:] = g_nodes[1:] != g_nodes[:-1]
    g_nodes, g_costs = g_nodes[uniq], g_costs[uniq]
    flags = np.zeros(n, dtype=np.uint8)
    g = np.empty(n)
    parent = np.empty(n, dtype=np.int64)
    mid, first, last = margins
    last_node, cost, expansions = search_kernel(
        np.ascontiguousarray(free.reshape(-1)),
        np.zeros(0) if extra is None else np.ascontiguousarray(extra, dtype=np.float64),
        np.array([lat.x0, lat.y0, lat.h]),
        np.array([lat.nx, lat.ny, lat.climb[0], lat.climb[1]], dtype=np.int64),
        np.ascontiguousarray(lat.z, dtype=np.float64),
        np.ascontiguousarray(ends[0], dtype=np.float64),
        np.ascontiguousarray(ends[1], dtype=np.float64),
        np.ascontiguousarray(start_links[0], dtype=np.int64),
        np.ascontiguousarray(start_links[1], dtype=np.float64),
        g_nodes,
        g_costs,
        weight,
        any_angle,
        np.zeros(0) if field is None else np.ascontiguousarray(field, dtype=np.float64),
        max_expansions,
        world.heights,
        world.params,
        world.spheres,
        world.cylinders,
        world.zones,
        world.margins(mid),
        world.margins(first),
        world.margins(last),
        flags,
        g,
        parent,
    )
    if last_node == -2:
        return None
    nodes: list[int] = []
    node = int(last_node)
    while node >= 0:
        nodes.append(node)
        node = int(parent[node])
    return LatticePath(np.array(nodes[::-1], dtype=np.int64), float(cost), int(expansions))
