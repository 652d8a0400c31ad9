"""Table 6 of the paper: the optimizers' runs on the benchmark functions, summarized.

Each algorithm runs R times (default 20) on each function at the paper's Table 5
settings (population 30, 1000 iterations, b = 1, D = 30). The table gives, per
function and algorithm, the best, mean, sample standard deviation, median and
worst final cost, the iteration at which the final best was first reached (for
the best run and the median over runs), evaluations and seconds per run, and
the two-sided Wilcoxon rank-sum p-value of OLTC-MFO against that algorithm
(``scipy.stats.ranksums``). The ``uavplan bench`` command
(:mod:`planner_core.cli.bench`) prints it as Markdown and writes ``bench.md``
and ``bench.csv``. The results (:func:`markdown_table`, :func:`write_csv`) hold
no timing, so that the same command reproduces them byte for byte (the
committed ``docs/bench-table6.md`` and ``docs/bench-table6.csv``); the seconds
per run go to their own table and ``bench-seconds.csv``
(:func:`seconds_table`, :func:`write_seconds_csv`).

Run ``r`` of every algorithm on a function uses the same seed, derived from
the base seed, the function's name and ``r`` (so MFO and OLTC-MFO start from the
same random moths), and results do not depend on which other algorithms or
functions are selected, nor on the number of worker processes.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import time
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner_core.evaluation.functions import FUNCTION_NAMES, get_function
from planner_core.evaluation.runner import Progress, progress_bar, run_tasks
from planner_core.search.optimizers import (
    ALGORITHMS,
    REFERENCE_ALGORITHM,
    algorithm_label,
    make_optimizer,
)

#: Algorithm against which the p-values are computed.
REFERENCE = REFERENCE_ALGORITHM


@dataclass(frozen=True)
class Task:
    """One run: an algorithm on a function with a given run index."""

    algorithm: str
    function: str
    run: int
    seed: int
    population: int
    iterations: int
    dimension: int


@dataclass(frozen=True)
class RunOutcome:
    """What one run reports back."""

    task: Task
    cost: float
    reached: int
    evaluations: int
    seconds: float


@dataclass(frozen=True)
class Row:
    """Summary of the runs of one algorithm on one function."""

    function: str
    title: str
    algorithm: str
    runs: int
    best: float
    mean: float
    std: float
    median: float
    worst: float
    reached_best_run: int
    reached_median: float
    evaluations: float
    seconds_mean: float
    seconds_median: float
    p_value: float | None


# --------------------------------------------------------------------------- running


def run_seed(base_seed: int, function: str, run: int) -> np.random.SeedSequence:
    """Seed of run ``run`` on ``function``: the same for every algorithm."""
    return np.random.SeedSequence(base_seed, spawn_key=(zlib.crc32(function.encode()), run))


def reached_iteration(history: np.ndarray) -> int:
    """1-based iteration at which the final best cost was first reached (0 if no history)."""
    if history.size == 0:
        return 0
    return int(np.argmax(history <= history[-1])) + 1


def run_batch(tasks: Sequence[Task]) -> list[RunOutcome]:
    """Run tasks of one algorithm on one function together (top level, for worker processes).

    The runs advance as one array (:meth:`Optimizer.minimize_batch`), each with its
    own seeded generator, so every outcome is bit for bit that of running the task
    alone; the seconds reported per run are the batch's time divided by its runs.
    """
    first = tasks[0]
    if any((t.algorithm, t.function) != (first.algorithm, first.function) for t in tasks):
        raise ValueError("a batch holds runs of one algorithm on one function")
    fn = get_function(first.function, first.dimension)
    optimizer = make_optimizer(
        first.algorithm, population=first.population, iterations=first.iterations
    )
    rngs = [np.random.default_rng(run_seed(t.seed, t.function, t.run)) for t in tasks]
    start = time.perf_counter()
    results = optimizer.minimize_batch(fn, fn.lower, fn.upper, rngs)
    seconds = (time.perf_counter() - start) / len(tasks)
    return [
        RunOutcome(t, r.cost, reached_iteration(r.history), r.evaluations, seconds)
        for t, r in zip(tasks, results, strict=True)
    ]


def run_task(task: Task) -> RunOutcome:
    """Run one task on its own (a batch of one)."""
    return run_batch([task])[0]


def batches(tasks: Sequence[Task]) -> list[list[Task]]:
    """``tasks`` grouped by (algorithm, function, settings), each group in the given order."""
    groups: dict[tuple[object, ...], list[Task]] = {}
    for t in tasks:
        key = (t.algorithm, t.function, t.seed, t.population, t.iterations, t.dimension)
        groups.setdefault(key, []).append(t)
    return list(groups.values())


class _RunsDone:
    """Advances a progress bar by the runs of each batch as the runner reports it done."""

    def __init__(self, bar: Progress, groups: Sequence[Sequence[Task]]) -> None:
        self.bar = bar
        self.sizes = iter([len(g) for g in groups])

    def update(self, n: float | None = 1) -> bool | None:
        return self.bar.update(next(self.sizes))


#: Relative CPU time of a batch per run, iteration, moth and variable, by plain function
#: and by algorithm (measured: the functions with a ``cos`` or ``sin`` per coordinate
#: cost about half a spiral step more). Only the order in which batches are handed to
#: the worker processes depends on it, never a result.
FUNCTION_WEIGHT = {
    "schwefel_2_21": 1.0,
    "rosenbrock": 1.0,
    "rastrigin": 1.5,
    "griewank": 1.5,
    "penalized_2": 1.5,
}
ALGORITHM_WEIGHT = {"mfo": 1.0, "tcsa_mfo": 1.15, "oltc_mfo": 1.2}


def batch_weight(group: Sequence[Task]) -> float:
    """The estimated CPU time of a batch, in arbitrary units (for the order of the work)."""
    t = group[0]
    size = len(group) * t.iterations * t.population * t.dimension
    function = FUNCTION_WEIGHT.get(t.function.removeprefix("shifted_"), 1.5)
    return size * function * ALGORITHM_WEIGHT.get(t.algorithm, 1.2)


def load_kernels(groups: Sequence[Sequence[Task]] | None = None) -> None:
    """Load (or compile) every compiled kernel the batches use, in this process.

    Two runs of two iterations of every algorithm on every function of ``groups``
    (None: all of them, at the paper's population and dimension): the worker
    processes forked afterwards find the kernels loaded, instead of each loading
    them (or, on a fresh cache, each compiling them at the same time).
    ``scripts/bootstrap`` calls it once after installing.
    """
    if groups is None:
        groups = [[Task(a, f, 0, 0, 30, 2, 30)] for f in FUNCTION_NAMES for a in ALGORITHMS]
    done: set[tuple[str, str, int, int]] = set()
    for group in groups:
        t = group[0]
        key = (t.algorithm, t.function, t.population, t.dimension)
        if key not in done:
            done.add(key)
            run_batch([dataclasses.replace(t, iterations=2, run=r) for r in range(2)])


def _import_statistics() -> None:
    import scipy.stats  # noqa: F401 - for ranksum_p, while the workers run


def run_all(tasks: Sequence[Task], workers: int, progress: bool) -> list[RunOutcome]:
    """Run ``tasks`` in batches (in ``workers`` processes if > 1) with a progress bar.

    With several workers the kernels are loaded first, in this process, and the
    batches are handed out largest first (:func:`batch_weight`), so that the last
    ones are small and the workers end together. Outcomes come back in the order
    of ``tasks``.
    """
    groups = batches(tasks)
    if workers > 1:
        groups.sort(key=batch_weight, reverse=True)
        load_kernels(groups)
    with progress_bar(len(tasks), "bench", "run", progress) as bar:
        outcomes = run_tasks(
            run_batch, groups, workers, _RunsDone(bar, groups), meanwhile=_import_statistics
        )
    done = {o.task: o for group in outcomes for o in group}
    return [done[t] for t in tasks]


# --------------------------------------------------------------------------- summary


def ranksum_p(a: Sequence[float], b: Sequence[float]) -> float:
    """Two-sided Wilcoxon rank-sum p-value of samples ``a`` and ``b`` (1.0 if identical)."""
    from scipy import stats  # 0.3 s to import: only when a table is made

    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if x.size == 0 or y.size == 0:
        return math.nan
    p = float(stats.ranksums(x, y).pvalue)
    return 1.0 if math.isnan(p) else p


def signed_rank_p(a: Sequence[float], b: Sequence[float]) -> float:
    """Two-sided Wilcoxon signed-rank p-value of the paired samples ``a`` and ``b``.

    ``a[i]`` and ``b[i]`` are one pair (the same seed). Pairs with a zero difference
    are dropped (Wilcoxon's own treatment); 1.0 if every pair ties, NaN without pairs
    or when the lengths differ.
    """
    from scipy import stats

    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if x.size == 0 or x.shape != y.shape:
        return math.nan
    if np.all(x == y):
        return 1.0
    p = float(stats.wilcoxon(x, y, zero_method="wilcox").pvalue)
    return 1.0 if math.isnan(p) else p


def summarize(
    outcomes: Iterable[RunOutcome], algorithms: Sequence[str], functions: Sequence[str]
) -> list[Row]:
    """One :class:`Row` per (function, algorithm), in the given orders."""
    groups: dict[tuple[str, str], list[RunOutcome]] = {}
    for o in outcomes:
        groups.setdefault((o.task.function, o.task.algorithm), []).append(o)
    rows: list[Row] = []
    for fname in functions:
        title = get_function(fname, 2).title
        reference = groups.get((fname, REFERENCE))
        for alg in algorithms:
            runs = sorted(groups[(fname, alg)], key=lambda o: o.task.run)
            costs = np.array([o.cost for o in runs])
            best = int(np.argmin(costs))
            p = None
            if reference is not None and alg != REFERENCE:
                p = ranksum_p([o.cost for o in reference], costs)
            seconds = np.array([o.seconds for o in runs])
            rows.append(
                Row(
                    function=fname,
                    title=title,
                    algorithm=alg,
                    runs=len(runs),
                    best=float(costs[best]),
                    mean=float(np.mean(costs)),
                    std=float(np.std(costs, ddof=1)) if len(runs) > 1 else 0.0,
                    median=float(np.median(costs)),
                    worst=float(np.max(costs)),
                    reached_best_run=runs[best].reached,
                    reached_median=float(np.median([o.reached for o in runs])),
                    evaluations=float(np.mean([o.evaluations for o in runs])),
                    seconds_mean=float(np.mean(seconds)),
                    seconds_median=float(np.median(seconds)),
                    p_value=p,
                )
            )
    return rows


CSV_FIELDS = (
    "function",
    "algorithm",
    "runs",
    "best",
    "mean",
    "std",
    "median",
    "worst",
    "iteration_best_run",
    "iteration_median",
    "evaluations_per_run",
    f"p_value_vs_{REFERENCE}",
)

SECONDS_FIELDS = ("function", "algorithm", "runs", "seconds_mean", "seconds_median")


def write_csv(rows: Sequence[Row], path: Path) -> None:
    """Write the results of ``rows`` to ``path`` (full precision, no timing)."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_FIELDS)
        for r in rows:
            w.writerow(
                [
                    r.function,
                    r.algorithm,
                    r.runs,
                    repr(r.best),
                    repr(r.mean),
                    repr(r.std),
                    repr(r.median),
                    repr(r.worst),
                    r.reached_best_run,
                    r.reached_median,
                    r.evaluations,
                    "" if r.p_value is None else repr(r.p_value),
                ]
            )


def write_seconds_csv(rows: Sequence[Row], path: Path) -> None:
    """Write the seconds per run of ``rows`` to ``path`` (a batch's time over its runs)."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(SECONDS_FIELDS)
        for r in rows:
            w.writerow(
                [
                    r.function,
                    r.algorithm,
                    r.runs,
                    f"{r.seconds_mean:.6f}",
                    f"{r.seconds_median:.6f}",
                ]
            )


def _e(v: float) -> str:
    return f"{v:.4e}"


def markdown_table(rows: Sequence[Row]) -> str:
    """The results as a Markdown table (no timing: the same runs give the same bytes)."""
    head = (
        "| Function | Algorithm | Best | Mean | Std | Median | Worst | Iter. best run "
        f"| Iter. median | Evals/run | p ({algorithm_label(REFERENCE)} vs) |"
    )
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        p = "—" if r.p_value is None else f"{r.p_value:.3g}"
        lines.append(
            f"| {r.title} | {r.algorithm} | {_e(r.best)} | {_e(r.mean)} | {_e(r.std)} "
            f"| {_e(r.median)} | {_e(r.worst)} | {r.reached_best_run} | {r.reached_median:g} "
            f"| {r.evaluations:.0f} | {p} |"
        )
    return "\n".join(lines) + "\n"


def seconds_table(rows: Sequence[Row]) -> str:
    """Seconds per run (mean over the runs of a batch) as a Markdown table."""
    lines = ["| Function | Algorithm | s/run |", "|---|---|---|"]
    lines += [f"| {r.title} | {r.algorithm} | {r.seconds_mean:.4f} |" for r in rows]
    return "\n".join(lines) + "\n"
