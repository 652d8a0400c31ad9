"""Constraint handling: the paper's count bit for bit, Deb's rules, the geometric start."""

from __future__ import annotations

import copy
import itertools
from typing import Any

import numpy as np
import pytest

from planner_core.errors import InputError
from planner_core.model.mission import parse_mission
from planner_core.pipeline.uav import plan_uav, uav_rng
from planner_core.problem.initial import BAND_M, geometric_population
from planner_core.problem.scenario import build_scenario
from planner_core.search.optimizers import OPTIMIZERS, make_optimizer


def mission(**planner: Any) -> dict[str, Any]:
    """A flat 20 km x 10 km map at 100 m with a ground radar on the start-goal axis.

    In the paper's encoding (``"axis"``): the constraint handling is compared with the
    optimizer run directly on the UAV's axis problem.
    """
    rows = [[100.0] * 21 for _ in range(11)]
    return {
        "name": "flat",
        "dem": {"kind": "grid", "heights": rows, "resolution_m": 1000.0, "corner": [0.0, 0.0]},
        "threats": [
            {"kind": "radar", "name": "r", "center": [10000.0, 5000.0, 100.0], "radius_m": 2000.0}
        ],
        "uavs": [
            {
                "id": "u",
                "start": [1000.0, 5000.0, 200.0],
                "goal": [19000.0, 5000.0, 200.0],
                "speed_mps": [20.0, 40.0],
                "max_range_m": 100000.0,
                "min_agl_m": 50.0,
                "max_pitch_deg": 30.0,
                "max_turn_deg": 60.0,
            }
        ],
        "planner": {
            "population": 10,
            "iterations": 40,
            "waypoints": 12,
            "seed": 3,
            "encoding": "axis",
            **planner,
        },
    }


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_penalty_count_is_the_papers_algorithm_bit_for_bit(name: str) -> None:
    # The pipeline with the paper's count penalty runs the optimizer on the penalized
    # objective with the default (cost) comparison: the call as it was before rankings.
    sc = build_scenario(parse_mission(mission(constraints={"mode": "penalty"}, algorithm=name)))
    up = sc.uavs[0]
    route = plan_uav(sc, "u", 11)
    old = make_optimizer(name, population=10, iterations=40).minimize(
        up.problem, up.encoding.lower, up.encoding.upper, uav_rng(11, 0)
    )
    np.testing.assert_array_equal(route.x, old.x)
    np.testing.assert_array_equal(route.history, old.history)
    assert route.cost == old.cost and route.evaluations == old.evaluations
    assert route.extra["constraints"] == "penalty"


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_the_papers_configuration_defaults_to_its_penalty_bit_for_bit(name: str) -> None:
    # constraints and weights not given: axis encoding, no warm start, random start
    sc = build_scenario(parse_mission(mission(algorithm=name)))
    assert sc.mission.planner.constraints.mode is None
    assert sc.mission.planner.constraint_mode() == "penalty"
    explicit = mission(algorithm=name, constraints={"mode": "penalty"})
    explicit["planner"]["weights"] = {"penalty_mode": "count"}
    a, b = plan_uav(sc, "u", 11), plan_uav(build_scenario(parse_mission(explicit)), "u", 11)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    assert a.extra["constraints"] == "penalty"


@pytest.mark.parametrize(
    ("planner", "mode"),
    [
        ({}, "penalty"),
        ({"initialization": "geometric"}, "feasibility"),
        ({"warm_start": "reference"}, "feasibility"),
        ({"encoding": "guide"}, "feasibility"),
        ({"constraints": {"epsilon": {"quantile": 0.5}}}, "feasibility"),
        ({"constraints": {"threat_measure": "chord"}}, "feasibility"),
        ({"encoding": "guide", "constraints": {"mode": "penalty"}}, "penalty"),
        ({"constraints": {"mode": "feasibility"}}, "feasibility"),
    ],
)
def test_default_constraint_mode_follows_the_configuration(
    planner: dict[str, Any], mode: str
) -> None:
    p = parse_mission(mission(**planner)).planner
    assert p.constraint_mode() == mode
    assert p.resolved_constraints().mode == mode
    # a stored (dumped) and parsed mission resolves alike
    again = parse_mission(parse_mission(mission(**planner)).model_dump(mode="json")).planner
    assert again.constraint_mode() == mode


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_feasibility_mode_reports_cost_without_penalty_and_the_violation(name: str) -> None:
    doc = mission(algorithm=name, constraints={"mode": "feasibility"})
    sc = build_scenario(parse_mission(doc))
    up = sc.uavs[0]
    route = plan_uav(sc, "u", 11)
    # the axis encoding measures the threats by chord and depth (threat_measure None)
    cost, violation = up.problem.constrained(route.x[None, :], threat_depth=True)
    assert route.cost == cost[0] and route.extra["violation"] == violation[0]
    assert route.extra["constraints"] == "feasibility"
    again = plan_uav(sc, "u", 11)
    np.testing.assert_array_equal(route.x, again.x)
    assert not np.array_equal(plan_uav(sc, "u", 12).x, route.x)


def test_epsilon_level_runs_from_the_mission() -> None:
    doc = mission(constraints={"mode": "feasibility", "epsilon": {"quantile": 0.5}})
    sc = build_scenario(parse_mission(doc))
    assert sc.mission.planner.constraints.epsilon is not None
    a, b = plan_uav(sc, "u", 4), plan_uav(sc, "u", 4)
    np.testing.assert_array_equal(a.x, b.x)
    plain = mission(constraints={"mode": "feasibility"})
    assert not np.array_equal(plan_uav(build_scenario(parse_mission(plain)), "u", 4).x, a.x)


def test_geometric_population_is_smooth_and_in_the_band() -> None:
    sc = build_scenario(parse_mission(mission()))
    up = sc.uavs[0]
    enc, p = up.encoding, up.problem
    pop = geometric_population(enc, p.terrain, p.limits, 50, np.random.default_rng(0))
    assert pop.shape == (50, 24)
    assert np.all((pop >= enc.lower) & (pop <= enc.upper))
    d = enc.n_waypoints
    # altitudes above MSL: the flat ground at 100 m plus 55 .. 350 m
    assert np.all(pop[:, d:] >= 100.0 + 55.0) and np.all(pop[:, d:] <= 100.0 + 50.0 + BAND_M)
    # offsets: a sum of three sine modes, at most 0.1 * L * (1 + 1/2 + 1/3) from the axis
    assert np.abs(pop[:, :d]).max() <= 0.1 * enc.axis_length * (1 + 1 / 2 + 1 / 3)
    assert np.abs(pop[:, :d]).max() > 0.02 * enc.axis_length
    # smooth: neighbouring offsets differ by far less than the station gap
    gap = enc.axis_length / (d + 1)
    assert np.abs(np.diff(pop[:, :d], axis=1)).max() < gap
    again = geometric_population(enc, p.terrain, p.limits, 50, np.random.default_rng(0))
    np.testing.assert_array_equal(pop, again)


def test_geometric_initialization_in_the_pipeline() -> None:
    doc = mission(initialization="geometric")
    sc = build_scenario(parse_mission(doc))
    a, b = plan_uav(sc, "u", 5), plan_uav(sc, "u", 5)
    np.testing.assert_array_equal(a.x, b.x)
    random_start = plan_uav(build_scenario(parse_mission(mission())), "u", 5)
    assert a.history[0] < random_start.history[0]  # sensible routes from the first iteration
    # with the warm start too, the reference route is the first moth
    doc["planner"]["warm_start"] = "reference"
    both = plan_uav(build_scenario(parse_mission(doc)), "u", 5)
    assert both.report.feasible


@pytest.mark.parametrize(
    ("patch", "field"),
    [
        ({"constraints": {"mode": "deb"}}, "planner.constraints.mode"),
        ({"constraints": {"mode": "feasibility", "level": 1}}, "planner.constraints.level"),
        ({"constraints": {"mode": "penalty", "epsilon": {}}}, "planner.constraints.epsilon"),
        (
            {"constraints": {"mode": "feasibility", "epsilon": {"fraction": 0}}},
            "planner.constraints.epsilon.fraction",
        ),
        ({"weights": {"penalty_mode": "deb"}}, "planner.weights.penalty_mode"),
        ({"initialization": "lhs"}, "planner.initialization"),
        (
            {"constraints": {"mode": "feasibility", "threat_measure": "area"}},
            "planner.constraints.threat_measure",
        ),
        (
            {"constraints": {"mode": "penalty", "threat_measure": "chord"}},
            "planner.constraints.threat_measure",
        ),
    ],
)
def test_bad_constraint_settings_name_the_field(patch: dict[str, Any], field: str) -> None:
    doc = copy.deepcopy(mission())
    doc["planner"].update(patch)
    with pytest.raises(InputError) as exc:
        parse_mission(doc)
    assert exc.value.field == field


def test_threat_measure_chord_depth_by_hand() -> None:
    # The radar (10, 5) km, r = 2 km, ground centre at 100 m, on the straight route at
    # 200 m: 12 free waypoints at 18 km / 13 apart. The route's 3-D chord is
    # 2*sqrt(r^2 - 100^2); the depth of each segment is r minus its distance from the
    # centre (the segments that contain x = 10 km within 2 km: 100 m off the centre).
    sc = build_scenario(parse_mission(mission()))
    p = sc.uavs[0].problem
    d = 12
    x = np.concatenate([np.zeros(d), np.full(d, 200.0)])[None, :]
    w = p.encoding.decode(x)[0]
    chord = 2.0 * np.sqrt(2000.0**2 - 100.0**2)
    depth = 0.0
    for a, b in itertools.pairwise(w):
        t = np.clip((10000.0 - a[0]) / (b[0] - a[0]), 0.0, 1.0)
        dist = np.hypot(a[0] + t * (b[0] - a[0]) - 10000.0, 100.0)
        depth += max(0.0, 2000.0 - dist)
    assert depth > 2.0 * 1900.0  # two segments meet near the centre
    _, plain = p.constrained(x)
    _, both = p.constrained(x, threat_depth=True)
    assert plain[0] == pytest.approx(chord / 2000.0, rel=1e-9)
    assert both[0] == pytest.approx((chord + depth) / 2000.0, rel=1e-9)
    # moved 300 m sideways the chord shrinks by 2*(sqrt(r^2 - 100^2) - sqrt(r^2 - 316^2)),
    # about 45 m; the depths of the two segments at the centre by about 2*216 m
    moved = x.copy()
    moved[0, :d] = 300.0
    _, plain_moved = p.constrained(moved)
    _, both_moved = p.constrained(moved, threat_depth=True)
    assert plain[0] - plain_moved[0] < 0.03
    assert both[0] - both_moved[0] > 5.0 * (plain[0] - plain_moved[0]) > 0.0
    # a route that passes the radar 3 km off (turning too sharply at its ends): the
    # depth adds nothing, the turn's violation is the same
    far = x.copy()
    far[0, :d] = 3000.0
    far_plain = p.constrained(far)[1][0]
    assert far_plain > 0.0 and p.constrained(far, threat_depth=True)[1][0] == far_plain


def test_threat_measure_is_the_pipelines_choice_unless_given() -> None:
    # axis encoding, threat_measure None: chord_depth; 'chord' given: the chord alone
    plain_doc = mission(constraints={"mode": "feasibility"})
    seeded = plan_uav(build_scenario(parse_mission(plain_doc)), "u", 7)
    chord_doc = mission(constraints={"mode": "feasibility", "threat_measure": "chord"})
    chord = plan_uav(build_scenario(parse_mission(chord_doc)), "u", 7)
    depth_doc = mission(constraints={"mode": "feasibility", "threat_measure": "chord_depth"})
    depth = plan_uav(build_scenario(parse_mission(depth_doc)), "u", 7)
    np.testing.assert_array_equal(seeded.x, depth.x)
    assert not np.array_equal(seeded.x, chord.x)
