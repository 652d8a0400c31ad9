"""The mission document: pydantic models shared by the CLI, the worker and the service.

A mission names a terrain (DEM), the threats, the UAVs with their limits, the
planner settings and the coordination settings. Positions are ``[x, y, z]`` in
metres in the mission's metric frame (see :mod:`planner_core.model.frame`); ``z`` is
altitude above mean sea level (the EGM96 geoid) unless ``altitude_datum`` says
otherwise (:mod:`planner_core.model.geoid`). Unknown fields are rejected, non-finite numbers
are rejected, and every error names the field it is about.

This module checks what can be checked from the document alone. What needs the
terrain (start above the ground, inside the map, not inside a threat) is checked
by :func:`planner_core.problem.scenario.build_scenario`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from planner_core.errors import InputError
from planner_core.model.ed269 import Airspace
from planner_core.model.grid_heights import GridHeights, heights_equal
from planner_core.model.zone_document import ZoneThreat

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)

Metres = Annotated[float, Field(allow_inf_nan=False)]
Point3 = tuple[Metres, Metres, Metres]
Point2 = tuple[Metres, Metres]
UavId = Annotated[str, Field(pattern=r"^[A-Za-z0-9_.\-]{1,64}$")]


class LonLat(BaseModel):
    """A geographic position in WGS84 degrees."""

    model_config = _STRICT
    lon: float = Field(ge=-180.0, le=180.0, description="longitude, degrees east")
    lat: float = Field(ge=-89.0, le=89.0, description="latitude, degrees north")


# --- terrain --------------------------------------------------------------------------


class SyntheticDem(BaseModel):
    """A seeded, reproducible hilly terrain (sum of Gaussian hills)."""

    model_config = _STRICT
    kind: Literal["synthetic"]
    seed: int = Field(ge=0, description="seed of the terrain generator")
    width_m: float = Field(gt=0, le=5_000_000, description="east-west extent, m")
    height_m: float = Field(gt=0, le=5_000_000, description="north-south extent, m")
    resolution_m: float = Field(gt=0, description="grid spacing, m")
    max_elevation_m: float = Field(description="highest elevation above MSL, m")
    min_elevation_m: float = Field(default=0.0, description="lowest elevation above MSL, m")
    corner: Point2 = Field(default=(0.0, 0.0), description="frame position of the SW corner")
    hills: int | None = Field(default=None, ge=1, le=500, description="number of hills")

    @model_validator(mode="after")
    def _check(self) -> SyntheticDem:
        if self.max_elevation_m <= self.min_elevation_m:
            raise ValueError("max_elevation_m must be greater than min_elevation_m")
        cells = (self.width_m / self.resolution_m + 1) * (self.height_m / self.resolution_m + 1)
        if cells > 25_000_000:
            raise ValueError(
                f"grid of {cells:.0f} points is too large (at most 25,000,000): raise resolution_m"
            )
        if min(self.width_m, self.height_m) < 2 * self.resolution_m:
            raise ValueError("width_m and height_m must span at least two cells")
        return self


class GridDem(BaseModel):
    """An inline grid: ``heights[0][0]`` at ``corner`` (SW), rows go north, columns east.

    ``heights`` is stored as a read-only float64 array of shape (rows, columns)
    (:mod:`planner_core.model.grid_heights`); it is written back as lists.
    """

    model_config = _STRICT
    kind: Literal["grid"]
    heights: GridHeights = Field(description="elevations, rows south to north")
    resolution_m: float = Field(gt=0, description="grid spacing, m")
    corner: Point2 = Field(default=(0.0, 0.0), description="frame position of heights[0][0]")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GridDem):
            return NotImplemented
        return (self.resolution_m, self.corner) == (
            other.resolution_m,
            other.corner,
        ) and heights_equal(self.heights, other.heights)

    def __hash__(self) -> int:
        return hash((self.resolution_m, self.corner, self.heights.shape, self.heights.tobytes()))


#: What a DEM's heights are measured from; ``"unknown"`` plans on them as given, with a warning.
DemVerticalDatum = Literal["egm96", "egm2008", "ellipsoid", "unknown"]


class RasterDem(BaseModel):
    """What a raster DEM (a file or a URL) may say beyond where it is.

    A raster in another CRS than the planning frame (a geographic SRTM or
    Copernicus tile, another projection) is reprojected onto the frame
    (bilinear) over the mission's area plus ``margin_m``, at ``resolution_m``.
    """

    model_config = _STRICT
    nodata_elevation_m: float | None = Field(
        default=None, description="elevation used where the raster has no data (e.g. 0 for sea)"
    )
    vertical_datum: DemVerticalDatum | None = Field(
        default=None,
        description="what the heights are measured from: the EGM96 geoid (SRTM), the EGM2008 "
        "geoid (Copernicus GLO-30), the WGS 84 ellipsoid, or 'unknown'; None: what the file's "
        "CRS says, else unknown (planned on as given, with a warning in the plan)",
    )
    resolution_m: float | None = Field(
        default=None,
        gt=0,
        le=10_000,
        description="grid spacing of a reprojected DEM, m; None: the raster's own pixel size "
        "(the finer axis) at the mission's area",
    )
    margin_m: float | None = Field(
        default=None,
        ge=0,
        le=1_000_000,
        description="how far beyond the UAVs' starts, goals and threats a reprojected DEM "
        "reaches (the routes stay inside it), m; None: 30 % of the area's larger side, "
        "at least 1000 m",
    )


class FileDem(RasterDem):
    """A raster file (GeoTIFF or ESRI ASCII grid), in any CRS.

    For the CLI ``path`` is resolved relative to the mission file; the service
    resolves it as a name inside its DEM folder only.
    """

    kind: Literal["file"]
    path: str = Field(min_length=1, max_length=512, description="raster file (or DEM name)")
    downsample: int = Field(default=1, ge=1, le=64, description="block-average factor")


class UrlDem(RasterDem):
    """A GeoTIFF (ideally Cloud-Optimized) read by HTTP range requests, only the mission area."""

    kind: Literal["url"]
    href: str = Field(min_length=8, max_length=2048, description="https URL of the GeoTIFF")

    @field_validator("href")
    @classmethod
    def _url(cls, v: str) -> str:
        from urllib.parse import urlsplit

        try:
            parts = urlsplit(v)
            parts.port  # noqa: B018 - raises ValueError for a bad port
        except ValueError as exc:
            raise ValueError(f"not a URL: {exc}") from None
        if parts.scheme not in ("https", "http"):
            raise ValueError(f"the scheme must be https (or http), got {parts.scheme or 'none'!r}")
        if not parts.hostname:
            raise ValueError("the URL has no host")
        if parts.username is not None or parts.password is not None:
            raise ValueError("credentials in the URL are not accepted")
        if any(c.isspace() for c in v):
            raise ValueError("the URL contains white space")
        return v


Dem = Annotated[SyntheticDem | GridDem | FileDem | UrlDem, Field(discriminator="kind")]


# --- threats --------------------------------------------------------------------------


class SphereThreat(BaseModel):
    """A radar or surface-to-air missile site: a sphere around ``center``."""

    model_config = _STRICT
    kind: Literal["radar", "sam"]
    center: Point3 = Field(description="[x, y, z] of the site, m")
    radius_m: float = Field(gt=0, description="detection or engagement radius, m")
    name: str = Field(default="", max_length=100)
    line_of_sight: bool = Field(
        default=False,
        description="blind behind terrain: center[2] is the antenna's altitude above MSL "
        "(planner_core.model.line_of_sight); false: the paper's sphere",
    )
    mast_m: float | None = Field(
        default=None,
        ge=0,
        description="line_of_sight only: the antenna this high above the ground instead of "
        "at center[2]",
    )
    earth_curvature: bool = Field(
        default=False, description="line_of_sight only: the 4/3 effective-earth refraction model"
    )

    @model_validator(mode="after")
    def _sight_fields(self) -> SphereThreat:
        if not self.line_of_sight:
            if self.mast_m is not None:
                raise ValueError("mast_m needs line_of_sight: true")
            if self.earth_curvature:
                raise ValueError("earth_curvature needs line_of_sight: true")
        return self


class NoFlyThreat(BaseModel):
    """A no-fly zone: a vertical cylinder from the ground up to ``height_m`` above MSL."""

    model_config = _STRICT
    kind: Literal["no_fly"]
    center: Point2 = Field(description="[x, y] of the axis, m")
    radius_m: float = Field(gt=0, description="radius, m")
    height_m: float = Field(gt=0, description="altitude of the top above MSL, m")
    name: str = Field(default="", max_length=100)


Threat = Annotated[SphereThreat | NoFlyThreat | ZoneThreat, Field(discriminator="kind")]


# --- UAVs -----------------------------------------------------------------------------


class Uav(BaseModel):
    """One UAV: where it starts and goes, how fast it may fly, and its limits."""

    model_config = _STRICT
    id: UavId
    start: Point3 = Field(description="[x, y, z] start, m (z above MSL)")
    goal: Point3 = Field(description="[x, y, z] goal, m (z above MSL)")
    speed_mps: tuple[float, float] = Field(description="[min, max] airspeed, m/s")
    max_range_m: float = Field(gt=0, description="range; the route must satisfy 2*length <= it")
    min_agl_m: float = Field(ge=0, description="minimum height above ground, m")
    max_pitch_deg: float = Field(gt=0, lt=90, description="maximum climb/dive angle, degrees")
    max_turn_deg: float = Field(gt=0, le=180, description="maximum turn at a waypoint, degrees")
    max_altitude_m: float | None = Field(
        default=None, description="service ceiling or airspace limit above MSL, m"
    )
    max_agl_m: float | None = Field(
        default=None, gt=0, description="upper edge of a terrain-following band, m"
    )
    arrival_offset_s: float = Field(
        default=0.0,
        description="this UAV's arrival relative to the coordination's time (a mission-specific "
        "pattern: e.g. 0, 30, 30, 60), s",
    )

    @field_validator("speed_mps")
    @classmethod
    def _speeds(cls, v: tuple[float, float]) -> tuple[float, float]:
        lo, hi = v
        if lo <= 0 or hi <= 0:
            raise ValueError("speeds must be positive")
        if lo > hi:
            raise ValueError(f"min speed {lo} is greater than max speed {hi}")
        return v

    @model_validator(mode="after")
    def _check(self) -> Uav:
        if math.hypot(self.goal[0] - self.start[0], self.goal[1] - self.start[1]) < 1.0:
            raise ValueError("goal must lie at least 1 m from start horizontally")
        if self.max_agl_m is not None and self.max_agl_m <= self.min_agl_m:
            raise ValueError("max_agl_m must be greater than min_agl_m")
        if self.max_altitude_m is not None:
            for name, p in (("start", self.start), ("goal", self.goal)):
                if p[2] > self.max_altitude_m:
                    raise ValueError(
                        f"{name} altitude {p[2]} m is above max_altitude_m {self.max_altitude_m}"
                    )
        return self


# --- planner and coordination ---------------------------------------------------------


class Weights(BaseModel):
    """Weights of the objective (paper eq. 8): ``Q = mu1*loss_hc + mu2*loss_gd + gamma*c``.

    ``loss_hc = 2*sum(S_i)`` (m) and ``loss_gd = 2*sum(H_i)`` with ``H_i`` the mean
    height above ground of segment ``i`` (m). With ``penalty_mode="count"`` the
    constraint term ``c`` is the paper's count of violated constraints (the
    default); with ``"graded"`` each violated constraint adds 1 plus how far it is
    violated relative to its limit, squashed into [0, 1); with ``"violation"`` it
    is the total normalised violation (:mod:`planner_core.problem.objective`).
    The penalty is used when ``planner.constraints.mode`` is ``"penalty"``.
    """

    model_config = _STRICT
    range: float = Field(default=1.0, ge=0, description="mu1, weight of the range cost")
    height: float = Field(default=1.0, ge=0, description="mu2, weight of the height cost")
    penalty: float = Field(default=1.0e7, ge=0, description="gamma, penalty factor")
    penalty_mode: Literal["graded", "count", "violation"] = "count"


class EpsilonSettings(BaseModel):
    """An epsilon-level schedule for the feasibility rules (Takahama and Sakai).

    Violations up to ``epsilon(l) = epsilon_0*(1 - l/(fraction*T))**exponent``
    count as feasible at iteration ``l`` (0 from ``fraction*T`` on), with
    ``epsilon_0`` the initial population's violation at ``quantile``.
    """

    model_config = _STRICT
    quantile: float = Field(default=0.2, ge=0.0, le=1.0)
    fraction: float = Field(default=0.5, gt=0.0, le=1.0)
    exponent: float = Field(default=2.0, gt=0.0)


class ConstraintSettings(BaseModel):
    """How the optimizer compares routes that violate hard constraints.

    ``"penalty"``: by the cost ``Q`` of eq. 8 with the penalty of
    ``planner.weights.penalty_mode`` (the paper: ``count``). ``"feasibility"``:
    Deb's rules on the total normalised violation (feasible beats infeasible; of
    two infeasible routes the smaller violation wins; of two feasible ones the
    lower ``mu1*loss_hc + mu2*loss_gd``), optionally with an epsilon level, the
    threats measured by ``threat_measure``
    (:mod:`planner_core.problem.objective`'s violation measure).

    ``mode`` None (the default) leaves it to the planner settings
    (:meth:`PlannerSettings.constraint_mode`): ``"penalty"`` for the paper's
    configuration (``encoding`` 'axis', ``warm_start`` 'none', ``initialization``
    'random'), so that it runs the paper's algorithm exactly, and
    ``"feasibility"`` for every other one, or when ``epsilon`` or
    ``threat_measure`` is given.
    """

    model_config = _STRICT
    mode: Literal["penalty", "feasibility"] | None = Field(
        default=None,
        description="'penalty' (the paper's penalized cost Q) or 'feasibility' (Deb's rules); "
        "None: 'penalty' for the paper's configuration (encoding 'axis', warm_start 'none', "
        "initialization 'random'), 'feasibility' otherwise",
    )
    epsilon: EpsilonSettings | None = Field(
        default=None, description="epsilon-level schedule (mode feasibility only)"
    )
    threat_measure: Literal["chord", "chord_depth"] | None = Field(
        default=None,
        description="a threat's violation (mode feasibility only): 'chord', the length of "
        "route inside it; 'chord_depth', plus the segments' intrusion depths, which tell a "
        "route through the centre which way is out; None: the pipeline's choice "
        "('chord_depth' for the axis encoding, 'chord' for the guide refinement)",
    )

    @field_validator("epsilon")
    @classmethod
    def _epsilon_needs_feasibility(
        cls, v: EpsilonSettings | None, info: ValidationInfo
    ) -> EpsilonSettings | None:
        if v is not None and info.data.get("mode") == "penalty":
            raise ValueError("applies to mode 'feasibility' only")
        return v

    @field_validator("threat_measure")
    @classmethod
    def _measure_needs_feasibility(cls, v: str | None, info: ValidationInfo) -> str | None:
        if v is not None and info.data.get("mode") == "penalty":
            raise ValueError("applies to mode 'feasibility' only")
        return v


#: The stall rule's window and tolerance when a mission does not give them.
STALL_ITERATIONS = 100
STALL_TOL = 1e-3


class TerminationSettings(BaseModel):
    """When the optimizer stops before ``planner.iterations``: the stall rule.

    The run stops when its best improved by at most ``stall_tol`` (relative)
    over the last ``stall_iterations`` iterations: its cost once feasible, its
    total violation while infeasible
    (:class:`planner_core.search.optimizers.termination.Stall`). ``stall``:
    True or False to ask for it or not; None (the default) leaves it to the
    pipeline: on for a warm-started run (the guide refinement, the axis
    encoding with ``warm_start`` 'reference'), off for the paper's settings
    (``encoding`` 'axis', ``warm_start`` 'none'), which then run every
    iteration. Giving ``stall_iterations`` or ``stall_tol`` asks for the rule.
    """

    model_config = _STRICT
    stall: bool | None = Field(default=None, description="None: the pipeline's default")
    stall_iterations: int | None = Field(
        default=None,
        ge=1,
        le=1_000_000,
        description=f"K: the window of the stall rule (None: {STALL_ITERATIONS})",
    )
    stall_tol: float | None = Field(
        default=None,
        ge=0.0,
        le=1.0,
        description=f"relative improvement that still counts (None: {STALL_TOL:g})",
    )

    @model_validator(mode="after")
    def _consistent(self) -> TerminationSettings:
        if self.stall is False and self._given():
            raise ValueError(f"{self._given()[0]} is given but stall is false")
        return self

    def _given(self) -> list[str]:
        # Unset means None (not a default value), so a dumped and parsed mission
        # asks for the same rule as the one written.
        return [k for k in ("stall_iterations", "stall_tol") if getattr(self, k) is not None]

    @property
    def window(self) -> int:
        """K of the stall rule: ``stall_iterations``, or its default."""
        return STALL_ITERATIONS if self.stall_iterations is None else self.stall_iterations

    @property
    def tolerance(self) -> float:
        """The stall rule's relative tolerance: ``stall_tol``, or its default."""
        return STALL_TOL if self.stall_tol is None else self.stall_tol

    def stall_on(self, warm_started: bool) -> bool:
        """Whether the stall rule applies to a run (warm-started or not)."""
        if self.stall is not None:
            return self.stall
        return warm_started or bool(self._given())


class PlannerSettings(BaseModel):
    """Which optimizer runs, and with what budget."""

    model_config = _STRICT
    algorithm: str = Field(
        default="oltc_mfo",
        description="an algorithm of the registry planner_core.search.optimizers.OPTIMIZERS "
        "(mfo, tcsa_mfo, oltc_mfo, ...)",
    )
    population: int = Field(default=30, ge=2, le=10_000)
    iterations: int = Field(default=1000, ge=1, le=1_000_000)
    waypoints: int = Field(default=40, ge=1, le=500, description="D, free waypoints")
    seed: int | None = Field(default=None, ge=0, description="None: drawn and reported")
    altitude_mode: Literal["msl", "agl"] = Field(
        default="msl",
        description="waypoint altitude variables above MSL (the paper) or above the ground",
    )
    weights: Weights = Field(default_factory=Weights)
    constraints: ConstraintSettings = Field(default_factory=ConstraintSettings)
    params: dict[str, float | int | bool] = Field(
        default_factory=dict, description="algorithm-specific parameters (e.g. chaos_r)"
    )
    time_limit_s: float | None = Field(
        default=None,
        gt=0,
        le=86_400,
        description="stop each UAV's optimizer after this wall-clock time (the best route "
        "so far is kept); None: run every iteration",
    )
    termination: TerminationSettings = Field(
        default_factory=TerminationSettings,
        description="the stall rule: on by default for warm-started runs, off for the "
        "paper's settings",
    )
    encoding: Literal["guide", "axis"] = Field(
        default="guide",
        description="route representation: 'guide' (the default): the 3-D guide planner's "
        "route (planner_core.search.guide), then the optimizer refines offsets and altitude "
        "changes at stations along it, seeded with the guide itself; 'axis': the paper's "
        "stations along the start-goal axis (with warm_start 'none', the paper's algorithm)",
    )
    warm_start: Literal["none", "reference"] = Field(
        default="none",
        description="how the axis encoding's swarm starts (encoding 'axis', and the fallback "
        "of encoding 'guide' when no guide exists): 'none': the paper's random initial "
        "population; 'reference': seed the first moth with the reference planner's route "
        "(planner_core.search.reference). With encoding 'guide' the guide is the warm start",
    )
    initialization: Literal["random", "geometric"] = Field(
        default="random",
        description="'random': the algorithm's own initial population (the paper); "
        "'geometric': every initial moth a smooth random route near the axis in the height "
        "band above the ground (planner_core.problem.initial)",
    )

    @property
    def papers_configuration(self) -> bool:
        """The paper's pipeline: the axis encoding from the algorithm's own random start."""
        return (
            self.encoding == "axis"
            and self.warm_start == "none"
            and self.initialization == "random"
        )

    def constraint_mode(self) -> Literal["penalty", "feasibility"]:
        """``constraints.mode``, or the default of this configuration (ConstraintSettings)."""
        c = self.constraints
        if c.mode is not None:
            return c.mode
        if c.epsilon is not None or c.threat_measure is not None:
            return "feasibility"
        return "penalty" if self.papers_configuration else "feasibility"

    def resolved_constraints(self) -> ConstraintSettings:
        """``constraints`` with its mode resolved (:meth:`constraint_mode`)."""
        return self.constraints.model_copy(update={"mode": self.constraint_mode()})

    @field_validator("algorithm")
    @classmethod
    def _known(cls, v: str) -> str:
        from planner_core.search.optimizers import ALGORITHMS  # the registry, when needed

        if v not in ALGORITHMS:
            raise ValueError(f"unknown algorithm {v!r}; choose one of {', '.join(ALGORITHMS)}")
        return v


class CoordinationSettings(BaseModel):
    """How the UAVs' arrivals are coordinated (:mod:`planner_core.fleet.patterns`).

    ``simultaneous_arrival`` (the paper): all arrive together (each shifted by
    its ``arrival_offset_s``); ``sequential_arrival``: one after the other,
    ``spacing_s`` apart, in ``order`` (absent: the order that finishes the
    mission earliest); ``time_on_target``: together at ``arrival_s``, or at a
    time of ``arrival_window_s``; ``none``: each UAV at its maximum speed.
    """

    model_config = _STRICT
    mode: Literal["simultaneous_arrival", "sequential_arrival", "time_on_target", "none"] = (
        "simultaneous_arrival"
    )
    allow_departure_delay: bool = False
    arrival: Literal["earliest", "latest"] = Field(
        default="earliest",
        description="which feasible time to take (the first arrival of a sequence, the time "
        "in arrival_window_s)",
    )
    min_separation_m: float = Field(default=0.0, ge=0)
    spacing_s: float | None = Field(
        default=None,
        gt=0,
        validate_default=True,
        description="sequential_arrival: time between consecutive arrivals, s",
    )
    order: list[UavId] | None = Field(
        default=None,
        min_length=1,
        description="sequential_arrival: the arrival order (every UAV id once); absent: the "
        "order that finishes the mission earliest",
    )
    arrival_s: float | None = Field(
        default=None, gt=0, description="time_on_target: every UAV's arrival, s (mission clock)"
    )
    arrival_window_s: tuple[float, float] | None = Field(
        default=None,
        validate_default=True,
        description="time_on_target: [a, b], the UAVs arrive together at a time in it, s",
    )

    @field_validator("spacing_s")
    @classmethod
    def _spacing(cls, v: float | None, info: ValidationInfo) -> float | None:
        mode = info.data.get("mode")
        if mode == "sequential_arrival" and v is None:
            raise ValueError("required by mode 'sequential_arrival'")
        if mode != "sequential_arrival" and v is not None:
            raise ValueError("applies to mode 'sequential_arrival' only")
        return v

    @field_validator("order")
    @classmethod
    def _order(cls, v: list[str] | None, info: ValidationInfo) -> list[str] | None:
        if v is not None and info.data.get("mode") != "sequential_arrival":
            raise ValueError("applies to mode 'sequential_arrival' only")
        if v is not None and len(set(v)) != len(v):
            dup = next(u for u in v if v.count(u) > 1)
            raise ValueError(f"names {dup!r} twice")
        return v

    @field_validator("arrival_window_s")
    @classmethod
    def _target(
        cls, v: tuple[float, float] | None, info: ValidationInfo
    ) -> tuple[float, float] | None:
        mode = info.data.get("mode")
        given = info.data.get("arrival_s")
        if mode != "time_on_target":
            if v is not None or given is not None:
                raise ValueError(
                    "arrival_s and arrival_window_s apply to mode 'time_on_target' only"
                )
            return v
        if (v is None) == (given is None):
            raise ValueError("mode 'time_on_target' needs arrival_s or arrival_window_s (one)")
        if v is not None:
            a, b = v
            if a < 0 or b <= 0 or b < a:
                raise ValueError(f"must be [a, b] with 0 <= a <= b and b > 0, got [{a}, {b}]")
        return v


class ReplanRoute(BaseModel):
    """What a replanned UAV still has to fly of its parent route."""

    model_config = _STRICT
    id: UavId
    remaining: list[Point3] | None = Field(
        default=None,
        description="the parent route from the UAV's position at at_s to its goal, frame "
        "metres (the part that still meets every constraint is kept); null: plan it anew",
    )

    @field_validator("remaining")
    @classmethod
    def _two(cls, v: list[Point3] | None) -> list[Point3] | None:
        if v is not None and len(v) < 2:
            raise ValueError("needs at least 2 points")
        return v


class Replan(BaseModel):
    """Where a replanned mission comes from (:mod:`planner_core.pipeline.replan`).

    The mission's ``coordination`` keeps the parent's arrival times (on this
    mission's clock, which starts at the parent's ``at_s``); when they are no
    longer reachable the UAVs are coordinated by ``fallback`` instead, the
    parent's own pattern, and the plan says so.
    """

    model_config = _STRICT
    parent: str = Field(min_length=1, max_length=200, description="the parent mission or plan")
    at_s: float = Field(ge=0, description="when, on the parent's clock, this mission starts")
    routes: list[ReplanRoute] = Field(default_factory=list)
    fallback: CoordinationSettings | None = None
    fallback_offsets_s: dict[UavId, Metres] = Field(
        default_factory=dict, description="the parent's arrival_offset_s, for the fallback"
    )
    notes: list[str] = Field(default_factory=list, max_length=200)


class ReplanRequest(BaseModel):
    """A replan of a running mission: when, what changed, and where the UAVs really are."""

    model_config = _STRICT
    at_s: float = Field(ge=0, description="the time on the parent plan's clock to replan from, s")
    add_threats: list[Threat] = Field(
        default_factory=list, max_length=100, description="pop-up threats (named)"
    )
    remove_threats: list[str] = Field(
        default_factory=list, max_length=1000, description="names of threats that are gone"
    )
    positions: dict[UavId, Point3] = Field(
        default_factory=dict,
        description="a UAV's actual position [x, y, z] at at_s (frame metres, MSL); absent: "
        "where the parent plan has it",
    )


class Mission(BaseModel):
    """A whole mission document."""

    model_config = ConfigDict(
        extra="forbid",
        allow_inf_nan=False,
        frozen=True,
        json_schema_extra={"examples": []},  # filled in below
    )
    name: str = Field(min_length=1, max_length=200)
    crs: str | None = Field(
        default=None, description="projected metric CRS of the frame (e.g. EPSG:32633)"
    )
    origin: LonLat | None = Field(
        default=None, description="where the frame's (0, 0) lies; alone: a local frame there"
    )
    altitude_datum: Literal["egm96", "egm2008", "ellipsoid"] = Field(
        default="egm96",
        description="what the mission's altitudes (starts, goals, ceilings, threats) are "
        "measured from: the EGM96 geoid (mean sea level, as QGroundControl and KML), the "
        "EGM2008 geoid or the WGS 84 ellipsoid",
    )
    dem: Dem
    threats: list[Threat] = Field(default_factory=list, max_length=1000)
    airspace: Airspace | None = Field(
        default=None, description="imported airspace zones (ED-269), converted into the frame"
    )
    uavs: list[Uav] = Field(min_length=1, max_length=64)
    planner: PlannerSettings = Field(default_factory=PlannerSettings)
    coordination: CoordinationSettings = Field(default_factory=CoordinationSettings)
    replan: Replan | None = Field(
        default=None, description="set by a replan: the parent and what is left of its routes"
    )

    @field_validator("crs")
    @classmethod
    def _metric(cls, v: str | None) -> str | None:
        if v is None:
            return v
        from planner_core.model.frame import check_metric_crs

        check_metric_crs(v)
        return v

    @field_validator("uavs")
    @classmethod
    def _unique_ids(cls, uavs: list[Uav]) -> list[Uav]:
        seen: set[str] = set()
        for u in uavs:
            if u.id in seen:
                raise ValueError(f"duplicate UAV id {u.id!r}")
            seen.add(u.id)
        return uavs

    @field_validator("coordination")
    @classmethod
    def _fits_the_fleet(cls, v: CoordinationSettings, info: ValidationInfo) -> CoordinationSettings:
        uavs: list[Uav] | None = info.data.get("uavs")
        if uavs is None:
            return v
        ids = [u.id for u in uavs]
        if v.order is not None and sorted(v.order) != sorted(ids):
            missing = sorted(set(ids) - set(v.order))
            extra = sorted(set(v.order) - set(ids))
            what = f"lacks {missing[0]!r}" if missing else f"names {extra[0]!r}, not a UAV"
            raise ValueError(f"order must list every UAV once: it {what}")
        if v.mode == "none":
            for u in uavs:
                if u.arrival_offset_s != 0:
                    raise ValueError(
                        f"mode 'none' coordinates no arrivals, but UAV {u.id!r} has "
                        f"arrival_offset_s {u.arrival_offset_s:g}"
                    )
        return v


def format_location(loc: tuple[int | str, ...]) -> str:
    """``('uavs', 0, 'speed_mps')`` -> ``'uavs[0].speed_mps'`` (drops pydantic's union tags)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in {
            "synthetic",
            "grid",
            "file",
            "url",
            "radar",
            "sam",
            "no_fly",
            "zone",
        } and out.endswith(("dem", "]")):
            continue  # the discriminator tag pydantic inserts for tagged unions
        else:
            out += f".{part}" if out else str(part)
    return out or "mission"


def validation_errors(exc: ValidationError) -> list[dict[str, str]]:
    """A pydantic error as ``[{"field": ..., "reason": ...}]`` in document terms."""
    out = []
    for err in exc.errors(include_url=False):
        reason = err["msg"]
        if err["type"] == "extra_forbidden":
            reason = "unknown field"
        elif reason.startswith("Value error, "):
            reason = reason[len("Value error, ") :]
        out.append({"field": format_location(tuple(err["loc"])), "reason": reason})
    return out


def parse_mission(data: dict[str, Any] | str | bytes) -> Mission:
    """Validate a mission given as a dict or JSON text; raise :class:`InputError` if bad."""
    try:
        if isinstance(data, str | bytes):
            return Mission.model_validate_json(data)
        return Mission.model_validate(data)
    except ValidationError as exc:
        errors = validation_errors(exc)
        first = errors[0]
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise InputError(first["field"], first["reason"] + more) from None


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("mission", f"file not found: {p}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("mission", f"cannot read {p}: {exc}") from None
    try:
        return parse_mission(text)  # one parse of the text (JSON syntax included)
    except InputError as exc:
        if exc.field == "mission" and exc.reason.startswith("Invalid JSON"):
            raise InputError("mission", f"{p} is not valid JSON: {exc.reason}") from None
        raise
