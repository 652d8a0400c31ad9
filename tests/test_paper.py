"""The Table 8 reproduction: its summary by hand and the ``uavplan paper`` command end to end."""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path

import pytest

from planner_core.cli.main import main
from planner_core.evaluation.paper import bar_table, paired_p, paper_tasks, q_floor, summarize_paper
from planner_core.evaluation.quality import Case, Outcome, case_scenario, run_task
from planner_core.evaluation.table6 import ranksum_p, signed_rank_p
from planner_core.model.mission import EpsilonSettings, load_mission
from planner_core.problem.scenario import build_scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def outcome(alg: str, seed: int, h: float, q: float, ok: bool, **kw: object) -> Outcome:
    base = Outcome(
        case="paper-1uav",
        algorithm=alg,
        seed=seed,
        warm_start="none",
        feasible=ok,
        objective_feasible=ok,
        violated=() if ok else ("turn",),
        terrain_margin=1.0,
        horizontal_length=h,
        length=h,
        cost=q,
        seconds=0.5,
        handling="feasibility",
        initialization="geometric",
        q=q,
        height_cost=10.0,
    )
    return dataclasses.replace(base, **kw)  # type: ignore[arg-type]


def test_summary_and_bar_by_hand() -> None:
    outs = [outcome("oltc_mfo", s, 100.0 + s, 10.0 + s, True) for s in range(3)]
    outs += [outcome("mfo", s, 120.0 + s, 30.0 + s, s != 0) for s in range(3)]
    outs += [outcome("tcsa_mfo", s, 110.0 + s, 20.0 + s, True) for s in range(3)]
    algs = ["mfo", "tcsa_mfo", "oltc_mfo"]
    mfo, tcsa, oltc = summarize_paper(outs, 100.0, ["feasibility"], ["geometric"], algs)
    assert (oltc.runs, oltc.feasible, mfo.feasible) == (3, 3, 2)
    assert oltc.median_length == 101.0 and oltc.median_ratio == pytest.approx(1.01)
    assert (oltc.min_ratio, oltc.max_ratio) == (pytest.approx(1.0), pytest.approx(1.02))
    assert oltc.median_q == 11.0 and oltc.p_q is None
    # every OLTC-MFO Q below every baseline's: the smallest two-sided p for 3 v 3
    assert mfo.p_q == pytest.approx(0.0495, abs=1e-4)
    assert tcsa.p_length == pytest.approx(0.0495, abs=1e-4)
    # paired by seed: OLTC-MFO lower in all 3 pairs, exact two-sided p = 2 * (1/2)**3
    assert mfo.p_q_paired == pytest.approx(0.25) and oltc.p_q_paired is None
    assert oltc.meets_bar  # 3/3 >= 18/20 of 3 and ratio 1.01 <= 1.05
    text = bar_table([mfo, tcsa, oltc])
    assert (
        "| feasibility | geometric | 3/3 | 1.0100 | 0.0495 | 0.0495 | 0.25 | 0.25 | yes "
        "| **yes** | no |"
    ) in text
    # the warm start's gain over its seed: 1 - 11/22 = 50 %, 11 of the 22 - 0 gap closed
    seeded = [
        dataclasses.replace(o, warm_start="reference", initialization="random", seed_q=22.0)
        for o in outs
        if o.algorithm == "oltc_mfo"
    ]
    row = summarize_paper(seeded, 100.0, ["feasibility"], ["reference"], ["oltc_mfo"], 0.0)[0]
    assert row.median_q_gain == pytest.approx(50.0) and row.median_gain_share == pytest.approx(50.0)


def test_signed_rank_p_by_hand() -> None:
    # differences -1..-5: W+ = 0, P(W+ = 0) = 1/32, two-sided 2/32
    assert signed_rank_p([1, 2, 3, 4, 5], [2, 4, 6, 8, 10]) == pytest.approx(0.0625)
    # differences -1, -2, -3, -4, +5: W+ = 5; 10 of the 32 sign patterns have W+ <= 5
    assert signed_rank_p([1, 2, 3, 4, 10], [2, 4, 6, 8, 5]) == pytest.approx(20 / 32)
    assert signed_rank_p([1.0, 2.0], [1.0, 2.0]) == 1.0
    assert math.isnan(signed_rank_p([1.0], [1.0, 2.0]))


def test_paired_p_pairs_by_seed_and_can_differ_from_rank_sum() -> None:
    # Starts that differ much more than the algorithms do (the geometric start's case):
    # OLTC-MFO lower by 1 in every pair, the samples overlap almost entirely.
    starts = [100.0, 300.0, 200.0, 500.0, 400.0, 700.0, 600.0, 800.0]
    oltc = [outcome("oltc_mfo", s, 100.0, q - 1.0, True) for s, q in enumerate(starts)]
    mfo = [outcome("mfo", s, 100.0, q, True) for s, q in enumerate(starts)]
    # the pairing is by seed, not by position in the list
    assert paired_p(oltc, list(reversed(mfo))) == pytest.approx(2 / 2**8)
    assert ranksum_p([o.q for o in oltc], [o.q for o in mfo]) > 0.5
    # a seed that only one side has is left out
    assert paired_p(oltc[:3], mfo) == pytest.approx(2 / 2**3)
    assert math.isnan(paired_p(oltc[:2], mfo[2:]))


def test_q_floor_is_a_lower_bound_of_q() -> None:
    mission = load_mission(EXAMPLES / "paper-1uav.json")
    up = build_scenario(mission, EXAMPLES).uavs[0]
    from planner_core.search.reference import cached_reference_route

    ref = cached_reference_route(up)
    floor = q_floor(up.problem, ref.lower_bound.length)
    # 2 * bound + 2 * 41 segments * 50 m
    assert floor == pytest.approx(2.0 * ref.lower_bound.length + 2.0 * 41 * 50.0)
    assert floor < ref.cost


def test_paper_command_quick(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(
        [
            "paper",
            "--mission", str(EXAMPLES / "paper-1uav.json"),
            "--quick", "--seeds", "2", "--iterations", "5",
            "--handlings", "count,feasibility", "--starts", "random,reference",
            "--workers", "1", "--out-dir", str(tmp_path), "--no-progress",
        ]
    )  # fmt: skip
    assert code == 0
    text = (tmp_path / "paper-table8.md").read_text()
    assert "uavplan paper --mission" in text and "--handlings count,feasibility" in text
    with (tmp_path / "paper-table8.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * 2 * 3
    assert {(r["handling"], r["start"]) for r in rows} == {
        (h, s) for h in ("count", "feasibility") for s in ("random", "reference")
    }
    # the warm start's seed is feasible and never lost
    assert all(r["feasible"] == "2" for r in rows if r["start"] == "reference")
    assert all(float(r["median_q_gain"]) >= 0.0 for r in rows if r["start"] == "reference")
    assert "## OLTC-MFO against the bar" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--handlings", "deb"], "--handlings: unknown name 'deb'"),
        (["--starts", "lhs"], "--starts: unknown name 'lhs'"),
        (["--uav", "uav9"], "--uav: no UAV 'uav9'"),
        (["--seeds", "0"], "--seeds: must be >= 1"),
        (["--oltc-param", "chaos_weight_min=0"], "--oltc-param: chaos_weight_min: must be > 0"),
        (["--oltc-param", "chaos_weight_min=x"], "--oltc-param: chaos_weight_min: not a number"),
        (["--oltc-param", "foo=1"], "--oltc-param: foo: unknown parameter(s) foo"),
        (["--oltc-param", "cauchy_trials"], "--oltc-param: expected NAME=VALUE"),
        (["--epsilon", "0.2,0.8"], "--epsilon: expected QUANTILE,FRACTION,EXPONENT"),
        (["--epsilon", "0.2,x,2"], "--epsilon: expected QUANTILE,FRACTION,EXPONENT"),
        (["--epsilon", "0.2,0,2"], "--epsilon: fraction: Input should be greater than 0"),
    ],
)
def test_paper_command_bad_arguments(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    base = ["paper", "--mission", str(EXAMPLES / "paper-1uav.json"), "--out-dir", str(tmp_path)]
    assert main(base + argv) == 2
    assert message in capsys.readouterr().err


def test_oltc_params_reach_oltc_mfo_only(tmp_path: Path) -> None:
    mission = load_mission(EXAMPLES / "paper-1uav.json")
    case = Case("paper-1uav", mission, EXAMPLES, "uav1")
    algs = ["mfo", "tcsa_mfo", "oltc_mfo"]
    extra = {"chaos_weight_min": 1e-4, "cauchy_trials": 2}
    tasks = paper_tasks(case, ["feasibility"], ["geometric"], algs, [0, 1], 3, extra)
    assert [(t.algorithm, t.params) for t in tasks[::2]] == [
        ("mfo", ()),
        ("tcsa_mfo", ()),
        ("oltc_mfo", (("cauchy_trials", 2), ("chaos_weight_min", 1e-4))),
    ]
    # the parameter changes OLTC-MFO's run (more Cauchy trials: more evaluations)
    plain = dataclasses.replace(tasks[4], params=())
    assert run_task(tasks[4]).cost != run_task(plain).cost
    code = main(
        [
            "paper", "--mission", str(EXAMPLES / "paper-1uav.json"), "--seeds", "1",
            "--iterations", "3", "--handlings", "feasibility", "--starts", "geometric",
            "--workers", "1", "--out-dir", str(tmp_path), "--no-progress",
            "--oltc-param", "chaos_weight_min=1e-4",
        ]
    )  # fmt: skip
    assert code == 0
    text = (tmp_path / "paper-table8.md").read_text()
    assert "--oltc-param chaos_weight_min=0.0001" in text
    assert "OLTC-MFO's own parameters: `chaos_weight_min` = 0.0001" in text


def test_epsilon_level_reaches_every_algorithm_of_the_epsilon_handling() -> None:
    mission = load_mission(EXAMPLES / "paper-1uav.json")
    case = Case("paper-1uav", mission, EXAMPLES, "uav1")
    level = EpsilonSettings(quantile=0.5, fraction=0.8, exponent=1.0)
    tasks = paper_tasks(
        case, ["epsilon", "feasibility"], ["random"], ["mfo", "oltc_mfo"], [0], 2, None, level
    )
    assert all(t.epsilon == level for t in tasks)
    eps = case_scenario(case, "none", "epsilon", "random", level).mission.planner.constraints
    assert eps.epsilon == level
    plain = case_scenario(case, "none", "epsilon", "random").mission.planner.constraints
    assert plain.epsilon == EpsilonSettings()
    # the feasibility handling has no level, whatever the option
    feas = case_scenario(case, "none", "feasibility", "random", level).mission.planner
    assert feas.constraints.epsilon is None
