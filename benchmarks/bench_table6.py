"""Speed of the full Table 6 (``uavplan bench``): batched runs against runs one at a time.

    python benchmarks/bench_table6.py [--runs 20] [--iterations 1000] [--skip-process]
    python benchmarks/bench_table6.py --check-doc DIR [--write-doc]
    python benchmarks/bench_table6.py --baseline OTHER_CHECKOUT [--repeats 3]

1. For every (algorithm, function) of the table (3 x 10), in one process and
   interleaved: the R runs as one batch (``Optimizer.minimize_batch``, what the
   bench command does) and the same R runs one at a time (``minimize``, what it
   did before), each timed in CPU seconds (``time.process_time``). Every run's
   final cost, iteration of the final best and evaluation count must be equal
   (bit for bit) between the two; the script fails otherwise.
2. Unless ``--skip-process``: the command itself, ``python -m planner_core bench``
   with ``--workers 1`` and ``--workers 2``, as processes, wall and CPU time.

The machine's load average is printed: on a shared machine the wall times move
with it, the CPU times much less.

``--baseline OTHER`` runs the full default command (``python -m planner_core bench``,
two workers on two cores) of this checkout and of another one (``git archive main |
tar -x -C /tmp/base``), interleaved, ``--repeats`` times each, after one warm-up run
of each (numba's cache); it prints every run's wall and CPU seconds and the load
average, the ratios of the medians, and checks every run's output against the
committed table (as ``--check-doc``).

``--check-doc DIR`` compares the output of a full ``uavplan bench --out-dir DIR``
with the committed table: ``DIR/bench.csv`` must be byte for byte
``docs/bench-table6.csv`` and the results table of ``DIR/bench.md`` byte for byte
the one in ``docs/bench-table6.md`` (``--write-doc`` copies them into the docs
instead, so that ``git diff --exit-code docs/`` says whether anything moved).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from planner_core.evaluation.functions import FUNCTION_NAMES, get_function  # noqa: E402
from planner_core.evaluation.table6 import reached_iteration, run_seed  # noqa: E402
from planner_core.search.optimizers import ALGORITHMS, make_optimizer  # noqa: E402


def compare(runs: int, iterations: int) -> tuple[float, float, int]:
    """CPU seconds of the batches and of the single runs, and the runs compared."""
    batch_cpu = single_cpu = 0.0
    compared = 0
    for fname in FUNCTION_NAMES:
        fn = get_function(fname, 30)
        for alg in ALGORITHMS:
            opt = make_optimizer(alg, population=30, iterations=iterations)

            def rngs(fname: str = fname) -> list[np.random.Generator]:
                return [np.random.default_rng(run_seed(0, fname, r)) for r in range(runs)]

            t = time.process_time()
            batch = opt.minimize_batch(fn, fn.lower, fn.upper, rngs())
            batch_cpu += time.process_time() - t
            t = time.process_time()
            singles = [opt.minimize(fn, fn.lower, fn.upper, g) for g in rngs()]
            single_cpu += time.process_time() - t
            for r, (a, b) in enumerate(zip(batch, singles, strict=True)):
                got = (a.cost, reached_iteration(a.history), a.evaluations)
                want = (b.cost, reached_iteration(b.history), b.evaluations)
                if got != want:
                    raise SystemExit(f"{alg} on {fname}, run {r}: batch {got} != alone {want}")
                compared += 1
            print(f"  {fname:24s} {alg:9s} batch == one at a time for {runs} runs", flush=True)
    return batch_cpu, single_cpu, compared


def bench_process(
    workers: int | None,
    runs: int,
    iterations: int,
    checkout: Path = REPO,
    out_dir: Path | None = None,
) -> tuple[float, float]:
    """Wall and CPU seconds of ``python -m planner_core bench`` (cwd outside the checkout).

    ``workers`` None: the command's default (one per core); ``out_dir`` keeps the output.
    """
    with tempfile.TemporaryDirectory() as tmp:
        out = str(out_dir) if out_dir is not None else tmp
        cmd = [sys.executable, "-m", "planner_core", "bench", "--runs", str(runs),
               "--iterations", str(iterations), "--no-progress", "--out-dir", out]  # fmt: skip
        if workers is not None:
            cmd += ["--workers", str(workers)]
        env = {**os.environ, "PYTHONPATH": str(checkout)}
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, cwd=tmp, check=True, capture_output=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def compare_with(baseline: Path, repeats: int) -> None:
    """The full default bench of this checkout and of ``baseline``, interleaved."""
    variants = {"this": REPO, "baseline": baseline.resolve()}
    rows: dict[str, list[tuple[float, float]]] = {name: [] for name in variants}
    with tempfile.TemporaryDirectory() as tmp:
        for checkout in variants.values():  # warm numba's cache of each
            bench_process(None, 1, 2, checkout)
        for i in range(repeats):
            for name, checkout in variants.items():
                out = Path(tmp) / f"{name}{i}"
                wall, cpu = bench_process(None, 20, 1000, checkout, out)
                rows[name].append((wall, cpu))
                same_table = results_table((out / "bench.md").read_text()) == results_table(
                    DOC_MD.read_text()
                )
                same_csv = (out / "bench.csv").read_bytes() == DOC_CSV.read_bytes()
                print(
                    f"{name:8s} run {i + 1}: wall {wall:5.1f} s, CPU {cpu:5.1f} s, load average "
                    f"{os.getloadavg()[0]:.1f}; table identical: {same_table}; "
                    f"csv identical: {same_csv}",
                    flush=True,
                )
    for k, key in enumerate(("wall", "CPU")):
        this = statistics.median(r[k] for r in rows["this"])
        base = statistics.median(r[k] for r in rows["baseline"])
        print(f"median {key}: this {this:.1f} s, baseline {base:.1f} s, baseline / this "
              f"{base / this:.2f}x")  # fmt: skip


DOC_MD = REPO / "docs" / "bench-table6.md"
DOC_CSV = REPO / "docs" / "bench-table6.csv"
TABLE_HEAD = "| Function | Algorithm | Best |"


def results_table(markdown: str) -> str:
    """The results table of a ``bench.md`` (or of the doc): its lines from the header on."""
    lines = markdown.splitlines(keepends=True)
    start = next(i for i, line in enumerate(lines) if line.startswith(TABLE_HEAD))
    end = next((i for i in range(start, len(lines)) if not lines[i].startswith("|")), len(lines))
    return "".join(lines[start:end])


def check_doc(out_dir: Path, write: bool) -> None:
    """Compare (or with ``write`` copy) a bench run's table and CSV with the committed ones."""
    table = results_table((out_dir / "bench.md").read_text())
    csv_bytes = (out_dir / "bench.csv").read_bytes()
    doc = DOC_MD.read_text()
    if write:
        DOC_MD.write_text(doc.replace(results_table(doc), table))
        DOC_CSV.write_bytes(csv_bytes)
        print(f"wrote the table into {DOC_MD} and {DOC_CSV}")
        return
    same_table = results_table(doc) == table
    same_csv = DOC_CSV.read_bytes() == csv_bytes
    print(f"table identical: {same_table}; csv identical: {same_csv}")
    if not (same_table and same_csv):
        raise SystemExit(1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--iterations", type=int, default=1000)
    ap.add_argument("--skip-process", action="store_true")
    ap.add_argument("--check-doc", type=Path, metavar="DIR", help="a full bench's --out-dir")
    ap.add_argument("--write-doc", action="store_true", help="with --check-doc: copy, not compare")
    ap.add_argument("--baseline", type=Path, help="another checkout: full benches, interleaved")
    ap.add_argument("--repeats", type=int, default=3, help="with --baseline (default 3)")
    args = ap.parse_args()
    if args.check_doc is not None:
        check_doc(args.check_doc, args.write_doc)
        return
    if args.baseline is not None:
        compare_with(args.baseline, args.repeats)
        return
    print(f"load average before: {os.getloadavg()}")
    batch_cpu, single_cpu, n = compare(args.runs, args.iterations)
    print(
        f"\n{n} runs, bit for bit equal. CPU seconds: batches {batch_cpu:.1f}, one at a time "
        f"{single_cpu:.1f}: {single_cpu / batch_cpu:.2f}x"
    )
    if not args.skip_process:
        for workers in (1, 2):
            wall, cpu = bench_process(workers, args.runs, args.iterations)
            print(
                f"python -m planner_core bench --workers {workers}: wall {wall:.1f} s, "
                f"CPU {cpu:.1f} s (load average {os.getloadavg()[0]:.1f})"
            )
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
