"""Plan one UAV's route: the guide, its refinement (or the paper's axis run), and the report.

This is what the CLI's worker processes and the service's rq jobs call, one UAV
at a time, so that UAVs are planned in parallel. Two pipelines, chosen by
``planner.encoding``:

- ``"guide"`` (the default): the 3-D guide planner
  (:func:`planner_core.search.guide.plan_guide`) finds a route that meets every
  hard constraint by construction; the optimizer then refines it in the guide
  encoding (:class:`planner_core.problem.guide_encoding.GuideEncoding`), seeded
  with the guide itself (``x = 0``) and with the cheapest feasible altitude
  profile along the guide's track (:func:`planner_core.problem.altitude_dp.lowest_profile`,
  a dynamic programme: most of what the refinement used to gain over the guide
  was height cost, which took it 1000 iterations), and stops at a stall (``planner.termination``:
  by default when the best feasible cost improved by at most 0.1 % over the
  last 100 iterations), at ``planner.iterations`` or at ``planner.time_limit_s``;
  the run's best route then gets the cheapest profile over its own track when
  that is better (``refinement.polished``). The route kept is the better of the refined route
  and the guide: feasible before infeasible, then lower cost, the guide on a
  tie, so it is never worse than the guide. When the guide planner proves that
  no route exists at its resolution (:class:`~planner_core.search.guide.NoGuide`),
  the UAV is planned as with ``"axis"`` and the route carries the guide's
  statement (``PlannedRoute.infeasibility``) unless it happens to be feasible
  (that run stops at a stall too, unless ``planner.termination`` says otherwise:
  while its best is infeasible, when the best's violation stops falling);
  when the guide planner has a route that fails only the range or the ceiling
  (``NoGuide.route``), the refinement starts from it instead: it may bring it
  within the range, or else it is the plan that fails only that limit.
- ``"axis"``: the paper's encoding and algorithm, every iteration (with
  ``planner.warm_start = "reference"``, the first moth is the reference
  planner's route, and the run stops at a stall like the refinement).

One mechanism decides when an optimizer run ends: termination objects
(:mod:`planner_core.search.optimizers.termination`), built by
:func:`termination_for` from the caller's progress callback (an external stop:
the worker's cancellation), ``planner.time_limit_s`` and ``planner.termination``;
``PlannedRoute.stopped_by`` names the one that ended it.

Every infeasible route carries a statement (:mod:`planner_core.pipeline.statement`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any

import numpy as np

from planner_core.model.mission import ConstraintSettings, PlannerSettings
from planner_core.pipeline.statement import guide_statement, report_statement
from planner_core.problem.altitude_dp import lowest_profile
from planner_core.problem.guide_encoding import GuideEncoding
from planner_core.problem.objective import FeasibilityReport, RouteProblem
from planner_core.problem.scenario import Scenario, UavProblem
from planner_core.search.optimizers import make_optimizer
from planner_core.search.optimizers.base import Objective, Optimizer, OptimizeResult, Progress
from planner_core.search.optimizers.ranking import (
    CostRanking,
    EpsilonLevel,
    FeasibilityRanking,
    Ranking,
)
from planner_core.search.optimizers.termination import (
    RAN_ALL_ITERATIONS,
    AnyOf,
    ExternalStop,
    Stall,
    Termination,
    TimeLimit,
)

ProgressCallback = Callable[[str, Progress], bool | None]

#: ``stopped_by`` values that end a run before it is done: the route is the best so far.
EARLY_STOPS = (ExternalStop.name, TimeLimit.name)


@dataclass(frozen=True)
class PlannedRoute:
    """The planned route of one UAV.

    ``x`` is the decision vector in ``encoding`` (``"guide"``: the guide encoding's
    offsets and altitude changes, zero for the guide itself; ``"axis"``: the
    paper's). ``method`` says how the route was made: ``"guide+<algorithm>"``
    (the refined guide), ``"guide"`` (the guide, the refinement found nothing
    better) or ``"<algorithm>"`` (the axis encoding). ``guide`` describes the guide
    planner's answer (``found``, ``method``, ``seconds``, its ``length_m`` and
    ``cost``, or the statement of why there is none); ``refinement`` what the
    optimizer gained over the guide (``improvement`` in cost, ``relative``,
    ``stalled``). ``infeasibility`` is None for a feasible route, else the
    statement of which constraint cannot be met and why
    (:mod:`planner_core.pipeline.statement`). ``stopped_by`` names the
    termination criterion that ended the optimizer's run (``"max_iterations"``,
    ``"stall"``, ``"time_limit"`` or ``"external_stop"``); ``stopped`` is True
    when that was an early stop (the time limit or the caller's).
    """

    uav_id: str
    waypoints: np.ndarray  # (D + 2, 3)
    x: np.ndarray  # (2 * D,) the decision vector
    cost: float
    report: FeasibilityReport
    algorithm: str
    seed: int
    iterations: int
    evaluations: int
    seconds: float
    history: np.ndarray  # (iterations,) best cost after each iteration
    stopped: bool = False
    extra: dict[str, Any] = field(default_factory=dict)
    encoding: str = "axis"
    method: str = ""
    guide: dict[str, Any] | None = None
    refinement: dict[str, Any] | None = None
    infeasibility: dict[str, Any] | None = None
    stopped_by: str = RAN_ALL_ITERATIONS

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (the worker stores this; ``from_dict`` reads it back)."""
        return {
            "uav_id": self.uav_id,
            "waypoints": self.waypoints.tolist(),
            "x": self.x.tolist(),
            "cost": self.cost,
            "report": self.report.to_dict(),
            "algorithm": self.algorithm,
            "seed": self.seed,
            "iterations": self.iterations,
            "evaluations": self.evaluations,
            "seconds": self.seconds,
            "history": self.history.tolist(),
            "stopped": self.stopped,
            "extra": self.extra,
            "encoding": self.encoding,
            "method": self.method or self.algorithm,
            "guide": self.guide,
            "refinement": self.refinement,
            "infeasibility": self.infeasibility,
            "stopped_by": self.stopped_by,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PlannedRoute:
        from planner_core.problem.objective import ConstraintCheck
        from planner_core.problem.sight import Exposure

        rep = dict(d["report"])
        rep.pop("violated", None)
        rep["checks"] = tuple(ConstraintCheck(**c) for c in rep["checks"])
        rep["exposure"] = tuple(Exposure(**e) for e in rep.get("exposure", ()))
        return cls(
            uav_id=d["uav_id"],
            waypoints=np.asarray(d["waypoints"], dtype=float),
            x=np.asarray(d["x"], dtype=float),
            cost=float(d["cost"]),
            report=FeasibilityReport(**rep),
            algorithm=d["algorithm"],
            seed=int(d["seed"]),
            iterations=int(d["iterations"]),
            evaluations=int(d["evaluations"]),
            seconds=float(d["seconds"]),
            history=np.asarray(d["history"], dtype=float),
            stopped=bool(d.get("stopped", False)),
            extra=dict(d.get("extra", {})),
            encoding=str(d.get("encoding", "axis")),
            method=str(d.get("method") or d["algorithm"]),
            guide=d.get("guide"),
            refinement=d.get("refinement"),
            infeasibility=d.get("infeasibility"),
            stopped_by=str(d.get("stopped_by", RAN_ALL_ITERATIONS)),
        )


def mission_seed(scenario: Scenario) -> int:
    """The mission's seed, or a fresh one drawn from the OS when it gives none."""
    seed = scenario.mission.planner.seed
    if seed is None:
        seed = int(np.random.SeedSequence().generate_state(1)[0])
    return seed


def uav_rng(seed: int, index: int) -> np.random.Generator:
    """The random stream of UAV ``index``: independent of how UAVs are spread over workers."""
    return np.random.default_rng(np.random.SeedSequence([seed, index]))


#: Key of the geometric initial population's stream (apart from the optimizer's).
_INITIAL_KEY = 0x1417


def constraint_handling(
    problem: RouteProblem, settings: ConstraintSettings, threat_measure: str = "chord"
) -> tuple[Objective, Ranking]:
    """The objective the optimizer sees and the ranking it compares solutions with.

    ``"penalty"``: the penalized cost ``Q`` (eq. 8), compared by cost (the paper
    with ``penalty_mode="count"``). ``"feasibility"``: ``(mu1*loss_hc + mu2*loss_gd,
    total violation)`` under Deb's rules, with the epsilon level if given; the
    threats measured by ``settings.threat_measure``, or ``threat_measure`` (the
    pipeline's choice) when that is None.
    """
    if settings.mode == "penalty":
        return problem, CostRanking()
    eps = settings.epsilon
    level = None if eps is None else EpsilonLevel(eps.quantile, eps.fraction, eps.exponent)
    measure = settings.threat_measure or threat_measure
    objective: Objective = problem.constrained
    if measure == "chord_depth":
        objective = partial(problem.constrained, threat_depth=True)
    return objective, FeasibilityRanking(level)


def termination_for(
    uav_id: str,
    progress: ProgressCallback | None,
    deadline: float | None,
    settings: PlannerSettings,
    warm_started: bool,
) -> Termination | None:
    """When this UAV's optimizer run ends before ``planner.iterations``, in the order asked.

    The caller's ``progress(uav_id, p)`` returning True (an external stop), the
    wall clock reaching ``deadline`` (``planner.time_limit_s`` from the start of
    the UAV's planning), and the stall rule of ``planner.termination`` (by
    default only for a ``warm_started`` run). None: every iteration runs.
    """
    criteria: list[Termination] = []
    if progress is not None:
        criteria.append(ExternalStop(lambda p: progress(uav_id, p)))
    if deadline is not None:
        criteria.append(TimeLimit(deadline=deadline))
    rule = settings.termination
    if rule.stall_on(warm_started):
        criteria.append(Stall(rule.window, rule.tolerance))
    return AnyOf(*criteria) if criteria else None


def _axis_route(
    up: UavProblem,
    optimizer: Optimizer[Any],
    objective: Objective,
    rng: np.random.Generator,
    settings: PlannerSettings,
    seed: int,
    termination: Termination | None,
) -> dict[str, Any]:
    """The paper's pipeline: the optimizer in the axis encoding (optionally initialized)."""
    initial = None
    if settings.initialization == "geometric":
        from planner_core.problem.initial import geometric_population

        stream = np.random.default_rng(np.random.SeedSequence([seed, up.index, _INITIAL_KEY]))
        p = up.problem
        initial = geometric_population(
            up.encoding, p.terrain, p.limits, optimizer.params.population, stream
        )
    if settings.warm_start == "reference":  # seconds include the reference planner
        from planner_core.search.reference import warm_start_seeds

        seeds = warm_start_seeds(up)
        initial = seeds if initial is None else np.concatenate([seeds, initial[len(seeds) :]])
    result = optimizer.minimize(
        objective,
        up.encoding.lower,
        up.encoding.upper,
        rng,
        initial=initial,
        termination=termination,
    )
    return {
        "waypoints": up.encoding.decode(result.x),
        "x": np.asarray(result.x, dtype=float),
        "cost": float(result.cost),
        "report": up.problem.report(result.x),
        "result": result,
        "encoding": "axis",
        "method": optimizer.name,
    }


def guide_encoding(up: UavProblem, guide: np.ndarray, waypoints: int) -> GuideEncoding:
    """The guide encoding of a guide route, with the UAV's map and altitude range."""
    axis = up.encoding
    return GuideEncoding(guide, waypoints, axis.map_bounds, axis.altitude_bounds, axis.ground)


def _cost(objective: Objective, x: np.ndarray) -> float:
    """The cost the optimizer sees of one vector (the first part of a ``(cost, violation)``)."""
    out = objective(x[None])
    return float((out[0] if isinstance(out, tuple) else out)[0])


def _polished(
    problem: RouteProblem, objective: Objective, result: OptimizeResult
) -> tuple[OptimizeResult, bool]:
    """The run's best route with the cheapest profile over its track, if that is better.

    The optimizer moves the stations sideways and up and down together; the
    dynamic programme of :func:`~planner_core.problem.altitude_dp.lowest_profile`
    then gives the track its cheapest feasible altitudes (its own among them).
    Kept only when feasible and cheaper than the run's best (or that is infeasible).
    """
    x = lowest_profile(problem, result.x)
    if x is None or not problem.report(x).feasible:
        return result, False
    cost = _cost(objective, x)
    if result.violation == 0.0 and cost >= result.cost:
        return result, False
    return replace(result, x=x, cost=cost, violation=0.0), True


def _refined_route(
    up: UavProblem,
    guide: np.ndarray,
    settings: PlannerSettings,
    optimizer: Optimizer[Any],
    rng: np.random.Generator,
    termination: Termination | None,
) -> dict[str, Any]:
    """The optimizer in the guide encoding, seeded with the guide and its lowest profile.

    Returns the better of the (polished) refined route and the guide.
    """
    enc = guide_encoding(up, guide, settings.waypoints)
    p = up.problem
    problem = RouteProblem(enc, p.terrain, p.threats, p.limits, p.weights, p.sight)
    objective, _ = constraint_handling(problem, settings.resolved_constraints())
    zero = np.zeros(enc.n_var)
    low = lowest_profile(problem)
    seeds = zero[None] if low is None else np.stack([low, zero])
    result = optimizer.minimize(
        objective, enc.lower, enc.upper, rng, initial=seeds, termination=termination
    )
    result, polished = _polished(problem, objective, result)
    guide_cost = _cost(objective, zero)
    guide_report = problem.report(zero)
    refined_report = problem.report(result.x)
    refined_better = (not refined_report.feasible, float(result.cost)) < (
        not guide_report.feasible,
        guide_cost,
    )
    x = np.asarray(result.x, dtype=float) if refined_better else zero
    gain = guide_cost - float(result.cost) if refined_better else 0.0
    return {
        "waypoints": enc.decode(x),
        "x": x,
        "cost": float(result.cost) if refined_better else guide_cost,
        "report": refined_report if refined_better else guide_report,
        "result": result,
        "encoding": "guide",
        "method": f"guide+{optimizer.name}" if refined_better else "guide",
        "guide_cost": guide_cost,
        "guide_report": guide_report,
        "improvement": gain,
        "profile_seed": low is not None,
        "polished": polished,
    }


def _refinement_info(run: dict[str, Any]) -> dict[str, Any]:
    """What the refinement gained over the guide (``PlannedRoute.refinement``)."""
    return {
        "improvement": run["improvement"],
        "relative": run["improvement"] / abs(run["guide_cost"]) if run["guide_cost"] else 0.0,
        "kept": "refined" if run["method"] != "guide" else "guide",
        "stalled": run["result"].stopped_by == Stall.name,
        "profile_seed": run["profile_seed"],
        "polished": run["polished"],
    }


def plan_uav(
    scenario: Scenario,
    uav_id: str,
    seed: int,
    *,
    algorithm: str | None = None,
    iterations: int | None = None,
    population: int | None = None,
    progress: ProgressCallback | None = None,
) -> PlannedRoute:
    """Plan one UAV of a scenario (the pipelines are in the module docstring).

    ``progress(uav_id, Progress)`` is called every iteration; returning True stops
    the run early (the best route so far is returned, marked ``stopped`` and
    ``stopped_by="external_stop"``). The mission's ``planner.time_limit_s`` (wall
    clock, the guide planner or the reference warm start included) stops it the
    same way (``"time_limit"``); ``planner.termination``'s stall rule ends it
    normally (``"stall"``).
    """
    up: UavProblem = scenario.uav(uav_id)
    settings = scenario.mission.planner
    name = algorithm or settings.algorithm
    params: dict[str, Any] = dict(settings.params)
    params["population"] = population or settings.population
    params["iterations"] = iterations or settings.iterations
    measure = "chord" if settings.encoding == "guide" else "chord_depth"
    objective, ranking = constraint_handling(up.problem, settings.resolved_constraints(), measure)
    optimizer = make_optimizer(name, ranking=ranking, **params)
    rng = uav_rng(seed, up.index)

    t0 = time.perf_counter()
    deadline = t0 + settings.time_limit_s if settings.time_limit_s is not None else None
    guide_info: dict[str, Any] | None = None
    refinement: dict[str, Any] | None = None
    proof: dict[str, Any] | None = None
    run: dict[str, Any] | None = None
    if settings.encoding == "guide":
        from planner_core.search.guide import NoGuide, plan_guide

        answer = plan_guide(up, deadline=deadline)
        if isinstance(answer, NoGuide):
            proof = guide_statement(answer.constraint, answer.statement, answer.details)
            guide_info = {"found": False, "seconds": time.perf_counter() - t0, **proof}
            if answer.route is not None:  # fails one limit only: refined from there
                stop = termination_for(uav_id, progress, deadline, settings, warm_started=True)
                run = _refined_route(up, answer.route, settings, optimizer, rng, stop)
                refinement = _refinement_info(run)
        else:
            stop = termination_for(uav_id, progress, deadline, settings, warm_started=True)
            run = _refined_route(up, answer.waypoints, settings, optimizer, rng, stop)
            guide_info = {
                "found": True,
                "method": answer.method,
                "seconds": float(answer.seconds),
                "length_m": run["guide_report"].length_m,
                "cost": run["guide_cost"],
                "feasible": run["guide_report"].feasible,
                "waypoints": len(answer.waypoints),
            }
            refinement = _refinement_info(run)
    if run is None:
        # after the guide's statement the axis run is a best effort: it stops at a stall
        warm = settings.warm_start == "reference" or proof is not None
        stop = termination_for(uav_id, progress, deadline, settings, warm_started=warm)
        run = _axis_route(up, optimizer, objective, rng, settings, seed, stop)
    seconds = time.perf_counter() - t0
    result = run["result"]
    report: FeasibilityReport = run["report"]
    infeasibility = None
    if not report.feasible:
        infeasibility = proof if proof is not None else report_statement(report)
    return PlannedRoute(
        uav_id=uav_id,
        waypoints=run["waypoints"],
        x=run["x"],
        cost=run["cost"],
        report=report,
        algorithm=name,
        seed=seed,
        iterations=int(result.iterations),
        evaluations=int(result.evaluations),
        seconds=seconds,
        history=np.asarray(result.history, dtype=float),
        stopped=result.stopped_by in EARLY_STOPS,
        stopped_by=result.stopped_by,
        encoding=run["encoding"],
        method=run["method"],
        guide=guide_info,
        refinement=refinement,
        infeasibility=infeasibility,
        extra={
            "constraints": settings.constraint_mode(),
            "violation": float(result.violation),
        },
    )
