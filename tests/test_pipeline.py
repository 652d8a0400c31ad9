"""The default pipeline (guide + refinement), the paper's mode, and honest failure."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from planner_core.cli.main import main
from planner_core.errors import InputError
from planner_core.model.mission import load_mission, parse_mission
from planner_core.pipeline.uav import (
    PlannedRoute,
    guide_encoding,
    plan_uav,
    uav_rng,
)
from planner_core.problem.scenario import build_scenario
from planner_core.search.guide import GuideRoute, NoGuide, plan_guide
from planner_core.search.optimizers import make_optimizer
from tests.conftest import SMALL_MISSION

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def short_range() -> dict[str, Any]:
    """The small mission with a range below twice the straight start-goal distance."""
    doc = copy.deepcopy(SMALL_MISSION)
    doc["uavs"][0]["max_range_m"] = 7000.0  # the straight line alone needs 2 * 3960 m
    return doc


def test_the_paper_example_says_it_is_the_paper() -> None:
    planner = load_mission(EXAMPLES / "paper-1uav.json").planner
    assert (planner.encoding, planner.warm_start) == ("axis", "none")
    assert parse_mission(copy.deepcopy(SMALL_MISSION)).planner.encoding == "guide"  # the default


def test_default_plan_of_the_paper_mission_is_feasible_and_never_worse_than_the_guide() -> None:
    doc = json.loads((EXAMPLES / "paper-1uav.json").read_text())
    del doc["planner"]["encoding"], doc["planner"]["warm_start"]  # the mission says nothing
    sc = build_scenario(parse_mission(doc), EXAMPLES)
    up = sc.uavs[0]
    route = plan_uav(sc, "uav1", 1)
    assert route.encoding == "guide"
    assert route.report.feasible and route.infeasibility is None
    assert route.guide is not None and route.guide["found"] and route.guide["feasible"]
    assert route.method in ("guide", "guide+oltc_mfo")
    assert route.cost <= route.guide["cost"]
    assert route.refinement is not None
    assert route.refinement["improvement"] == pytest.approx(route.guide["cost"] - route.cost)
    # the route is what its vector decodes to in the guide's encoding, start and goal fixed
    guide = plan_guide(up)
    assert isinstance(guide, GuideRoute)
    enc = guide_encoding(up, guide.waypoints, sc.mission.planner.waypoints)
    np.testing.assert_array_equal(route.waypoints, enc.decode(route.x))
    np.testing.assert_array_equal(route.waypoints[[0, -1]], guide.waypoints[[0, -1]])
    # the same seed gives the same plan
    again = plan_uav(sc, "uav1", 1)
    np.testing.assert_array_equal(again.waypoints, route.waypoints)


def test_a_refinement_that_finds_nothing_better_keeps_the_guide() -> None:
    doc = copy.deepcopy(SMALL_MISSION)
    sc = build_scenario(parse_mission(doc))
    # one iteration of two moths: the best of them is the guide (the seed) or better
    route = plan_uav(sc, "uav1", 1, iterations=1, population=2)
    assert route.report.feasible
    assert route.cost <= route.guide["cost"]  # type: ignore[index]
    if route.method == "guide":
        np.testing.assert_array_equal(route.x, 0.0)
        assert route.refinement["improvement"] == 0.0  # type: ignore[index]


@pytest.mark.parametrize("explicit", [False, True])
def test_paper_mode_runs_exactly_the_papers_algorithm(explicit: bool) -> None:
    # encoding "axis" with warm_start "none" is the paper's algorithm: its constraint
    # handling (the count penalty) is the default of that configuration
    doc = copy.deepcopy(SMALL_MISSION)
    doc["planner"].update(encoding="axis", warm_start="none")
    doc["planner"].pop("constraints", None)
    doc["planner"].pop("weights", None)
    if explicit:
        doc["planner"]["constraints"] = {"mode": "penalty"}
        doc["planner"]["weights"] = {"penalty_mode": "count"}
    sc = build_scenario(parse_mission(doc))
    up = sc.uavs[0]
    route = plan_uav(sc, "uav1", 7)
    p = sc.mission.planner
    opt = make_optimizer(p.algorithm, population=p.population, iterations=p.iterations)
    ref = opt.minimize(up.problem, up.encoding.lower, up.encoding.upper, uav_rng(7, up.index))
    np.testing.assert_array_equal(route.x, ref.x)
    np.testing.assert_array_equal(route.history, ref.history)
    assert route.cost == ref.cost and route.evaluations == ref.evaluations
    assert (route.encoding, route.method, route.guide, route.refinement) == (
        "axis",
        "oltc_mfo",
        None,
        None,
    )
    np.testing.assert_array_equal(route.waypoints, up.encoding.decode(ref.x))


def walled() -> dict[str, Any]:
    """The small mission with a wall of tall no-fly cylinders from corner to corner."""
    doc = copy.deepcopy(SMALL_MISSION)
    doc["threats"] = [
        {"kind": "no_fly", "center": [x, 3000.0 - x], "radius_m": 300.0, "height_m": 9000.0}
        for x in np.arange(-400.0, 3401.0, 400.0)
    ]
    return doc


def test_a_guide_too_long_by_proof_is_refined_and_says_why() -> None:
    # the lower bound (the straight line) exceeds the range: the plan is the refined
    # guide, which meets every limit but the range, with the guide's proof
    sc = build_scenario(parse_mission(short_range()))
    up = sc.uavs[0]
    answer = plan_guide(up)
    assert isinstance(answer, NoGuide) and answer.route is not None
    assert answer.details["proof"] == "lower bound"
    route = plan_uav(sc, "uav1", 1)
    assert route.encoding == "guide" and route.method in ("guide", "guide+oltc_mfo")
    assert not route.report.feasible and list(route.report.violated) == ["range"]
    assert route.infeasibility is not None
    assert route.infeasibility["source"] == "guide"
    assert route.infeasibility["constraint"] == answer.constraint == "range"
    assert route.infeasibility["statement"] == answer.statement
    assert route.guide is not None and route.guide["found"] is False
    assert route.refinement is not None


def test_no_guide_falls_back_and_says_why() -> None:
    sc = build_scenario(parse_mission(walled()))
    up = sc.uavs[0]
    answer = plan_guide(up)
    assert isinstance(answer, NoGuide) and answer.route is None
    assert answer.constraint.startswith("threat:")
    route = plan_uav(sc, "uav1", 1)
    assert route.encoding == "axis" and route.method == "oltc_mfo"
    assert not route.report.feasible and any(v.startswith("threat") for v in route.report.violated)
    assert route.infeasibility is not None
    assert route.infeasibility["source"] == "guide"
    assert route.infeasibility["constraint"] == answer.constraint
    assert route.infeasibility["statement"] == answer.statement
    assert route.guide is not None and route.guide["found"] is False


def test_no_guide_plan_exits_1_with_the_statement_in_geojson_and_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "m.json"
    path.write_text(json.dumps(short_range()))
    out = tmp_path / "plan.geojson"
    code = main(["plan", str(path), "-o", str(out), "--no-progress", "--workers", "1"])
    assert code == 1
    doc = json.loads(out.read_text())
    props = next(f for f in doc["features"] if f["id"] == "route-uav1")["properties"]
    assert props["feasibility"]["feasible"] is False
    statement = props["infeasibility"]["statement"]
    assert props["infeasibility"]["source"] == "guide" and statement
    assert props["encoding"] == "guide" and props["guide"]["found"] is False
    assert props["infeasibility"]["constraint"] == "range"
    text = capsys.readouterr().out
    assert f"uav1 cannot be planned feasibly: {statement}" in text


def test_an_infeasible_axis_route_states_its_violations() -> None:
    doc = short_range()
    doc["planner"]["encoding"] = "axis"
    sc = build_scenario(parse_mission(doc))
    route = plan_uav(sc, "uav1", 1)
    assert not route.report.feasible
    st = route.infeasibility
    assert st is not None and st["source"] == "report"
    bad = [c for c in route.report.checks if not c.holds]
    assert st["constraint"] == bad[0].name
    assert set(st["details"]) == {c.name for c in bad}
    rng = next(c for c in bad if c.name == "range")
    assert f"range violated by {-rng.margin:.1f} m" in st["statement"]
    assert st["details"]["range"]["margin"] == rng.margin


@pytest.mark.parametrize("mission", ["guide", "no_guide", "axis"])
def test_to_dict_from_dict_round_trip_with_the_pipeline_fields(mission: str) -> None:
    doc = short_range() if mission == "no_guide" else copy.deepcopy(SMALL_MISSION)
    if mission == "axis":
        doc["planner"]["encoding"] = "axis"
    route = plan_uav(build_scenario(parse_mission(doc)), "uav1", 3)
    text = json.dumps(route.to_dict(), allow_nan=False)  # what the worker stores
    back = PlannedRoute.from_dict(json.loads(text))
    for name in (
        "encoding",
        "method",
        "guide",
        "refinement",
        "infeasibility",
        "stopped",
        "stopped_by",
    ):
        assert getattr(back, name) == getattr(route, name), name
    np.testing.assert_array_equal(back.waypoints, route.waypoints)
    np.testing.assert_array_equal(back.x, route.x)
    assert back.report == route.report
    # a record stored before these fields existed reads as the axis encoding
    old = json.loads(text)
    for name in ("encoding", "method", "guide", "refinement", "infeasibility", "stopped_by"):
        del old[name]
    legacy = PlannedRoute.from_dict(old)
    assert (legacy.encoding, legacy.method, legacy.infeasibility) == ("axis", route.algorithm, None)
    assert legacy.stopped_by == "max_iterations"


def test_bad_encoding_is_an_input_error_naming_the_field() -> None:
    doc = copy.deepcopy(SMALL_MISSION)
    doc["planner"]["encoding"] = "spline"
    with pytest.raises(InputError) as exc:
        parse_mission(doc)
    assert exc.value.field == "planner.encoding"
    assert "'guide' or 'axis'" in exc.value.reason


def test_bad_encoding_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc = copy.deepcopy(SMALL_MISSION)
    doc["planner"]["encoding"] = "spline"
    path = tmp_path / "m.json"
    path.write_text(json.dumps(doc))
    assert main(["plan", str(path), "-o", str(tmp_path / "p.geojson"), "--no-progress"]) == 2
    assert "planner.encoding" in capsys.readouterr().err


def test_a_stall_is_not_an_early_stop() -> None:
    doc = copy.deepcopy(SMALL_MISSION)
    doc["planner"]["iterations"] = 100_000
    route = plan_uav(build_scenario(parse_mission(doc)), "uav1", 1)
    assert route.refinement is not None and route.refinement["stalled"]
    assert route.stopped_by == "stall"
    assert 100 < route.iterations < 100_000  # the default window is 100 iterations
    assert not route.stopped  # a stall is the refinement's normal end
