"""Replanning a running mission: from where every UAV is at ``at_s`` to its goal.

:func:`replan_mission` turns a plan (its mission and each UAV's timed route,
as :func:`planner_core.outputs.plan_reader.replan_from_plan` reads them from
its GeoJSON) and a :class:`ReplanRequest` (the time, the threats added or
removed by name, optionally each UAV's actual position) into a new mission
document:

- each UAV that has not arrived starts where the parent plan has it at
  ``at_s`` (or at the given position) and keeps its goal; what it flew is
  taken off its range (``max_range_m - 2 * flown``, the same constraint
  ``2 * length <= max_range_m`` over the whole flight); UAVs already at their
  goal are left out (a note says so);
- the threats are the parent's (each with its name) minus the removed ones
  plus the added ones;
- the coordination keeps the parent's arrival times: a ``time_on_target`` at
  the first of them on the new clock (``t = 0`` at the parent's ``at_s``) with
  each UAV's ``arrival_offset_s`` after it; ``replan.fallback`` is the
  parent's own pattern, used when those times are no longer reachable
  (:func:`planner_core.pipeline.mission.coordinate_plan` says so). An airborne
  UAV cannot wait at its position, so departure delays are allowed only when
  the parent allowed them and no UAV has left yet;
- ``replan.routes[i].remaining`` is what is left of the parent route.

:func:`plan_route` plans one UAV of such a mission: the remaining route is
kept when it still meets every constraint; when it meets a new threat, only
the section from the vertex before its first conflict to the vertex after its
last one is planned again (the rest is kept; a wider section when the joints
break a constraint); when that fails too, the whole remainder is planned
again. A section is planned by the guide planner
(:mod:`planner_core.search.guide`: feasible by construction, in a fraction of
a second, what an aircraft in flight needs), by the mission's optimizer when
the guide finds no route. Without a ``replan`` member it is
:func:`planner_core.pipeline.uav.plan_uav`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np
from pydantic import ValidationError

from planner_core.errors import InputError
from planner_core.fleet.separation import Trajectory, cumulative_lengths
from planner_core.model.mission import (
    CoordinationSettings,
    Mission,
    Replan,
    ReplanRequest,
    ReplanRoute,
    validation_errors,
)
from planner_core.pipeline.uav import PlannedRoute, ProgressCallback, plan_uav
from planner_core.problem.objective import CLEARANCE_TOLERANCE_M, feasibility_report
from planner_core.problem.scenario import Scenario, build_scenario

__all__ = ["plan_route", "replan_mission"]

#: Vertices of margin on either side of a replanned section, tried in turn (room to turn).
SECTION_MARGINS = (1, 3)
#: A section's end is put this far (m) above the lowest allowed altitude.
FLOOR_MARGIN_M = 1e-6
#: Positions closer than this (m) to a vertex are that vertex.
SAME_POINT_M = 1e-6


def _threats(parent: Mission, request: ReplanRequest) -> list[Any]:
    """The parent's threats, each with its name, without the removed ones, plus the added."""
    # every threat's name, line-of-sight ones included (build_threats leaves those out)
    names = [t.name or f"{t.kind}{i + 1}" for i, t in enumerate(parent.threats)]
    gone = set(request.remove_threats)
    for i, name in enumerate(request.remove_threats):
        if name not in names:
            known = ", ".join(names) or "none"
            raise InputError(
                f"remove_threats[{i}]", f"no threat named {name!r} in the parent (it has {known})"
            )
    kept = [t.model_copy(update={"name": n}) for t, n in zip(parent.threats, names, strict=True)]
    kept = [t for t in kept if t.name not in gone]
    taken = {t.name for t in kept}
    for j, t in enumerate(request.add_threats):
        name = t.name or f"added{j + 1}"
        if name in taken:
            raise InputError(f"add_threats[{j}].name", f"{name!r} is already a threat's name")
        taken.add(name)
        kept.append(t.model_copy(update={"name": name}))
    return kept


def _remaining(w: np.ndarray, flown_m: float, position: np.ndarray) -> np.ndarray:
    """``position`` followed by the vertices of ``w`` beyond ``flown_m`` metres."""
    cum = cumulative_lengths(w)
    after = w[cum > flown_m + SAME_POINT_M]
    if after.shape[0] and np.linalg.norm(after[0] - position) <= SAME_POINT_M:
        after = after[1:]
    return np.vstack([position[None, :], after])


def _fallback(parent: Mission, uav_ids: list[str], at_s: float) -> CoordinationSettings:
    """The parent's coordination on the new clock, for the UAVs still flying."""
    c = parent.coordination
    upd: dict[str, Any] = {}
    if c.mode == "sequential_arrival" and c.order is not None:
        upd["order"] = [u for u in c.order if u in uav_ids]
    if c.mode == "time_on_target":
        if c.arrival_window_s is not None and c.arrival_window_s[1] > at_s:
            a, b = c.arrival_window_s
            upd["arrival_window_s"] = (max(a - at_s, 0.0), b - at_s)
        else:  # the target time is past or fixed: the earliest common arrival instead
            upd.update(mode="simultaneous_arrival", arrival_window_s=None, arrival_s=None)
    return CoordinationSettings.model_validate({**c.model_dump(), **upd})


def replan_mission(
    pm: Mission,
    flights: Mapping[str, Trajectory | None],
    request: ReplanRequest,
    parent: str,
) -> Mission:
    """The mission that replans the parent mission ``pm`` from ``request.at_s`` on.

    Parameters
    ----------
    pm : Mission
        The parent mission document.
    flights : mapping of UAV id to Trajectory or None
        Each UAV's route as the parent plan flies it (None: the plan has no
        schedule for it; its position must then be given).
    request : ReplanRequest
    parent : str
        What the new mission names as its parent (a mission id, a file name).

    Raises
    ------
    InputError
        Naming ``at_s``, ``positions.<id>``, ``remove_threats[i]`` or
        ``add_threats[j]`` when the replan cannot be made (every UAV has
        arrived, the parent plan has no schedule to place a UAV, an unknown
        UAV or threat, a UAV whose range is spent).
    """
    at = float(request.at_s)
    ids = {u.id for u in pm.uavs}
    for uid in request.positions:
        if uid not in ids:
            raise InputError(f"positions.{uid}", "no UAV of that id in the parent mission")
    uavs, left, notes, arrivals = [], [], [], {}
    airborne = False
    for u in pm.uavs:
        if u.id not in flights:
            raise InputError("plan", f"has no route for {u.id}")
        traj = flights[u.id]
        given = request.positions.get(u.id)
        flown = 0.0
        if traj is None and given is None:
            raise InputError(
                f"positions.{u.id}",
                "the parent plan has no schedule (its coordination was infeasible), so "
                "where the UAV is at at_s must be given",
            )
        if traj is not None:
            if at >= traj.arrival_s - 1e-9 and given is None:
                notes.append(f"{u.id} reached its goal at {traj.arrival_s:.1f} s: not replanned")
                continue
            flown = float(np.clip(traj.speed_mps * (at - traj.departure_s), 0.0, traj.length_m))
            airborne |= at > traj.departure_s
            arrivals[u.id] = traj.arrival_s
        if given is not None:
            start = np.array(given, dtype=float)
            remaining = None
            notes.append(f"{u.id} starts at its reported position; its route is planned anew")
        else:
            assert traj is not None
            start = traj.position_at(at)
            remaining = _remaining(traj.waypoints, flown, start)
        budget = u.max_range_m - 2.0 * flown
        if budget <= 0:
            raise InputError(
                "at_s",
                f"{u.id} has flown {flown:.0f} m by {at:.1f} s, its whole range "
                f"({u.max_range_m:.0f} m = 2 x {u.max_range_m / 2:.0f} m)",
            )
        uavs.append(
            u.model_copy(
                update={
                    "start": tuple(float(v) for v in start),
                    "max_range_m": budget,
                    "arrival_offset_s": 0.0,
                }
            )
        )
        left.append(
            ReplanRoute(
                id=u.id,
                remaining=None if remaining is None else [tuple(p) for p in remaining.tolist()],
            )
        )
    if not uavs:
        raise InputError("at_s", f"every UAV has reached its goal by {at:.1f} s: nothing to replan")
    coordination, fallback = _coordination(pm, uavs, arrivals, at, airborne, notes)
    parent_offsets = {u.id: u.arrival_offset_s for u in pm.uavs if u.arrival_offset_s}
    if fallback is not None:  # keeping the parent's arrivals: each UAV's after the first
        first = min(arrivals.values())
        uavs = [
            u.model_copy(update={"arrival_offset_s": round(arrivals[u.id] - first, 3)})
            for u in uavs
        ]
    else:
        uavs = [
            u.model_copy(update={"arrival_offset_s": parent_offsets.get(u.id, 0.0)}) for u in uavs
        ]
    threats = _threats(pm, request)
    try:
        return Mission(
            name=pm.name[:180] + f" @{at:.0f}s"[:20],
            crs=pm.crs,
            origin=pm.origin,
            dem=pm.dem,
            threats=threats,
            uavs=uavs,
            planner=pm.planner,
            coordination=coordination,
            replan=Replan(
                parent=parent,
                at_s=at,
                routes=left,
                fallback=fallback,
                fallback_offsets_s={k: v for k, v in parent_offsets.items() if k in arrivals},
                notes=notes,
            ),
        )
    except ValidationError as exc:  # e.g. a start now above the ceiling after a climb
        first = validation_errors(exc)[0]
        raise InputError(first["field"], first["reason"]) from None


def _coordination(
    pm: Mission,
    uavs: list[Any],
    arrivals: dict[str, float],
    at: float,
    airborne: bool,
    notes: list[str],
) -> tuple[CoordinationSettings, CoordinationSettings | None]:
    """The new mission's coordination (the parent's arrivals kept) and its fallback."""
    c = pm.coordination
    if c.mode == "none":
        return c, None
    ids = [u.id for u in uavs]
    allow = c.allow_departure_delay and not airborne
    if c.allow_departure_delay and airborne:
        notes.append("departure delays are off: the UAVs are airborne and cannot wait")
    fallback = _fallback(pm, ids, at).model_copy(update={"allow_departure_delay": allow})
    if set(arrivals) != set(ids):  # a UAV placed by hand: no parent time to keep for it
        notes.append("the UAVs are coordinated anew by the parent's pattern")
        return fallback, None
    first = min(arrivals.values())
    keep = CoordinationSettings(
        mode="time_on_target",
        allow_departure_delay=allow,
        min_separation_m=c.min_separation_m,
        arrival_s=max(first - at, 1e-6),
    )
    return keep, fallback


def _section_bounds(w: np.ndarray, scenario: Scenario, margin: int) -> tuple[int, int] | None:
    """Vertices ``(a, b)`` around every segment of ``w`` that a threat rules out (None: none).

    A segment is ruled out when it meets a sphere, a cylinder or a zone, or when a
    line-of-sight radar sees it (as the feasibility report would say of it alone).
    """
    bad = np.zeros(w.shape[0] - 1, dtype=bool)
    if len(scenario.threats):
        clear = scenario.threats.clearance(w[:-1], w[1:])  # (n_seg, T)
        bad |= (clear < -CLEARANCE_TOLERANCE_M).any(axis=1)
    if scenario.sight is not None and len(scenario.sight):
        bad |= scenario.sight.seen_segments(w)
    hits = np.flatnonzero(bad)
    if hits.size == 0:
        return None
    a = max(0, int(hits[0]) - margin)
    b = min(w.shape[0] - 1, int(hits[-1]) + 1 + margin)
    return a, b


def _onto_floor(p: np.ndarray, scenario: Scenario, min_agl_m: float) -> np.ndarray:
    """``p`` raised onto ``min_agl_m`` above the ground when it is below by less than a metre."""
    ground = float(scenario.terrain.elevation(np.array(p[0]), np.array(p[1]), out_of_map="clip"))
    floor = ground + min_agl_m + FLOOR_MARGIN_M
    if p[2] < floor <= p[2] + 1.0:
        return np.array([p[0], p[1], floor])
    return np.asarray(p, dtype=float)


def _between(
    scenario: Scenario,
    uav_id: str,
    start: np.ndarray,
    goal: np.ndarray,
    kept_m: float,
    seed: int,
    kw: dict[str, Any],
) -> PlannedRoute | None:
    """A route ``start -> goal`` for the UAV, on the same terrain and threats (None: no problem).

    The guide planner's (feasible by construction, fast:
    :mod:`planner_core.search.guide`) when it finds one, else the mission's
    optimizer's. ``kept_m`` of the route is flown elsewhere: the range left is
    ``max_range_m - 2 * kept_m``. An end a hair below ``min_agl_m`` (a vertex
    the optimizer put on the limit) is raised onto it; one that cannot be a
    start or goal at all (inside a threat) gives None.
    """
    from planner_core.search.guide import GuideRoute, plan_guide

    up = scenario.uav(uav_id)
    u, m = up.uav, scenario.mission
    start, goal = (_onto_floor(p, scenario, u.min_agl_m) for p in (start, goal))
    frac = float(np.linalg.norm(goal[:2] - start[:2])) / max(
        float(np.linalg.norm(np.array(u.goal[:2]) - np.array(u.start[:2]))), 1.0
    )
    d = max(3, min(m.planner.waypoints, math.ceil(m.planner.waypoints * frac)))
    sub = m.model_copy(
        update={
            "uavs": [
                u.model_copy(
                    update={
                        "start": tuple(float(v) for v in start),
                        "goal": tuple(float(v) for v in goal),
                        "max_range_m": max(u.max_range_m - 2.0 * kept_m, 1.0),
                        "arrival_offset_s": 0.0,
                    }
                )
            ],
            "planner": m.planner.model_copy(update={"waypoints": d}),
            "coordination": CoordinationSettings(mode="none"),
            "replan": None,
        }
    )
    try:
        sub_sc = build_scenario(Mission.model_validate(sub.model_dump()), terrain=scenario.terrain)
    except InputError:
        return None
    g = plan_guide(sub_sc.uavs[0])
    if isinstance(g, GuideRoute):
        return PlannedRoute(
            uav_id=uav_id,
            waypoints=np.asarray(g.waypoints, dtype=float),
            x=np.zeros(0),
            cost=0.0,
            report=g.report,
            algorithm="guide",
            seed=seed,
            iterations=0,
            evaluations=0,
            seconds=g.seconds,
            history=np.zeros(0),
            extra={"guide": g.method},
        )
    return plan_uav(sub_sc, uav_id, seed, **kw)


def plan_route(
    scenario: Scenario,
    uav_id: str,
    seed: int,
    *,
    algorithm: str | None = None,
    iterations: int | None = None,
    population: int | None = None,
    progress: ProgressCallback | None = None,
) -> PlannedRoute:
    """Plan one UAV of ``scenario``: :func:`plan_uav`, or keep and repair a replan's remainder.

    For a replan: the remainder when it still holds; else the section around
    what meets a threat (one vertex of margin, then three) planned again by
    :func:`_between` and joined to the kept parts, when the joined route
    holds; else the whole remainder planned again. ``seconds`` counts every try.
    """
    kw: dict[str, Any] = {
        "algorithm": algorithm,
        "iterations": iterations,
        "population": population,
        "progress": progress,
    }
    info = scenario.mission.replan
    left = None if info is None else next((r for r in info.routes if r.id == uav_id), None)
    if left is None or left.remaining is None:
        route = plan_uav(scenario, uav_id, seed, **kw)
        if info is None:
            return route
        return replace(route, extra=dict(route.extra, replan="whole"))
    up = scenario.uav(uav_id)
    limits = up.problem.limits
    w = np.array(left.remaining, dtype=float)
    t0 = time.perf_counter()
    report = feasibility_report(w, scenario.terrain, scenario.threats, limits, sight=scenario.sight)
    if report.feasible:
        return PlannedRoute(
            uav_id=uav_id,
            waypoints=w,
            x=np.zeros(0),
            cost=0.0,
            report=report,
            algorithm="kept",
            seed=seed,
            iterations=0,
            evaluations=0,
            seconds=time.perf_counter() - t0,
            history=np.zeros(0),
            extra={"replan": "kept"},
        )
    cum = cumulative_lengths(w)
    tried: set[tuple[int, int]] = set()
    for margin in SECTION_MARGINS:
        bounds = _section_bounds(w, scenario, margin)
        if bounds is None or bounds == (0, w.shape[0] - 1) or bounds in tried:
            continue
        tried.add(bounds)
        a, b = bounds
        part = _between(scenario, uav_id, w[a], w[b], float(cum[-1] - (cum[b] - cum[a])), seed, kw)
        if part is None:
            continue
        joined = np.vstack([w[:a], part.waypoints, w[b + 1 :]])
        rep = feasibility_report(
            joined, scenario.terrain, scenario.threats, limits, sight=scenario.sight
        )
        if rep.feasible:
            extra = dict(
                part.extra, replan="section", section_m=[round(cum[a], 1), round(cum[b], 1)]
            )
            return replace(
                part, waypoints=joined, report=rep, extra=extra, seconds=time.perf_counter() - t0
            )
    whole = _between(scenario, uav_id, w[0], w[-1], 0.0, seed, kw)
    if whole is None:  # the mission's own start and goal: already checked, so never
        whole = plan_uav(scenario, uav_id, seed, **kw)
    return replace(whole, extra=dict(whole.extra, replan="whole"), seconds=time.perf_counter() - t0)
