"""Termination criteria: each by hand, combined, inside the optimizers, and in the pipeline."""

from __future__ import annotations

import copy
import json
import math
import time

import numpy as np
import pytest

from planner_core.errors import InputError, OptimizerError
from planner_core.model.mission import parse_mission
from planner_core.pipeline.uav import plan_uav
from planner_core.problem.scenario import build_scenario
from planner_core.search.optimizers import (
    AnyOf,
    ExternalStop,
    MaxIterations,
    Stall,
    TimeLimit,
    make_optimizer,
)
from planner_core.search.optimizers.base import Progress
from tests.conftest import SMALL_MISSION


def progress(i: int, cost: float, violation: float = 0.0) -> Progress:
    return Progress(i, cost, i, np.zeros(1), violation)


def sphere(x: np.ndarray) -> np.ndarray:
    return np.sum((x - 0.3) ** 2, axis=1)


LB, UB = -np.ones(4), np.ones(4)


# --------------------------------------------------------------------------- the criteria


def test_max_iterations() -> None:
    t = MaxIterations(3)
    assert [t.done(progress(i, 1.0)) for i in (1, 2, 3)] == [False, False, True]
    assert t.name == "max_iterations" and t.fired is t


def test_time_limit_from_start_or_at_a_deadline() -> None:
    t = TimeLimit(0.05)
    t.start()
    assert not t.done(progress(1, 1.0))
    time.sleep(0.06)
    assert t.done(progress(2, 1.0))
    assert TimeLimit(deadline=time.perf_counter() - 1.0).done(progress(1, 1.0))
    assert not TimeLimit(deadline=time.perf_counter() + 60.0).done(progress(1, 1.0))
    assert t.name == "time_limit"


def test_stall_hand_computed() -> None:
    stall = Stall(2, 0.01)
    stall.start()
    # 100 -> 98 -> 97.5: over the last 2 iterations the best fell 2.5 %: go on
    assert [stall.done(progress(i + 1, c)) for i, c in enumerate([100.0, 98.0, 97.5])] == [
        False,
        False,
        False,
    ]
    # 98 -> 97.5 -> 97.1: 0.92 % of 98 in 2 iterations, at most 1 %: stop
    assert stall.done(progress(4, 97.1))
    # start() forgets the run before
    stall.start()
    assert not stall.done(progress(1, 97.1))


def test_stall_follows_debs_order() -> None:
    stall = Stall(2, 0.01)
    stall.start()
    # infeasible, the cost rising as the violation falls (by half or more): never a stall
    assert not any(stall.done(progress(i, 10.0 + i, 1.0 / i)) for i in range(1, 6))
    # feasible from iteration 6 on: the window starts there
    answers = [stall.done(progress(i, 50.0)) for i in range(6, 9)]
    assert answers == [False, False, True]


def test_stall_of_an_infeasible_best_is_its_violation_stopping_to_fall() -> None:
    stall = Stall(2, 0.01)
    stall.start()
    # violations 4.0, 3.0, 2.9, 2.89, 2.88: over 2 iterations they fall by 27.5 %, 3.7 %, 0.69 %
    values = (4.0, 3.0, 2.9, 2.89, 2.88)
    costs = (9.0, 8.0, 7.0, 1.0, 20.0)  # the cost is ignored while infeasible
    answers = [
        stall.done(progress(i, c, v)) for i, (c, v) in enumerate(zip(costs, values, strict=True), 1)
    ]
    assert answers == [False, False, False, False, True]
    # a best that becomes feasible starts a new window, which needs K + 1 values
    stall.start()
    for i, v in enumerate((5.0, 5.0), 1):
        stall.done(progress(i, 9.0, v))
    assert [stall.done(progress(i, 9.0)) for i in (3, 4, 5)] == [False, False, True]
    # infinite violations (every route NaN) are never a stall
    stall.start()
    assert not any(stall.done(progress(i, math.inf, math.inf)) for i in range(1, 6))


def test_external_stop_and_any_of_report_what_fired() -> None:
    seen: list[int] = []

    def cancel(p: Progress) -> bool:
        seen.append(p.iteration)
        return p.iteration == 4

    both = ExternalStop(cancel) | MaxIterations(6)
    assert isinstance(both, AnyOf) and both.name == "any_of"
    both.start()
    assert [both.done(progress(i, 1.0)) for i in (1, 2, 3, 4)] == [False, False, False, True]
    assert both.fired.name == "external_stop" and seen == [1, 2, 3, 4]
    # flattened, asked in order: the first that says stop is the one reported
    three = AnyOf(both, Stall(1, 1.0))
    assert len(three.criteria) == 3
    three.start()
    assert three.fired is three  # nothing fired yet
    assert three.done(progress(5, 1.0)) is False  # cancel: 5 != 4; 5 < 6; stall: 1 value
    assert three.done(progress(6, 1.0)) and three.fired.name == "max_iterations"


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: MaxIterations(0), "max_iterations"),
        (lambda: MaxIterations(2.0), "max_iterations"),
        (lambda: TimeLimit(), "time_limit"),
        (lambda: TimeLimit(1.0, deadline=5.0), "time_limit"),
        (lambda: TimeLimit(-1.0), "time_limit"),
        (lambda: Stall(0, 0.1), "stall_iterations"),
        (lambda: Stall(5, -0.1), "stall_tol"),
        (lambda: Stall(5, float("nan")), "stall_tol"),
        (lambda: ExternalStop(3), "callback"),
        (lambda: AnyOf(), "termination"),
        (lambda: AnyOf(MaxIterations(2), 3), "termination"),
    ],
)
def test_bad_criteria_name_their_field(make, field: str) -> None:
    with pytest.raises(OptimizerError) as err:
        make()
    assert err.value.field == field


# --------------------------------------------------------------------------- in the optimizers


@pytest.mark.parametrize("name", ["mfo", "tcsa_mfo", "oltc_mfo"])
def test_an_optimizer_stops_where_a_criterion_says_and_reports_it(name: str) -> None:
    opt = make_optimizer(name, population=8, iterations=200)
    full = opt.minimize(sphere, LB, UB, np.random.default_rng(3))
    assert (full.stopped, full.stopped_by, full.iterations) == (False, "max_iterations", 200)
    five = opt.minimize(sphere, LB, UB, np.random.default_rng(3), termination=MaxIterations(5))
    assert (five.stopped, five.stopped_by, five.iterations) == (True, "max_iterations", 5)
    # stopping changes nothing before: the same draws, the same best costs
    np.testing.assert_array_equal(five.history, full.history[:5])
    stalled = opt.minimize(sphere, LB, UB, np.random.default_rng(3), termination=Stall(10, 1e-3))
    assert stalled.stopped_by == "stall" and 10 < stalled.iterations < 200
    h = stalled.history
    assert h[-11] - h[-1] <= 1e-3 * abs(h[-11])  # the rule held where it stopped
    # the callback is an external stop, asked after the termination
    cb = opt.minimize(
        sphere,
        LB,
        UB,
        np.random.default_rng(3),
        callback=lambda p: p.iteration == 7,
        termination=MaxIterations(50),
    )
    assert (cb.stopped_by, cb.iterations) == ("external_stop", 7)
    with pytest.raises(OptimizerError) as err:
        opt.minimize(sphere, LB, UB, np.random.default_rng(3), termination=5)  # type: ignore[arg-type]
    assert err.value.field == "termination"


# ------------------------------------------------------------------- the mission and the pipeline


def _mission(**planner: object) -> dict:
    doc = copy.deepcopy(SMALL_MISSION)
    doc["planner"].update(planner)
    return doc


@pytest.mark.parametrize(
    ("termination", "field"),
    [
        ({"stall_iterations": 0}, "planner.termination.stall_iterations"),
        ({"stall_tol": -1}, "planner.termination.stall_tol"),
        ({"stall_tol": 2}, "planner.termination.stall_tol"),
        ({"stall": "sometimes"}, "planner.termination.stall"),
        ({"window": 5}, "planner.termination.window"),
        ({"stall": False, "stall_tol": 0.01}, "planner.termination"),
    ],
)
def test_bad_termination_settings_name_the_field(termination: dict, field: str) -> None:
    with pytest.raises(InputError) as err:
        parse_mission(_mission(termination=termination))
    assert err.value.field == field
    if field == "planner.termination":
        assert "stall_tol is given but stall is false" in err.value.reason


def _route(**planner: object):
    return plan_uav(build_scenario(parse_mission(_mission(**planner))), "uav1", 2)


def test_the_papers_settings_run_every_iteration_unless_asked() -> None:
    paper = _route(encoding="axis", warm_start="none", iterations=300, population=10)
    assert (paper.iterations, paper.stopped_by, paper.stopped) == (300, "max_iterations", False)
    asked = _route(
        encoding="axis",
        iterations=300,
        population=10,
        termination={"stall_iterations": 20, "stall_tol": 0.01},
    )
    assert asked.stopped_by == "stall" and asked.iterations < 300 and not asked.stopped
    # the same random stream: the stalled run is the first part of the full one
    np.testing.assert_array_equal(asked.history, paper.history[: asked.iterations])


def test_warm_started_runs_stop_at_a_stall_by_default() -> None:
    guide = _route(iterations=5000, population=10)
    assert guide.encoding == "guide" and guide.stopped_by == "stall"
    assert 100 < guide.iterations < 5000 and guide.refinement["stalled"]
    reference = _route(encoding="axis", warm_start="reference", iterations=5000, population=10)
    assert reference.stopped_by == "stall" and reference.iterations < 5000
    every = _route(iterations=400, population=10, termination={"stall": False})
    assert (every.iterations, every.stopped_by) == (400, "max_iterations")
    assert not every.refinement["stalled"]


def test_time_limit_and_cancellation_are_early_stops() -> None:
    limited = _route(encoding="axis", iterations=1_000_000, population=10, time_limit_s=0.2)
    assert limited.stopped and limited.stopped_by == "time_limit"
    scenario = build_scenario(parse_mission(_mission(encoding="axis", population=10)))
    cancelled = plan_uav(scenario, "uav1", 2, progress=lambda uid, p: p.iteration >= 9)
    assert cancelled.stopped and (cancelled.stopped_by, cancelled.iterations) == (
        "external_stop",
        9,
    )
    back = type(cancelled).from_dict(json.loads(json.dumps(cancelled.to_dict())))
    assert back.stopped_by == "external_stop"


def test_the_geojson_route_says_what_stopped_it() -> None:
    from planner_core.outputs.geojson import plan_to_geojson
    from planner_core.pipeline.mission import plan_mission

    doc = _mission(iterations=3000, population=10)
    doc["coordination"] = {"mode": "none"}
    plan = plan_mission(parse_mission(doc), workers=1)
    (route,) = [f for f in plan_to_geojson(plan)["features"] if f["id"].startswith("route-")]
    assert route["properties"]["stopped_by"] == plan.routes[0].stopped_by == "stall"
    assert route["properties"]["stopped_early"] is False


@pytest.mark.parametrize(
    "termination",
    [{}, {"stall": False}, {"stall": True}, {"stall_tol": 0.01}, {"stall_iterations": 7}],
)
def test_the_stall_rule_survives_a_dump_and_parse(termination: dict) -> None:
    """The job layer stores ``model_dump`` and its worker parses it again: same rule."""
    mission = parse_mission(_mission(termination=termination))
    again = parse_mission(mission.model_dump(mode="json"))
    for warm in (False, True):
        rule, back = mission.planner.termination, again.planner.termination
        assert back.stall_on(warm) == rule.stall_on(warm)
        assert (back.window, back.tolerance) == (rule.window, rule.tolerance)
    # a cold run stalls only when asked: by ``stall``, else by giving the rule's numbers
    assert again.planner.termination.stall_on(False) == termination.get("stall", bool(termination))
