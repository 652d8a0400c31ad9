"""The route objective (paper eq. 8), vectorized over a population, and the feasibility report.

``Q = mu1*loss_hc + mu2*loss_gd + gamma*constraint`` where

- ``loss_hc = 2*sum(S_i)``: the range cost (eq. 4), ``S_i`` the 3D length of segment i;
- ``loss_gd = 2*sum(H_i)``: the height cost (eq. 5), ``H_i`` the mean height above
  ground of segment i (sampled at the DEM's resolution);
- ``constraint``: the penalty of the violated hard constraints (eq. 8). In the
  paper's ``"count"`` mode (the default) it is the number of violated
  constraints; in ``"graded"`` mode each violated constraint adds 1 plus its mean
  violation relative to its own limit, squashed into [0, 1) by ``v/(1+v)``, so
  the search can tell a route that clips a threat from one that crosses it while
  violating fewer constraints always wins; in ``"violation"`` mode it is the
  total normalised violation below.

The *violation measure* (:class:`ViolationAmounts`): per constraint, how far a
route violates it in physical units, divided by a fixed scale and summed to a
total (0 exactly when no constraint is violated). It is what
:meth:`RouteProblem.constrained` gives the feasibility ranking (Deb's rules,
:mod:`planner_core.search.optimizers.ranking`) and the ``"violation"`` penalty:

======================  ===========================================  =====================
constraint              amount (unit)                                 scale
======================  ===========================================  =====================
``threat:<name>``       length of route inside the threat (m)         the threat's radius
                        (a line-of-sight radar: the length seen,
                        :mod:`planner_core.problem.sight`); a zone's
                        scale: the radius of a disc of its area
``terrain``             per segment, ``min_agl`` minus its lowest     ``max(min_agl, 10 m)``
                        height above ground, summed (m)
``agl_band``            per segment, its highest height above         ``max(min_agl, 10 m)``
                        ground minus ``max_agl``, summed (m)
``ceiling``             per interior waypoint, its altitude minus     ``max(min_agl, 10 m)``
                        ``max_altitude``, summed (m)
``range``               ``2*length - max_range`` (m)                  ``max_range``
``pitch``               per segment, pitch minus ``max_pitch``,       ``max_pitch`` (deg)
                        summed (deg)
``turn``                per interior waypoint, turn minus             ``max(max_turn, 1 deg)``
                        ``max_turn``, summed (deg)
======================  ===========================================  =====================

With ``threat_depth=True`` (``planner.constraints.threat_measure =
"chord_depth"``) each threat's amount also adds the segments' summed intrusion
depths (``radius`` minus the segment's distance from the centre, m): the
length inside does not change when a route through the centre moves a little
sideways (``2*sqrt(r**2 - d**2)`` is flat at ``d = 0``), the depth falls
linearly, so a swarm that starts through a threat learns which way is out.

A route straight through a sphere's centre thus adds 2; a segment 5 m too low
with ``min_agl`` 50 m adds 0.1; a segment 3 degrees too steep with
``max_pitch`` 30 degrees adds 0.1.

The hard constraints, one entry each in the feasibility report: each threat
(sphere or no-fly cylinder, exact segment geometry), terrain clearance
(``min_agl_m``), the terrain-following band (``max_agl_m``, when given), the
ceiling (``max_altitude_m``, when given), the range (eq. 3, ``2*length <= max_range``),
the pitch of every segment (``atan2(|dz|, horizontal length)``) and the turn at
every interior waypoint (``arccos(u.v / (|u||v|))`` of consecutive horizontal
directions), using the physically correct forms of eqs. 6-7.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from planner_core.errors import InputError
from planner_core.model.mission import Uav, Weights
from planner_core.model.terrain import Terrain
from planner_core.model.threats import Cylinder, Sphere, ThreatSet
from planner_core.model.zones import ground_arrays, pack, zone_chords_kernel
from planner_core.problem.encoding import Encoding
from planner_core.problem.kernels import (
    geometry_terms_kernel,
    terrain_terms_kernel,
    terrain_terms_numpy,
    threat_chords_kernel,
    threat_depths_kernel,
)

if TYPE_CHECKING:
    from planner_core.problem.sight import Exposure, Sight


@dataclass(frozen=True)
class UavLimits:
    """A UAV's hard limits in SI units (angles in radians)."""

    min_agl: float
    max_pitch: float
    max_turn: float
    max_range: float
    max_altitude: float | None = None
    max_agl: float | None = None

    def __post_init__(self) -> None:
        for name in ("min_agl", "max_pitch", "max_turn", "max_range"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise InputError(name, f"must be finite and non-negative, got {value}")
        if not 0 < self.max_pitch < np.pi / 2:
            raise InputError("max_pitch", "must lie in (0, 90) degrees")

    @classmethod
    def from_uav(cls, uav: Uav) -> UavLimits:
        return cls(
            min_agl=uav.min_agl_m,
            max_pitch=np.deg2rad(uav.max_pitch_deg),
            max_turn=np.deg2rad(uav.max_turn_deg),
            max_range=uav.max_range_m,
            max_altitude=uav.max_altitude_m,
            max_agl=uav.max_agl_m,
        )


@dataclass(frozen=True)
class Evaluation:
    """Everything the objective computes for a population (all arrays shape (pop,))."""

    cost: np.ndarray
    length: np.ndarray
    height_cost: np.ndarray
    violations: np.ndarray  # count of violated constraints
    penalty: np.ndarray  # the constraint term actually used (count, graded or violation)
    unpenalized: np.ndarray  # mu1*loss_hc + mu2*loss_gd: the cost without the penalty
    amounts: ViolationAmounts | None = None  # the violation measure, when computed

    @property
    def violation(self) -> np.ndarray:
        """The total normalised violation, (pop,) (:class:`ViolationAmounts`)."""
        if self.amounts is None:
            raise ValueError("evaluate(X, violation=True) computes the violation measure")
        return self.amounts.total


class _Terms(NamedTuple):
    """The per-route terms of a population (each (pop,); ``w``: waypoints (pop, D+2, 3))."""

    w: np.ndarray
    length: np.ndarray
    pitch_excess: np.ndarray
    turn_excess: np.ndarray
    ceiling_excess: np.ndarray
    mean_agl: np.ndarray
    deficit: np.ndarray
    band_excess: np.ndarray
    range_excess: np.ndarray


@dataclass(frozen=True)
class ViolationAmounts:
    """The violation measure of a population: per constraint, amount and scale.

    Attributes
    ----------
    names : tuple of str, length C
        Constraint names, as in the feasibility report (``threat:<name>``,
        ``terrain``, ``agl_band``, ``ceiling``, ``range``, ``pitch``, ``turn``).
    units : tuple of str, length C
        ``"m"`` or ``"deg"``.
    amounts : numpy.ndarray, shape (pop, C)
        How far each route violates each constraint (0: holds), in ``units``.
    scales : numpy.ndarray, shape (C,)
        What one unit of normalised violation is, in ``units``.
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    amounts: np.ndarray
    scales: np.ndarray

    @property
    def total(self) -> np.ndarray:
        """``sum(amount / scale)`` over the constraints, shape (pop,)."""
        return (self.amounts / self.scales).sum(axis=1)

    def of(self, name: str) -> np.ndarray:
        """The amounts of constraint ``name``, shape (pop,)."""
        return self.amounts[:, self.names.index(name)]


@dataclass(frozen=True)
class ConstraintCheck:
    """One hard constraint of one route: whether it holds and by what margin.

    ``margin`` is in ``unit``; positive means satisfied with that much to spare,
    negative means violated by that much.
    """

    name: str
    holds: bool
    margin: float
    unit: str
    detail: str = ""


@dataclass(frozen=True)
class FeasibilityReport:
    """Whether a route satisfies every hard constraint, and its key figures."""

    feasible: bool
    length_m: float
    horizontal_length_m: float
    min_agl_m: float
    max_agl_m: float
    max_altitude_m: float
    max_pitch_deg: float
    max_turn_deg: float
    checks: tuple[ConstraintCheck, ...]
    #: per line-of-sight radar: seen or not, the length exposed (planner_core.problem.sight)
    exposure: tuple[Exposure, ...] = ()

    @property
    def violated(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.checks if not c.holds)

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["checks"] = [asdict(c) for c in self.checks]
        out["violated"] = list(self.violated)
        return out


#: Threat clearances in the report are computed to this accuracy (the cylinder's
#: is a 1-D convex minimisation); a route touching a threat within it holds.
CLEARANCE_TOLERANCE_M = 1e-6


def ground_lipschitz(terrain: Terrain) -> float:
    """The steepest slope (m/m) of the bilinear ground: a bound on its gradient.

    Inside a cell the x-derivative is between the cell's south and north edge
    slopes, and the y-derivative between its west and east edge slopes.
    """
    h = terrain.heights
    sx = np.nanmax(np.abs(np.diff(h, axis=1))) / terrain.dx if h.shape[1] > 1 else 0.0
    sy = np.nanmax(np.abs(np.diff(h, axis=0))) / terrain.dy if h.shape[0] > 1 else 0.0
    return float(np.hypot(sx, sy))


def _saturate(x: np.ndarray) -> np.ndarray:
    """``x / (1 + x)``: grows with the violation but stays below 1.

    Each violated constraint thus adds between 1 and 2 to the graded penalty, so
    violating fewer constraints always wins, and among equal counts, violating
    them less.
    """
    return x / (1.0 + x)


def _segment_geometry(w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per segment: deltas (..., M, 3), horizontal length (..., M), 3D length (..., M)."""
    d = w[..., 1:, :] - w[..., :-1, :]
    h2 = d[..., 0] ** 2 + d[..., 1] ** 2
    return d, np.sqrt(h2), np.sqrt(h2 + d[..., 2] ** 2)


def _turn_angles(d: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Turn at each interior vertex between horizontal directions: (..., M-1) radians."""
    u, v = d[..., :-1, :2], d[..., 1:, :2]
    denom = h[..., :-1] * h[..., 1:]
    dot = (u * v).sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.where(denom > 0, dot / np.where(denom > 0, denom, 1.0), 1.0)
    return np.arccos(np.clip(cos, -1.0, 1.0))


class RouteProblem:
    """The objective of one UAV's route: callable on a population ``(pop, 2*D) -> (pop,)``.

    Parameters
    ----------
    encoding : the decision-vector layout and bounds (the paper's axis or a guide's).
    terrain : the DEM; clearance is sampled along each segment at its resolution.
    threats : the packed threats.
    limits : the UAV's hard limits.
    weights : mu1, mu2, gamma and the penalty mode.
    sight : the line-of-sight radars (:mod:`planner_core.problem.sight`), if any: each
        one more constraint ``threat:<name>``, its depth the height above the planning
        surface and its amount the length exposed (scale: the radar's range).
    """

    def __init__(
        self,
        encoding: Encoding,
        terrain: Terrain,
        threats: ThreatSet,
        limits: UavLimits,
        weights: Weights | None = None,
        sight: Sight | None = None,
    ) -> None:
        self.encoding = encoding
        self.sight = sight if sight is not None and len(sight) else None
        self.terrain = terrain
        self.threats = threats
        self.limits = limits
        self.weights = weights or Weights()
        self.spacing = float(terrain.resolution)
        self._graded = self.weights.penalty_mode == "graded"
        self._violation_penalty = self.weights.penalty_mode == "violation"
        spheres = [t for t in threats.threats if isinstance(t, Sphere)]
        cylinders = [t for t in threats.threats if isinstance(t, Cylinder)]
        self._spheres = np.array([[*t.center, t.radius] for t in spheres]).reshape(-1, 4)
        self._cylinders = np.array([[*t.center, t.radius, t.height] for t in cylinders]).reshape(
            -1, 4
        )
        # radii in the kernel's column order: spheres first, then cylinders
        zones = threats.zones
        self._zones = pack(zones)
        self._zone_ground = ground_arrays(terrain)
        # scales in the kernel's column order: spheres, cylinders, then zones (the radius
        # of a disc of the zone's area)
        self._radii = np.array(
            [t.radius for t in (*spheres, *cylinders)] + [z.scale for z in zones], dtype=float
        )
        self._n_round = len(spheres) + len(cylinders)
        self._kernel_names = tuple(f"threat:{t.name}" for t in (*spheres, *cylinders, *zones))
        self._agl_scale = max(limits.min_agl, 10.0)
        # Samples per segment are capped at three station spacings' worth: a segment
        # longer than that belongs to a wild zigzag of the first iterations, and the
        # feasibility report re-checks the final route at a quarter of the spacing.
        station_gap = encoding.axis_length / (encoding.n_waypoints + 1)
        self.max_samples = max(8, int(np.ceil(3.0 * station_gap / self.spacing)))
        self._heights = np.ascontiguousarray(terrain.heights, dtype=np.float64)
        self._lipschitz = ground_lipschitz(terrain)
        self.evaluations = 0
        self._layout = self._violation_layout()

    @property
    def lower(self) -> np.ndarray:
        return self.encoding.lower

    @property
    def upper(self) -> np.ndarray:
        return self.encoding.upper

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self.evaluate(X).cost

    # -- the hot path --------------------------------------------------------------------

    def _terrain_terms(self, w: np.ndarray) -> np.ndarray:
        """Per route (pop, 3): sum of segment mean AGL, clearance deficit, band excess (m).

        Every segment is sampled at the DEM's spacing (start vertex included, at
        most ``max_samples`` samples), compiled (:mod:`planner_core.problem.kernels`).
        """
        lim = self.limits
        max_agl = np.inf if lim.max_agl is None else lim.max_agl
        t = self.terrain
        if terrain_terms_kernel is None:  # the numpy version (tests compare the two)
            return terrain_terms_numpy(
                w,
                t.sample,
                self._heights,
                (t.x0, t.y0, t.dx, t.dy),
                self.spacing,
                self.max_samples,
                lim.min_agl,
                max_agl,
                self._lipschitz,
            )
        out = np.empty((w.shape[0], 3))
        terrain_terms_kernel(
            np.ascontiguousarray(w),
            self._heights,
            t.x0,
            t.y0,
            t.dx,
            t.dy,
            self.spacing,
            self.max_samples,
            lim.min_agl,
            max_agl,
            self._lipschitz,
            out,
        )
        return out

    def _geometry_terms(self, w: np.ndarray) -> np.ndarray:
        """Per route (pop, 4): length, pitch excess, turn excess (rad), ceiling excess (m)."""
        lim = self.limits
        ceiling = np.inf if lim.max_altitude is None else lim.max_altitude
        if geometry_terms_kernel is None:  # the numpy version (tests compare the two)
            d, h, s = _segment_geometry(w)
            pitch = np.arctan2(np.abs(d[..., 2]), h)
            return np.column_stack(
                [
                    s.sum(axis=1),
                    np.maximum(pitch - lim.max_pitch, 0.0).sum(axis=1),
                    np.maximum(_turn_angles(d, h) - lim.max_turn, 0.0).sum(axis=1),
                    np.maximum(w[:, 1:-1, 2] - ceiling, 0.0).sum(axis=1),
                ]
            )
        out = np.empty((w.shape[0], 4))
        geometry_terms_kernel(np.ascontiguousarray(w), lim.max_pitch, lim.max_turn, ceiling, out)
        return out

    def _threat_depths(self, w: np.ndarray) -> np.ndarray:
        """Per route and threat (pop, T): the segments' intrusion depths summed (m)."""
        return self._per_threat(w, threat_depths_kernel)

    def _threat_chords(self, w: np.ndarray) -> np.ndarray:
        """Per route and threat (pop, T): the length of route inside each threat (m)."""
        return self._per_threat(w, threat_chords_kernel)

    def _per_threat(self, w: np.ndarray, kernel: Any) -> np.ndarray:
        """A per-segment threat amount summed per route, (pop, T), spheres first.

        ``kernel(w, spheres, cylinders, out)``: compiled, or its own loop uncompiled
        without numba (:mod:`planner_core.problem.kernels`); the exact
        :class:`ThreatSet` queries are the references the tests check it against.
        Zones come last: their amount is always the length of route inside
        (:func:`planner_core.model.zones.zone_chords_kernel`, compiled).
        """
        w = np.ascontiguousarray(w)
        out = np.empty((w.shape[0], self._n_round))
        kernel(w, self._spheres, self._cylinders, out)
        if not self._zones.size:
            return out
        chords = np.empty((w.shape[0], len(self._radii) - self._n_round))
        zone_chords_kernel(w, self._zones, *self._zone_ground, chords)
        return np.hstack([out, chords])

    def _sight_terms(self, w: np.ndarray) -> np.ndarray:
        """Per route and line-of-sight radar (pop, R, 3): :meth:`Sight.terms`."""
        assert self.sight is not None
        return self.sight.terms(w, self.spacing, self.max_samples)

    def _violation_layout(self) -> tuple[tuple[str, ...], tuple[str, ...], np.ndarray]:
        """Names, units and scales of the violation measure's columns (fixed per problem)."""
        lim = self.limits
        names: list[str] = list(self._kernel_names)
        units: list[str] = ["m"] * len(names)
        scales: list[float] = list(self._radii)
        vertical = ["terrain"]
        if lim.max_agl is not None:
            vertical.append("agl_band")
        if lim.max_altitude is not None:
            vertical.append("ceiling")
        names += vertical
        units += ["m"] * len(vertical)
        scales += [self._agl_scale] * len(vertical)
        names += ["range", "pitch", "turn"]
        units += ["m", "deg", "deg"]
        scales += [lim.max_range, np.degrees(lim.max_pitch), max(np.degrees(lim.max_turn), 1.0)]
        if self.sight is not None:
            names += [f"threat:{n}" for n in self.sight.names]
            units += ["m"] * len(self.sight)
            scales += list(self.sight.radii)
        return tuple(names), tuple(units), np.array(scales, dtype=float)

    def _amounts(self, t: _Terms, threat_depth: bool = False) -> ViolationAmounts:
        """The violation measure (module docstring) from the objective's terms.

        ``threat_depth``: each threat's amount is its chord plus the summed
        intrusion depths of the segments.
        """
        lim = self.limits
        names, units, scales = self._layout
        out = np.empty((t.w.shape[0], len(names)))
        k = len(self._radii)
        if k:
            out[:, :k] = self._threat_chords(t.w)
            if threat_depth:
                out[:, :k] += self._threat_depths(t.w)
        out[:, k] = t.deficit
        if lim.max_agl is not None:
            k += 1
            out[:, k] = t.band_excess
        if lim.max_altitude is not None:
            k += 1
            out[:, k] = t.ceiling_excess
        out[:, k + 1] = t.range_excess
        np.degrees(t.pitch_excess, out=out[:, k + 2])
        np.degrees(t.turn_excess, out=out[:, k + 3])
        if self.sight is not None:
            out[:, k + 4 :] = self._sight_terms(t.w)[:, :, 1]
        return ViolationAmounts(names, units, out, scales)

    def _terms(self, X: np.ndarray) -> _Terms:
        """Waypoints (pop, D+2, 3) and the per-route terms (each (pop,)) of a population."""
        return self._polyline_terms(self.encoding.decode(X))

    def _polyline_terms(self, w: np.ndarray) -> _Terms:
        """The per-route terms (each (pop,)) of waypoints ``w`` (pop, n, 3)."""
        length, pitch_excess, turn_excess, ceiling_excess = self._geometry_terms(w).T
        terms = self._terrain_terms(w)
        range_excess = np.maximum(2.0 * length - self.limits.max_range, 0.0)
        self.evaluations += w.shape[0]
        return _Terms(
            w,
            length,
            pitch_excess,
            turn_excess,
            ceiling_excess,
            terms[:, 0],
            terms[:, 1],
            terms[:, 2],
            range_excess,
        )

    def _unpenalized(self, t: _Terms) -> tuple[np.ndarray, np.ndarray]:
        """``(loss_gd, mu1*loss_hc + mu2*loss_gd)``, each (pop,)."""
        wts = self.weights
        height_cost = 2.0 * t.mean_agl
        return height_cost, wts.range * 2.0 * t.length + wts.height * height_cost

    def constrained(
        self, X: np.ndarray, *, threat_depth: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """For the feasibility ranking: ``(mu1*loss_hc + mu2*loss_gd, total violation)``.

        Both shape (pop,) for ``X`` of shape (pop, 2*D); the same numbers as
        ``evaluate(X, violation=True)`` (its ``unpenalized`` and ``violation``),
        without the penalty this ranking does not use. ``threat_depth``: the
        threats' amounts include their intrusion depths (module docstring); the
        total is 0 exactly when it is 0 without them.
        """
        t = self._terms(np.atleast_2d(np.asarray(X, dtype=float)))
        return self._unpenalized(t)[1], self._amounts(t, threat_depth).total

    def polylines(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`constrained` of waypoints ``w`` (pop, n, 3) instead of decision vectors.

        Every term but the range and the turn is a sum over segments, so the
        two-point polylines of a route's segments add up to the route's cost and,
        turn and range aside, its violation (:mod:`planner_core.problem.altitude_dp`).
        """
        t = self._polyline_terms(np.asarray(w, dtype=float))
        return self._unpenalized(t)[1], self._amounts(t).total

    def evaluate(self, X: np.ndarray, *, violation: bool = False) -> Evaluation:
        """The objective and its parts for a population ``X`` of shape (pop, 2*D).

        ``violation``: also compute the violation measure (always done when the
        penalty mode is ``"violation"``).
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        lim = self.limits
        t = self._terms(X)
        deficit, band_excess, ceiling_excess = t.deficit, t.band_excess, t.ceiling_excess
        pitch_excess, turn_excess, range_excess = t.pitch_excess, t.turn_excess, t.range_excess

        # (amount, scale): amount / scale is the mean violation relative to the limit
        d_free = self.encoding.n_waypoints
        n_samples = max(1.0, self.encoding.axis_length / self.spacing)
        parts = [
            (deficit, self._agl_scale * n_samples),
            (pitch_excess, lim.max_pitch * (d_free + 1)),
            (turn_excess, max(lim.max_turn, 1e-6) * d_free),
            (range_excess, lim.max_range),
        ]
        if lim.max_agl is not None:
            parts.append((band_excess, self._agl_scale * n_samples))
        if lim.max_altitude is not None:
            parts.append((ceiling_excess, 100.0 * d_free))
        violations = np.zeros(X.shape[0])
        graded = np.zeros(X.shape[0])
        for amount, scale in parts:
            violations += amount > 0
            graded += _saturate(amount / scale)
        if len(self.threats):
            depth = self._threat_depths(t.w)  # (pop, T): summed over segments
            violations += (depth > 0).sum(axis=1)
            graded += _saturate(depth / self._radii).sum(axis=1)
        if self.sight is not None:
            exposure = self._sight_terms(t.w)[:, :, 0]  # (pop, R): summed over segments
            violations += (exposure > 0).sum(axis=1)
            graded += _saturate(exposure / self.sight.radii).sum(axis=1)

        penalty = violations + graded if self._graded else violations
        amounts = None
        if violation or self._violation_penalty:
            amounts = self._amounts(t)
            if self._violation_penalty:
                penalty = amounts.total
        height_cost, unpenalized = self._unpenalized(t)
        cost = unpenalized + self.weights.penalty * penalty
        return Evaluation(cost, t.length, height_cost, violations, penalty, unpenalized, amounts)

    # -- the report ----------------------------------------------------------------------

    def report(self, x: np.ndarray, *, oversample: int = 4) -> FeasibilityReport:
        """Check one decision vector (or ``(n, 3)`` waypoints) against every hard constraint.

        Terrain is sampled ``oversample`` times finer than the DEM; threats are exact.
        """
        x = np.asarray(x, dtype=float)
        w = self.encoding.decode(x) if x.ndim == 1 else x
        return feasibility_report(
            w, self.terrain, self.threats, self.limits, oversample, sight=self.sight
        )


def feasibility_report(
    waypoints: np.ndarray,
    terrain: Terrain,
    threats: ThreatSet,
    limits: UavLimits,
    oversample: int = 4,
    *,
    sight: Sight | None = None,
) -> FeasibilityReport:
    """The feasibility report of a route given as ``(n, 3)`` waypoints.

    Height above ground is exact over the bilinear DEM (traced cell by cell, the
    same computation the objective uses near a limit); ``oversample`` sets how
    densely the route is probed for points off the map or over nodata.
    """
    from planner_core.problem.encoding import densify
    from planner_core.problem.kernels import _terrain_exact_py, terrain_exact_kernel

    w = np.asarray(waypoints, dtype=float)
    d, h, s = _segment_geometry(w)
    length = float(s.sum())
    pts = densify(w, terrain.resolution / oversample)
    ground = terrain.elevation(pts[:, 0], pts[:, 1], out_of_map="nan")
    off_map = int(np.isnan(ground).sum())
    exact = np.empty((1, 5))
    kernel = terrain_exact_kernel or _terrain_exact_py
    heights = np.ascontiguousarray(terrain.heights, dtype=np.float64)
    kernel(
        np.ascontiguousarray(w[None]),
        heights,
        terrain.x0,
        terrain.y0,
        terrain.dx,
        terrain.dy,
        limits.min_agl,
        np.inf,
        exact,
    )
    min_agl = float(exact[0, 3]) if off_map == 0 else float("nan")
    max_agl = float(exact[0, 4]) if off_map == 0 else float("nan")
    pitch = np.degrees(np.arctan2(np.abs(d[:, 2]), h))
    turn = np.degrees(_turn_angles(d, h)) if len(h) > 1 else np.zeros(0)
    max_pitch = float(pitch.max())
    max_turn = float(turn.max()) if turn.size else 0.0
    max_alt = float(w[:, 2].max())

    checks: list[ConstraintCheck] = []
    if len(threats):
        clear = threats.clearance(w[:-1], w[1:]).min(axis=0)
        for i, (name, kind) in enumerate(zip(threats.names, threats.kinds, strict=True)):
            c = float(clear[i])
            # the cylinder clearance is a 1-D minimisation accurate to 1e-6 m
            holds = c >= -CLEARANCE_TOLERANCE_M
            checks.append(ConstraintCheck(f"threat:{name}", holds, c, "m", kind))
    exposure = sight.exposures(w) if sight is not None else ()
    for e in exposure:
        verdict = "seen" if e.seen else "unseen"
        detail = f"{e.kind}, line of sight: {verdict}, {e.exposed_m:.0f} m exposed"
        checks.append(ConstraintCheck(f"threat:{e.name}", not e.seen, e.clearance_m, "m", detail))
    terrain_margin = min_agl - limits.min_agl
    checks.append(
        ConstraintCheck(
            "terrain",
            off_map == 0 and terrain_margin >= 0,
            terrain_margin,
            "m",
            f"{off_map} points off the map" if off_map else "min height above ground",
        )
    )
    if limits.max_agl is not None:
        band = limits.max_agl - max_agl
        checks.append(ConstraintCheck("agl_band", band >= 0, band, "m", "max height above ground"))
    if limits.max_altitude is not None:
        ceil = limits.max_altitude - max_alt
        checks.append(ConstraintCheck("ceiling", ceil >= 0, ceil, "m", "max altitude above MSL"))
    rng = limits.max_range - 2.0 * length
    checks.append(ConstraintCheck("range", rng >= 0, rng, "m", "max_range - 2*length"))
    pm = float(np.degrees(limits.max_pitch)) - max_pitch
    checks.append(ConstraintCheck("pitch", pm >= -1e-9, pm, "deg", "steepest segment"))
    tm = float(np.degrees(limits.max_turn)) - max_turn
    checks.append(ConstraintCheck("turn", tm >= -1e-9, tm, "deg", "sharpest turn"))
    return FeasibilityReport(
        feasible=all(c.holds for c in checks),
        length_m=length,
        horizontal_length_m=float(h.sum()),
        min_agl_m=min_agl,
        max_agl_m=max_agl,
        max_altitude_m=max_alt,
        max_pitch_deg=max_pitch,
        max_turn_deg=max_turn,
        checks=tuple(checks),
        exposure=exposure,
    )
