"""Replanning a running mission: a pop-up SAM, kept arrivals, kept route parts, the command."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from planner_core.cli.main import main
from planner_core.errors import InputError
from planner_core.fleet.separation import Trajectory
from planner_core.model.mission import ReplanRequest, parse_mission
from planner_core.outputs.geojson import plan_to_geojson
from planner_core.outputs.plan_reader import replan_from_plan
from planner_core.pipeline.mission import plan_mission


def _uav(i: int, y: float) -> dict[str, Any]:
    return {
        "id": f"uav{i}",
        "start": [1000.0, y, 700.0],
        "goal": [19000.0, y, 700.0],
        "speed_mps": [30.0, 60.0],
        "max_range_m": 100000.0,
        "min_agl_m": 50.0,
        "max_pitch_deg": 30.0,
        "max_turn_deg": 60.0,
    }


MISSION: dict[str, Any] = {
    "name": "popup",
    "crs": "EPSG:32633",
    "origin": {"lon": 13.4, "lat": 52.5},
    "dem": {
        "kind": "synthetic",
        "seed": 3,
        "width_m": 20000.0,
        "height_m": 20000.0,
        "resolution_m": 200.0,
        "max_elevation_m": 300.0,
    },
    "threats": [
        {"kind": "radar", "name": "radar1", "center": [6000.0, 14000.0, 200.0], "radius_m": 1500}
    ],
    "uavs": [_uav(1, 5000.0), _uav(2, 10000.0), _uav(3, 15500.0)],
    "planner": {
        "algorithm": "oltc_mfo",
        "waypoints": 12,
        "seed": 7,
        "population": 20,
        "iterations": 60,
        "warm_start": "reference",
    },
    "coordination": {"mode": "simultaneous_arrival", "min_separation_m": 500.0},
}
#: A SAM that pops up on uav2's way, 12 km east.
POPUP = {"kind": "sam", "name": "popup", "center": [12000.0, 10000.0, 100.0], "radius_m": 1500.0}
AT_S = 100.0


def _parent(arrival: str) -> dict[str, Any]:
    doc = copy.deepcopy(MISSION)
    doc["coordination"]["arrival"] = arrival
    plan = plan_mission(parse_mission(doc), workers=1)
    assert plan.feasible
    return plan_to_geojson(plan)


@pytest.fixture(scope="module")
def slack_parent() -> dict[str, Any]:
    """Arriving together at the latest common time: every UAV has speed to spare."""
    return _parent("latest")


@pytest.fixture(scope="module")
def tight_parent() -> dict[str, Any]:
    """Arriving together at the earliest common time: the slowest UAV at full speed."""
    return _parent("earliest")


def _routes(doc: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {
        f["properties"]["uav_id"]: f["properties"]
        for f in doc["features"]
        if f["properties"]["kind"] == "route"
    }


def _position(parent: dict[str, Any], uav: str, t: float) -> np.ndarray:
    p = _routes(parent)[uav]
    w = np.array(p["waypoints_frame"])
    return Trajectory(uav, w, p["speed_mps"], p["departure_s"]).position_at(t)


def _replan(parent: dict[str, Any], **body: Any) -> dict[str, Any]:
    request = ReplanRequest.model_validate({"at_s": AT_S, **body})
    child = replan_from_plan(parent, request, "parent-1")
    return plan_to_geojson(plan_mission(child, workers=1))


def test_popup_sam_keeps_the_common_arrival_and_the_unchanged_routes(
    slack_parent: dict[str, Any],
) -> None:
    out = _replan(slack_parent, add_threats=[POPUP])
    parent_t = slack_parent["coordination"]["arrival_s"]
    routes = _routes(out)
    assert out["coordination"]["feasible"] and all(
        r["feasibility"]["feasible"] for r in routes.values()
    )
    for uav, r in routes.items():
        # every UAV starts where the parent plan has it at at_s ...
        np.testing.assert_allclose(
            r["waypoints_frame"][0], _position(slack_parent, uav, AT_S), atol=1e-3
        )
        # ... and arrives when the parent had it arrive, on the new clock (t = 0 at at_s)
        assert r["vertex_times_s"][-1] == pytest.approx(parent_t - AT_S, abs=0.1)
    assert out["replan"]["arrivals_kept"] is True
    assert out["replan"]["parent"] == "parent-1" and out["replan"]["at_s"] == AT_S
    assert out["coordination"]["notes"][0].startswith("the parent's arrival times are kept")
    # uav1 and uav3 do not meet the SAM: their routes are the parent's, from their positions on
    parent_routes = _routes(slack_parent)
    for uav in ("uav1", "uav3"):
        assert routes[uav]["replan"] == {"route": "kept"}
        tail = np.array(parent_routes[uav]["waypoints_frame"])[
            -len(routes[uav]["waypoints_frame"]) + 1 :
        ]
        np.testing.assert_allclose(np.array(routes[uav]["waypoints_frame"])[1:], tail, atol=1e-3)
    # uav2's route met it: only a section around it is planned again, its ends are kept
    r2 = routes["uav2"]
    assert r2["replan"]["route"] == "section"
    checks = {c["name"]: c for c in r2["feasibility"]["checks"]}
    assert checks["threat:popup"]["holds"] and checks["threat:popup"]["margin"] >= 0
    w_new = np.array(r2["waypoints_frame"])
    goal = np.array(parent_routes["uav2"]["waypoints_frame"][-1])
    np.testing.assert_allclose(w_new[-1], goal, atol=1e-6)
    # the section covers every point of the old remainder inside the SAM's sphere
    old = np.array(parent_routes["uav2"]["waypoints_frame"])
    pos = _position(slack_parent, "uav2", AT_S)
    rest = np.vstack([pos, old[old[:, 0] > pos[0]]])
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(rest, axis=0), axis=1))])
    inside = np.linalg.norm(rest - np.array(POPUP["center"]), axis=1) < POPUP["radius_m"]
    assert inside.any()
    lo, hi = r2["replan"]["section_m"]
    assert lo < cum[inside].min() and hi > cum[inside].max()
    np.testing.assert_allclose(w_new[1], rest[1], atol=1e-3)  # the part before it is kept
    # the pop-up threat is in the new mission, with the parent's
    assert [t["name"] for t in out["mission"]["threats"]] == ["radar1", "popup"]


def test_a_popup_line_of_sight_radar_is_avoided_by_a_section(
    slack_parent: dict[str, Any],
) -> None:
    """Only the part of uav2's remainder that the new radar sees is planned again."""
    radar = {
        **POPUP,
        "kind": "radar",
        "name": "popup-los",
        "center": [12000.0, 10000.0, 450.0],  # 250 m above the ground there
        "line_of_sight": True,
    }
    out = _replan(slack_parent, add_threats=[radar])
    routes = _routes(out)
    r2 = routes["uav2"]
    assert r2["feasibility"]["feasible"], r2["feasibility"]
    checks = {c["name"]: c for c in r2["feasibility"]["checks"]}
    assert checks["threat:popup-los"]["holds"]
    assert r2["replan"]["route"] == "section", r2["replan"]
    # the old remainder was seen by the radar (so it could not be kept) ...
    child = replan_from_plan(
        slack_parent, ReplanRequest.model_validate({"at_s": AT_S, "add_threats": [radar]}), "p"
    )
    from planner_core.problem.scenario import build_scenario

    scenario = build_scenario(child)
    old = np.array(next(r for r in child.replan.routes if r.id == "uav2").remaining)
    seen = scenario.sight.seen_segments(old)
    assert seen.any() and not seen.all()
    # ... and the section spans every seen segment, the rest of it is kept
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(old, axis=0), axis=1))])
    lo, hi = r2["replan"]["section_m"]
    first, last = np.flatnonzero(seen)[[0, -1]]
    assert lo <= cum[first] + 1e-6 and hi >= cum[last + 1] - 1e-6
    np.testing.assert_allclose(r2["waypoints_frame"][-1], old[-1], atol=1e-6)
    assert routes["uav1"]["replan"] == {"route": "kept"}


def test_an_unreachable_arrival_is_said_and_the_parents_pattern_used(
    tight_parent: dict[str, Any],
) -> None:
    out = _replan(tight_parent, add_threats=[POPUP])
    c = out["coordination"]
    assert out["replan"]["arrivals_kept"] is False
    lost = c["notes"][0]
    assert lost.startswith("the parent's arrival times are no longer reachable (uav2 cannot arrive")
    assert "later than the requested" in lost and "short by" in lost
    assert "coordinated by the parent's simultaneous_arrival instead" in lost
    assert c["mode"] == "simultaneous_arrival" and c["timing_feasible"]
    arrivals = {r["vertex_times_s"][-1] for r in _routes(out).values()}
    assert max(arrivals) - min(arrivals) < 0.01  # still together, later
    assert min(arrivals) > tight_parent["coordination"]["arrival_s"] - AT_S


def test_removed_threat_and_reported_position(slack_parent: dict[str, Any]) -> None:
    out = _replan(
        slack_parent, remove_threats=["radar1"], positions={"uav2": [7000.0, 9000.0, 700.0]}
    )
    assert out["mission"]["threats"] == []
    routes = _routes(out)
    assert routes["uav2"]["replan"] == {"route": "whole"}
    assert routes["uav2"]["waypoints_frame"][0] == [7000.0, 9000.0, 700.0]
    assert routes["uav1"]["replan"] == {"route": "kept"}
    assert any("uav2 starts at its reported position" in n for n in out["replan"]["notes"])


@pytest.mark.parametrize(
    ("body", "field", "reason"),
    [
        ({"remove_threats": ["nope"]}, "remove_threats[0]", "no threat named 'nope'"),
        ({"add_threats": [{**POPUP, "name": "radar1"}]}, "add_threats[0].name", "already"),
        ({"positions": {"uav9": [1.0, 2.0, 3.0]}}, "positions.uav9", "no UAV"),
        ({"at_s": 1e6}, "at_s", "every UAV has reached its goal"),
    ],
)
def test_bad_replans_are_named(
    slack_parent: dict[str, Any], body: dict[str, Any], field: str, reason: str
) -> None:
    request = ReplanRequest.model_validate({"at_s": AT_S, **body})
    with pytest.raises(InputError) as exc:
        replan_from_plan(slack_parent, request, "p")
    assert exc.value.field == field and reason in exc.value.reason


def test_replan_command(
    slack_parent: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plan_file = tmp_path / "plan.geojson"
    plan_file.write_text(json.dumps(slack_parent))
    out = tmp_path / "new.geojson"
    argv = ["replan", str(plan_file), "--at", str(AT_S), "--add-threat", json.dumps(POPUP),
            "-o", str(out), "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "replan: the parent's arrival times are kept" in text
    assert "replan: uav2 keeps its route but the section that meets a new threat" in text
    doc = json.loads(out.read_text())
    assert doc["replan"]["parent"] == "plan.geojson"
    assert (
        main(["replan", str(plan_file), "--at", "5", "--position", "uav1=1,2", "-o", str(out)]) == 2
    )
    assert "--position: must be UAV=X,Y,Z" in capsys.readouterr().err
