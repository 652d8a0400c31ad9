"""The ``bench`` command end to end (``--quick``) and its summary helpers."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from planner_core.cli import bench as bench_cmd
from planner_core.cli.main import main
from planner_core.evaluation import table6 as bench
from planner_core.evaluation.functions import FUNCTION_NAMES, get_function
from planner_core.search.optimizers import make_optimizer

ALGORITHMS = ("mfo", "tcsa_mfo", "oltc_mfo")


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_quick_bench_writes_every_row(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--quick", "--out-dir", str(tmp_path), "--no-progress"]) == 0
    md = (tmp_path / "bench.md").read_text()
    rows = read_csv(tmp_path / "bench.csv")
    assert len(rows) == len(FUNCTION_NAMES) * len(ALGORITHMS)
    assert {(r["function"], r["algorithm"]) for r in rows} == {
        (f, a) for f in FUNCTION_NAMES for a in ALGORITHMS
    }
    for r in rows:
        assert r["runs"] == "3"
        best, mean, median, worst = (float(r[k]) for k in ("best", "mean", "median", "worst"))
        assert 0.0 <= best <= median <= worst and best <= mean <= worst
        assert 1 <= float(r["iteration_best_run"]) <= 100
        if r["algorithm"] == "oltc_mfo":
            assert r["p_value_vs_oltc_mfo"] == ""
        else:
            assert 0.0 <= float(r["p_value_vs_oltc_mfo"]) <= 1.0
    seconds = read_csv(tmp_path / "bench-seconds.csv")
    assert [(r["function"], r["algorithm"]) for r in seconds] == [
        (r["function"], r["algorithm"]) for r in rows
    ]
    assert all(float(r["seconds_mean"]) > 0.0 for r in seconds)
    assert "## Seconds per run" in md
    for f in FUNCTION_NAMES:
        assert f"| {get_function(f).title} | " in md
    for a in ALGORITHMS:
        assert f"| {a} |" in md
    assert "uavplan bench --runs 3 --iterations 100" in md
    out = capsys.readouterr().out
    assert "| Function | Algorithm |" in out


def test_selection_and_determinism(tmp_path: Path) -> None:
    args = [
        "bench",
        "--runs",
        "2",
        "--iterations",
        "20",
        "--algorithms",
        "oltc_mfo,mfo",
        "--functions",
        "rastrigin,shifted",
        "--seed",
        "5",
        "--no-progress",
    ]
    assert main([*args, "--out-dir", str(tmp_path / "a"), "--workers", "1"]) == 0
    assert main([*args, "--out-dir", str(tmp_path / "b"), "--workers", "2"]) == 0
    a = read_csv(tmp_path / "a" / "bench.csv")
    b = read_csv(tmp_path / "b" / "bench.csv")
    assert [r["function"] for r in a][:2] == ["rastrigin", "rastrigin"]
    assert len(a) == 2 * 6  # rastrigin + the five shifted, two algorithms
    for ra, rb in zip(a, b, strict=True):
        for key in ("function", "algorithm", "best", "mean", "std", "p_value_vs_oltc_mfo"):
            assert ra[key] == rb[key]
    csv_a, csv_b = (tmp_path / d / "bench.csv" for d in ("a", "b"))
    assert csv_a.read_bytes() == csv_b.read_bytes()


def test_bench_files_are_those_of_each_run_alone(tmp_path: Path) -> None:
    """What ``uavplan bench`` writes (batches of runs advanced as one array, in two
    processes) is byte for byte the table and CSV of every run made on its own with
    ``Optimizer.minimize``, the per-run path: the committed docs/bench-table6.md and
    .csv are reproducible by the batched command."""
    functions = ["griewank", "shifted_rastrigin"]
    args = ["bench", "--runs", "3", "--iterations", "40", "--seed", "3", "--no-progress"]
    args += ["--functions", ",".join(functions), "--workers", "2", "--out-dir", str(tmp_path)]
    assert main(args) == 0
    outcomes = []
    for f in functions:
        fn = get_function(f, 30)
        for a in ALGORITHMS:
            optimizer = make_optimizer(a, population=30, iterations=40)
            for r in range(3):
                task = bench.Task(a, f, r, 3, 30, 40, 30)
                rng = np.random.default_rng(bench.run_seed(3, f, r))
                res = optimizer.minimize(fn, fn.lower, fn.upper, rng)
                reached = bench.reached_iteration(res.history)
                outcomes.append(bench.RunOutcome(task, res.cost, reached, res.evaluations, 1.0))
    rows = bench.summarize(outcomes, ALGORITHMS, functions)
    bench.write_csv(rows, tmp_path / "alone.csv")
    assert (tmp_path / "bench.csv").read_bytes() == (tmp_path / "alone.csv").read_bytes()
    table = bench.markdown_table(rows)
    assert table in (tmp_path / "bench.md").read_text()
    assert "| s/run |" not in table  # no timing in the reproducible part


def test_bad_selection_is_an_error(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["bench", "--quick", "--algorithms", "pso", "--out-dir", str(tmp_path)]) == 2
    assert "unknown algorithm 'pso'" in capsys.readouterr().err
    assert main(["bench", "--quick", "--functions", "sphere", "--out-dir", str(tmp_path)]) == 2
    assert "functions" in capsys.readouterr().err
    assert main(["bench", "--quick", "--runs", "0", "--out-dir", str(tmp_path)]) == 2
    assert not (tmp_path / "bench.csv").exists()


def test_reached_iteration() -> None:
    assert bench.reached_iteration(np.array([5.0, 4.0, 4.0, 3.0, 3.0])) == 4
    assert bench.reached_iteration(np.array([2.0, 2.0])) == 1
    assert bench.reached_iteration(np.array([])) == 0


def test_ranksum_p_values() -> None:
    # n1 = n2 = 5, R1 = 15: z = (15 - 27.5)/sqrt(5*5*11/12) = -2.611, p = 0.00902
    assert bench.ranksum_p([1, 2, 3, 4, 5], [6, 7, 8, 9, 10]) == pytest.approx(0.00902, abs=1e-4)
    assert bench.ranksum_p([1.0, 1.0], [1.0, 1.0]) == 1.0


def test_same_seed_for_every_algorithm_of_a_run() -> None:
    a = np.random.default_rng(bench.run_seed(0, "rastrigin", 3)).random(3)
    b = np.random.default_rng(bench.run_seed(0, "rastrigin", 3)).random(3)
    c = np.random.default_rng(bench.run_seed(0, "rastrigin", 4)).random(3)
    d = np.random.default_rng(bench.run_seed(0, "griewank", 3)).random(3)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c) and not np.array_equal(a, d)


def test_resolve_names() -> None:
    assert bench_cmd.resolve_algorithms("all") == list(ALGORITHMS)
    assert bench_cmd.resolve_functions("plain")[0] == "schwefel_2_21"
    assert bench_cmd.resolve_functions("griewank, plain") == [
        "griewank",
        "schwefel_2_21",
        "rosenbrock",
        "rastrigin",
        "penalized_2",
    ]


def test_batched_runs_equal_runs_one_at_a_time() -> None:
    """The bench advances the runs of an algorithm on a function as one batch; each
    run's outcome is exactly that of the run alone."""
    tasks = [
        bench.Task(a, f, r, 2, 30, 60, 30)
        for f in ("griewank", "shifted_rosenbrock")
        for a in ALGORITHMS
        for r in range(3)
    ]
    assert [len(g) for g in bench.batches(tasks)] == [3] * 6
    batched = bench.run_all(tasks, workers=1, progress=False)
    assert [o.task for o in batched] == tasks
    for o in batched:
        alone = bench.run_task(o.task)
        assert (o.cost, o.reached, o.evaluations) == (alone.cost, alone.reached, alone.evaluations)
    with pytest.raises(ValueError, match="one algorithm on one function"):
        bench.run_batch([tasks[0], tasks[3]])


def test_batches_go_out_largest_first_and_come_back_in_order() -> None:
    """With two workers the batches are handed out by estimated size (the trigonometric
    functions and the variants first), and the outcomes still come back in task order,
    equal to one worker's."""
    tasks = [
        bench.Task(a, f, r, 1, 8, 12, 5)
        for f in ("schwefel_2_21", "shifted_penalized_2", "rastrigin")
        for a in ALGORITHMS
        for r in range(2)
    ]
    groups = sorted(bench.batches(tasks), key=bench.batch_weight, reverse=True)
    assert [(g[0].function, g[0].algorithm) for g in groups[:2]] == [
        ("shifted_penalized_2", "oltc_mfo"),
        ("rastrigin", "oltc_mfo"),
    ]
    assert groups[-1][0].function == "schwefel_2_21" and groups[-1][0].algorithm == "mfo"
    one = bench.run_all(tasks, workers=1, progress=False)
    two = bench.run_all(tasks, workers=2, progress=False)
    assert [o.task for o in two] == tasks
    assert [(o.cost, o.reached, o.evaluations) for o in two] == [
        (o.cost, o.reached, o.evaluations) for o in one
    ]


@pytest.mark.parametrize("workers", [1, 2])
def test_run_tasks_runs_meanwhile_once(workers: int) -> None:
    from planner_core.evaluation.runner import run_tasks

    calls: list[int] = []
    assert run_tasks(abs, [-3, 2, -1, 0], workers, meanwhile=lambda: calls.append(1)) == [
        3,
        2,
        1,
        0,
    ]
    assert calls == [1]
