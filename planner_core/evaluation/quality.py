"""Route quality: the optimizers' routes measured against the reference planner's bound.

A *case* is one UAV of a mission: a UAV of an example mission (the paper's, the
Christmas Island one) or of a seeded random layout (:func:`random_layout`). Each
algorithm plans each case with ``seeds`` seeds, with the warm start off (the
paper's algorithm, random initial moths) and on (``planner.warm_start =
"reference"``). Per case, warm-start mode and algorithm the summary gives the
share of feasible routes (by the feasibility report, and by the objective the
optimizer minimizes), the horizontal route length over the lower bound of
:func:`planner_core.search.reference.horizontal_lower_bound` (the *ratio*), the cost
and the optimizer's time, and the two-sided Wilcoxon rank-sum p-values of
OLTC-MFO against each baseline (on cost and on horizontal length). Run ``s``
of every algorithm on a case uses the same seed ``s``. Results do not depend
on the number of worker processes.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from planner_core.evaluation.runner import Progress, run_tasks
from planner_core.evaluation.table6 import ranksum_p
from planner_core.model.mission import (
    ConstraintSettings,
    EpsilonSettings,
    Mission,
    SyntheticDem,
    load_mission,
    parse_mission,
)
from planner_core.pipeline.uav import plan_uav
from planner_core.problem.scenario import Scenario, build_scenario, load_terrain
from planner_core.search.optimizers import REFERENCE_ALGORITHM
from planner_core.search.reference import cached_reference_route

#: Warm-start modes, in report order.
WARM_MODES = ("none", "reference")
#: Ratio (horizontal length / lower bound) the warm-started OLTC-MFO median must meet.
TARGET_RATIO = 1.03
#: Example missions and the UAVs taken from each (paper-3uav's uav1 is paper-1uav's).
EXAMPLES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("paper-1uav", ("uav1",)),
    ("paper-3uav", ("uav2", "uav3")),
    ("christmas-island", ("uav1",)),
    ("masked-valley", ("uav1",)),  # a line-of-sight radar behind a ridge (issue 19)
)
#: Key mixed into random layouts' seeds, so that they differ from other seeded streams.
_LAYOUT_KEY = 0x51A7
#: Constraint handlings by name: ``planner.constraints.mode``, ``weights.penalty_mode``,
#: whether the feasibility rules use the default epsilon level, and their
#: ``threat_measure`` (None: the pipeline's, ``chord_depth`` in the axis encoding).
HANDLINGS: dict[str, tuple[str, str, bool, str | None]] = {
    "count": ("penalty", "count", False, None),
    "graded": ("penalty", "graded", False, None),
    "violation": ("penalty", "violation", False, None),
    "feasibility": ("feasibility", "count", False, None),
    "chord": ("feasibility", "count", False, "chord"),
    "epsilon": ("feasibility", "count", True, None),
}


@dataclass(frozen=True)
class Case:
    """One UAV of one mission; ``base_dir`` resolves the mission's relative DEM path."""

    name: str
    mission: Mission
    base_dir: Path | None
    uav_id: str


# --------------------------------------------------------------------------- cases


def random_layout(seed: int) -> Mission:
    """A seeded random mission: 300 km square, hilly terrain, 6-9 threats, one UAV.

    The UAV flies from near the south-west corner to near the north-east one
    with the paper's limits; radar and SAM spheres (centres on the ground) and
    no-fly cylinders (too tall to overfly) lie around the start-goal axis, none
    within 10 km of the start or goal. The same seed gives the same mission.
    """
    rng = np.random.default_rng(np.random.SeedSequence([_LAYOUT_KEY, seed]))
    size = 300_000.0
    dem: dict[str, Any] = {
        "kind": "synthetic",
        "seed": int(rng.integers(0, 2**31)),
        "width_m": size,
        "height_m": size,
        "resolution_m": 1000.0,
        "max_elevation_m": float(rng.uniform(300.0, 900.0)),
    }
    terrain = load_terrain(SyntheticDem(**dem))
    start = rng.uniform(10_000.0, 40_000.0, 2)
    goal = size - rng.uniform(10_000.0, 40_000.0, 2)
    axis = goal - start
    length = float(np.hypot(*axis))
    normal = np.array([-axis[1], axis[0]]) / length
    threats: list[dict[str, Any]] = []
    wanted = int(rng.integers(6, 10))
    for _ in range(500):
        if len(threats) == wanted:
            break
        radius = float(rng.uniform(15_000.0, 45_000.0))
        c = start + rng.uniform(0.15, 0.85) * axis + rng.normal(0.0, 0.06 * length) * normal
        inside = np.all((c > 0.0) & (c < size))
        clear = min(np.hypot(*(c - start)), np.hypot(*(c - goal))) > radius + 10_000.0
        if not (inside and clear):
            continue
        name = f"t{len(threats) + 1}"
        if rng.random() < 0.2:
            threats.append(
                {
                    "kind": "no_fly",
                    "name": name,
                    "center": [float(c[0]), float(c[1])],
                    "radius_m": radius,
                    "height_m": 20_000.0,
                }
            )
        else:
            ground = float(terrain.elevation(c[0], c[1]))
            threats.append(
                {
                    "kind": "radar" if rng.random() < 0.5 else "sam",
                    "name": name,
                    "center": [float(c[0]), float(c[1]), ground],
                    "radius_m": radius,
                }
            )
    ends = terrain.elevation(np.array([start[0], goal[0]]), np.array([start[1], goal[1]]))
    uav = {
        "id": "uav1",
        "start": [float(start[0]), float(start[1]), float(ends[0]) + 100.0],
        "goal": [float(goal[0]), float(goal[1]), float(ends[1]) + 100.0],
        "speed_mps": [111.11, 238.89],
        "max_range_m": 2_000_000.0,
        "min_agl_m": 50.0,
        "max_pitch_deg": 30.0,
        "max_turn_deg": 60.0,
    }
    return parse_mission(_mission_doc(seed, dem, threats, [uav]))


def _mission_doc(
    seed: int, dem: dict[str, Any], threats: list[dict[str, Any]], uavs: list[dict[str, Any]]
) -> dict[str, Any]:
    return {
        "name": f"random-{seed}",
        "dem": dem,
        "threats": threats,
        "uavs": uavs,
        "planner": {"population": 30, "iterations": 1000, "waypoints": 40, "seed": 1},
        "coordination": {"mode": "none"},
    }


def example_cases(
    examples_dir: Path | None, random_layouts: int = 3
) -> tuple[list[Case], list[str]]:
    """The example missions' cases (those whose files load) and ``random-1..n``.

    Returns the cases and a note for each example that was skipped (missing file
    or DEM), so that a report says what it left out.
    """
    cases: list[Case] = []
    notes: list[str] = []
    if examples_dir is not None:
        for stem, uav_ids in EXAMPLES:
            path = examples_dir / f"{stem}.json"
            if not path.exists():
                notes.append(f"{stem}: {path} not found")
                continue
            mission = load_mission(path)
            try:  # a missing DEM file shows here, not in a worker
                build_scenario(mission, path.parent)
            except Exception as exc:
                notes.append(f"{stem}: skipped ({exc})")
                continue
            for uid in uav_ids:
                name = stem if len(uav_ids) == 1 and uid == "uav1" else f"{stem}/{uid}"
                cases.append(Case(name, mission, path.parent, uid))
    for k in range(1, random_layouts + 1):
        cases.append(Case(f"random-{k}", random_layout(k), None, "uav1"))
    return cases, notes


# --------------------------------------------------------------------------- running


@dataclass(frozen=True)
class Task:
    """One plan: an algorithm on a case with a seed and a warm-start mode."""

    case: Case
    algorithm: str
    seed: int
    warm_start: str
    iterations: int | None = None
    population: int | None = None
    handling: str | None = None  # a HANDLINGS name; None: the mission's own
    initialization: str | None = None  # "random" or "geometric"; None: the mission's own
    params: tuple[tuple[str, float | int | bool], ...] = ()  # added to planner.params
    epsilon: EpsilonSettings | None = None  # the "epsilon" handling's level; None: defaults


@dataclass(frozen=True)
class Outcome:
    """What one plan gave. Lengths in m; ``terrain_margin`` < 0 is a clearance deficit."""

    case: str
    algorithm: str
    seed: int
    warm_start: str
    feasible: bool
    objective_feasible: bool
    violated: tuple[str, ...]
    terrain_margin: float
    horizontal_length: float
    length: float
    cost: float
    seconds: float
    handling: str = ""
    initialization: str = ""
    q: float = math.nan  # the paper's Q (count penalty, the mission's weights)
    height_cost: float = math.nan  # loss_gd = 2*sum(H_i), m
    seed_q: float = math.nan  # the warm start's seed: its Q (NaN without one)
    seed_height_cost: float = math.nan


_SCENARIOS: dict[tuple[str, str], Scenario] = {}


def case_scenario(
    case: Case,
    warm_start: str = "none",
    handling: str | None = None,
    initialization: str | None = None,
    epsilon: EpsilonSettings | None = None,
) -> Scenario:
    """The case's scenario with ``planner.warm_start`` (and a handling) set, built once per process.

    The report measures the paper's encoding (``planner.encoding = "axis"``), cold and
    reference-warm-started. Both warm-start modes share one problem object per
    penalty form, hence one cached reference route. ``epsilon`` is the level of a
    handling that uses one (None: :class:`EpsilonSettings`' defaults).
    """
    planner = case.mission.planner
    if handling is not None:
        mode, penalty_mode, uses_epsilon, measure = HANDLINGS[handling]
        constraints = ConstraintSettings(
            mode=mode,
            epsilon=(epsilon or EpsilonSettings()) if uses_epsilon else None,
            threat_measure=measure,
        )
        planner = planner.model_copy(
            update={
                "constraints": constraints,
                "weights": planner.weights.model_copy(update={"penalty_mode": penalty_mode}),
            }
        )
    key = (case.name, planner.weights.penalty_mode)
    base = _SCENARIOS.get(key)
    if base is None:
        mission = case.mission.model_copy(update={"planner": planner})
        base = build_scenario(mission, case.base_dir)
        _SCENARIOS[key] = base
    update: dict[str, Any] = {"warm_start": warm_start, "encoding": "axis"}
    if initialization is not None:
        update["initialization"] = initialization
    planner = planner.model_copy(update=update)
    return dataclasses.replace(base, mission=base.mission.model_copy(update={"planner": planner}))


def paper_q(problem: Any, x: np.ndarray) -> tuple[float, float]:
    """The paper's ``Q`` (eq. 8 with the count penalty) and the height cost of one vector."""
    ev = problem.evaluate(x[None, :])
    q = ev.unpenalized[0] + problem.weights.penalty * ev.violations[0]
    return float(q), float(ev.height_cost[0])


def run_task(task: Task) -> Outcome:
    """Plan one task (top level, so that worker processes can pickle it).

    The reference route is computed before the clock starts: ``seconds`` is the
    optimizer's time alone, the same for every run of a case.
    """
    sc = case_scenario(task.case, task.warm_start, task.handling, task.initialization, task.epsilon)
    if task.params:
        planner = sc.mission.planner
        planner = planner.model_copy(update={"params": {**planner.params, **dict(task.params)}})
        sc = dataclasses.replace(sc, mission=sc.mission.model_copy(update={"planner": planner}))
    up = sc.uav(task.case.uav_id)
    seed_q = seed_height = math.nan
    if task.warm_start == "reference":
        seed_q, seed_height = paper_q(up.problem, cached_reference_route(up).x)
    r = plan_uav(
        sc,
        task.case.uav_id,
        task.seed,
        algorithm=task.algorithm,
        iterations=task.iterations,
        population=task.population,
    )
    ev = up.problem.evaluate(r.x[None, :])
    q, height = paper_q(up.problem, r.x)
    terrain = next(c.margin for c in r.report.checks if c.name == "terrain")
    return Outcome(
        case=task.case.name,
        algorithm=task.algorithm,
        seed=task.seed,
        warm_start=task.warm_start,
        feasible=r.report.feasible,
        objective_feasible=bool(ev.violations[0] == 0),
        violated=r.report.violated,
        terrain_margin=float(terrain),
        horizontal_length=r.report.horizontal_length_m,
        length=r.report.length_m,
        cost=r.cost,
        seconds=r.seconds,
        handling=task.handling or _handling_name(sc),
        initialization=sc.mission.planner.initialization,
        q=q,
        height_cost=height,
        seed_q=seed_q,
        seed_height_cost=seed_height,
    )


def _handling_name(sc: Scenario) -> str:
    """The HANDLINGS name of a scenario's settings."""
    pl = sc.mission.planner
    if pl.constraint_mode() == "feasibility":
        if pl.constraints.epsilon is not None:
            return "epsilon"
        return "chord" if pl.constraints.threat_measure == "chord" else "feasibility"
    return pl.weights.penalty_mode


def run_all(
    tasks: Sequence[Task], workers: int = 1, progress: Progress | None = None
) -> list[Outcome]:
    """Run ``tasks`` (in ``workers`` processes if > 1), results in the order given."""
    return run_tasks(run_task, tasks, workers, progress, chunks_per_worker=16)


# --------------------------------------------------------------------------- summary


@dataclass(frozen=True)
class CaseReference:
    """The reference planner's figures for one case (lengths horizontal, m)."""

    case: str
    straight: float
    bound: float
    reference_length: float
    reference_feasible: bool
    reference_objective_violations: int
    reference_cost: float
    dense_length: float
    dense_feasible: bool
    attempts: int
    seconds: float
    note: str


def case_reference(case: Case) -> CaseReference:
    """Lower bound and reference route of a case."""
    up = case_scenario(case).uav(case.uav_id)
    ref = cached_reference_route(up)
    dense = ref.dense_report
    return CaseReference(
        case=case.name,
        straight=ref.lower_bound.straight,
        bound=ref.lower_bound.length,
        reference_length=ref.horizontal_length,
        reference_feasible=ref.feasible,
        reference_objective_violations=ref.objective_violations,
        reference_cost=ref.cost,
        dense_length=math.nan if dense is None else dense.horizontal_length_m,
        dense_feasible=dense is not None and dense.feasible,
        attempts=ref.attempts,
        seconds=ref.seconds,
        note=ref.note,
    )


@dataclass(frozen=True)
class Row:
    """Summary of the runs of one algorithm on one case in one warm-start mode."""

    case: str
    warm_start: str
    algorithm: str
    runs: int
    feasible: int
    objective_feasible: int
    median_length: float
    min_length: float
    max_length: float
    median_ratio: float
    min_ratio: float
    max_ratio: float
    median_ratio_feasible: float
    median_cost: float
    median_seconds: float
    max_terrain_deficit: float
    p_cost: float | None
    p_length: float | None
    median_q_gain: float = math.nan  # % the refinement lowered Q below the seed's (median)
    median_height_gain: float = math.nan  # % it lowered the height cost below the seed's

    @property
    def meets_target(self) -> bool:
        """All runs feasible and the median ratio within :data:`TARGET_RATIO`."""
        return self.feasible == self.runs and self.median_ratio <= TARGET_RATIO


def summarize(
    outcomes: Sequence[Outcome],
    bounds: dict[str, float],
    cases: Sequence[str],
    algorithms: Sequence[str],
    modes: Sequence[str],
) -> list[Row]:
    """One :class:`Row` per (case, mode, algorithm), in the orders given."""
    groups: dict[tuple[str, str, str], list[Outcome]] = {}
    for o in outcomes:
        groups.setdefault((o.case, o.warm_start, o.algorithm), []).append(o)
    rows: list[Row] = []
    for case in cases:
        bound = bounds[case]
        for mode in modes:
            ref = groups.get((case, mode, REFERENCE_ALGORITHM))
            for alg in algorithms:
                runs = sorted(groups[(case, mode, alg)], key=lambda o: o.seed)
                h = np.array([o.horizontal_length for o in runs])
                cost = np.array([o.cost for o in runs])
                ok = np.array([o.feasible for o in runs])
                ratio = h / bound
                p_cost = p_len = None
                q_gain = np.array([100.0 * (1.0 - o.q / o.seed_q) for o in runs])
                h_gain = np.array(
                    [100.0 * (1.0 - o.height_cost / o.seed_height_cost) for o in runs]
                )
                if ref is not None and alg != REFERENCE_ALGORITHM:
                    p_cost = ranksum_p([o.cost for o in ref], cost)
                    p_len = ranksum_p([o.horizontal_length for o in ref], h)
                deficit = max(0.0, *(-o.terrain_margin for o in runs))
                rows.append(
                    Row(
                        case=case,
                        warm_start=mode,
                        algorithm=alg,
                        runs=len(runs),
                        feasible=int(ok.sum()),
                        objective_feasible=sum(o.objective_feasible for o in runs),
                        median_length=float(np.median(h)),
                        min_length=float(h.min()),
                        max_length=float(h.max()),
                        median_ratio=float(np.median(ratio)),
                        min_ratio=float(ratio.min()),
                        max_ratio=float(ratio.max()),
                        median_ratio_feasible=float(np.median(ratio[ok])) if ok.any() else math.nan,
                        median_cost=float(np.median(cost)),
                        median_seconds=float(np.median([o.seconds for o in runs])),
                        max_terrain_deficit=deficit,
                        p_cost=p_cost,
                        p_length=p_len,
                        median_q_gain=float(np.median(q_gain)),
                        median_height_gain=float(np.median(h_gain)),
                    )
                )
    return rows


# --------------------------------------------------------------------------- output

ROW_FIELDS = tuple(f.name for f in dataclasses.fields(Row))
REFERENCE_FIELDS = tuple(f.name for f in dataclasses.fields(CaseReference))


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_csv(items: Sequence[Any], fields: Sequence[str], path: Path) -> None:
    """Dataclass ``items`` as CSV, one line each, full precision."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(fields)
        for it in items:
            w.writerow([_cell(getattr(it, f)) for f in fields])


def _km(m: float) -> str:
    return "—" if not math.isfinite(m) else f"{m / 1000:.3f}" if m < 1e5 else f"{m / 1000:.1f}"


def _p(v: float | None) -> str:
    return "—" if v is None else f"{v:.3g}"


def reference_table(refs: Sequence[CaseReference]) -> str:
    """The lower bounds and reference routes as a Markdown table."""
    lines = [
        "| Case | Straight km | Lower bound km | Reference km | Ratio | Feasible "
        "| Dense ref. km | Dense feasible | Attempts | s |",
        "|" + "---|" * 10,
    ]
    for r in refs:
        feas = "yes" if r.reference_feasible else f"**no** ({r.note})"
        lines.append(
            f"| {r.case} | {_km(r.straight)} | {_km(r.bound)} | {_km(r.reference_length)} "
            f"| {r.reference_length / r.bound:.4f} | {feas} | {_km(r.dense_length)} "
            f"| {'yes' if r.dense_feasible else 'no'} | {r.attempts} | {r.seconds:.2f} |"
        )
    return "\n".join(lines) + "\n"


def results_table(rows: Sequence[Row]) -> str:
    """The per-algorithm results as a Markdown table."""
    lines = [
        "| Case | Warm start | Algorithm | Feasible | Obj. feasible | Median km "
        "| Ratio median (min to max) | Ratio median, feasible | Median cost "
        "| Max terrain deficit m | s/run | p cost | p length | Q below seed % "
        "| Height cost below seed % |",
        "|" + "---|" * 15,
    ]
    for r in rows:
        rf = "—" if math.isnan(r.median_ratio_feasible) else f"{r.median_ratio_feasible:.4f}"
        gains = " | ".join(
            "—" if math.isnan(g) else f"{g:.3g}" for g in (r.median_q_gain, r.median_height_gain)
        )
        lines.append(
            f"| {r.case} | {r.warm_start} | {r.algorithm} | {r.feasible}/{r.runs} "
            f"| {r.objective_feasible}/{r.runs} | {_km(r.median_length)} "
            f"| {r.median_ratio:.4f} ({r.min_ratio:.4f} to {r.max_ratio:.4f}) | {rf} "
            f"| {r.median_cost:.6g} | {r.max_terrain_deficit:.3g} | {r.median_seconds:.2f} "
            f"| {_p(r.p_cost)} | {_p(r.p_length)} | {gains} |"
        )
    return "\n".join(lines) + "\n"


def target_table(rows: Sequence[Row]) -> str:
    """Whether warm-started OLTC-MFO meets the target on each case."""
    lines = [
        "| Case | Feasible | Obj. feasible | Median ratio "
        f"| Within {100 * (TARGET_RATIO - 1):.0f} % and all feasible |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        if r.algorithm != REFERENCE_ALGORITHM or r.warm_start != "reference":
            continue
        lines.append(
            f"| {r.case} | {r.feasible}/{r.runs} | {r.objective_feasible}/{r.runs} "
            f"| {r.median_ratio:.4f} "
            f"| {'yes' if r.meets_target else '**no**'} |"
        )
    return "\n".join(lines) + "\n"
