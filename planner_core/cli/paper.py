"""Reproduce the paper's Table 8: each optimizer under each constraint handling and start.

    uavplan paper [--quick] [--seeds N] [--handlings a,b] [--starts a,b] [--workers N]

Plans one UAV (``--mission``, default the paper's ``examples/paper-1uav.json``;
``--uav``) with MFO, TCSA-MFO and OLTC-MFO, ``--seeds`` seeds each, under every
constraint handling (count, graded, violation, feasibility) and start (random,
geometric, reference) asked for, and writes ``<stem>.md`` and ``<stem>.csv`` to
``--out-dir``. See :mod:`planner_core.evaluation.paper`. Exit code 0, 2 on bad
arguments.
"""

from __future__ import annotations

import argparse
import time
from datetime import UTC, datetime
from pathlib import Path

from pydantic import ValidationError

from planner_core.cli.options import at_least, choose
from planner_core.errors import InputError, OptimizerError
from planner_core.evaluation.paper import (
    BAR_FEASIBLE,
    BAR_P,
    BAR_RATIO,
    PAPER_FIELDS,
    PAPER_LENGTHS_KM,
    STARTS,
    bar_table,
    paper_table,
    paper_tasks,
    q_floor,
    summarize_paper,
)
from planner_core.evaluation.quality import (
    HANDLINGS,
    Case,
    case_reference,
    case_scenario,
    run_all,
    write_csv,
)
from planner_core.evaluation.runner import machine_description, progress_bar
from planner_core.model.mission import EpsilonSettings, load_mission
from planner_core.search.optimizers import ALGORITHMS, REFERENCE_ALGORITHM, make_optimizer

QUICK_SEEDS = 3
QUICK_ITERATIONS = 60


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the ``paper`` options to ``p``."""
    p.add_argument(
        "--mission",
        type=Path,
        default=Path("examples/paper-1uav.json"),
        help="mission file (default examples/paper-1uav.json)",
    )
    p.add_argument("--uav", default=None, help="UAV id (default the mission's first)")
    p.add_argument(
        "--seeds", type=int, help=f"seeds per row (default 20; {QUICK_SEEDS} with --quick)"
    )
    p.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument(
        "--iterations",
        type=int,
        help=f"override the mission's iterations ({QUICK_ITERATIONS} with --quick)",
    )
    p.add_argument(
        "--algorithms",
        default="all",
        help=f"comma-separated names or 'all' ({','.join(ALGORITHMS)})",
    )
    p.add_argument(
        "--handlings", default="all", help=f"comma-separated: {', '.join(HANDLINGS)} or 'all'"
    )
    p.add_argument("--starts", default="all", help=f"comma-separated: {', '.join(STARTS)} or 'all'")
    p.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    p.add_argument("--out-dir", type=Path, default=Path("out/paper"), help="default out/paper")
    p.add_argument("--stem", default="paper-table8", help="output file stem (default paper-table8)")
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"CI-sized: {QUICK_SEEDS} seeds of {QUICK_ITERATIONS} iterations",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--oltc-param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="an OLTC-MFO parameter (planner.params) for OLTC-MFO's runs only, e.g. "
        "chaos_weight_min=1e-4; repeatable",
    )
    p.add_argument(
        "--epsilon",
        default=None,
        metavar="QUANTILE,FRACTION,EXPONENT",
        help="the epsilon handling's level (default 0.2,0.5,2: planner.constraints.epsilon's "
        "defaults)",
    )


def epsilon_level(text: str | None) -> EpsilonSettings | None:
    """``QUANTILE,FRACTION,EXPONENT`` as an epsilon level (None: the defaults).

    Raises
    ------
    InputError
        ``--epsilon`` for anything but three numbers in their ranges.
    """
    if text is None:
        return None
    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if len(values) != 3:
        raise InputError("--epsilon", f"expected QUANTILE,FRACTION,EXPONENT, got {text!r}")
    try:
        return EpsilonSettings(quantile=values[0], fraction=values[1], exponent=values[2])
    except ValidationError as exc:
        err = exc.errors()[0]
        raise InputError("--epsilon", f"{err['loc'][0]}: {err['msg']}") from None


def _value(text: str) -> float | int | bool:
    """A parameter value: true/false, an integer, or a real number."""
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    try:
        return int(text)
    except ValueError:
        return float(text)


def oltc_params(items: list[str]) -> dict[str, float | int | bool]:
    """``NAME=VALUE`` items as OLTC-MFO's parameters, checked by building the optimizer.

    Raises
    ------
    InputError
        ``--oltc-param`` for a malformed item, an unknown name or a bad value.
    """
    params: dict[str, float | int | bool] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise InputError("--oltc-param", f"expected NAME=VALUE, got {item!r}")
        try:
            params[name.strip()] = _value(text.strip())
        except ValueError:
            raise InputError("--oltc-param", f"{name.strip()}: not a number: {text!r}") from None
    try:
        make_optimizer(REFERENCE_ALGORITHM, **params)
    except OptimizerError as exc:
        raise InputError("--oltc-param", str(exc)) from None
    return params


def run(args: argparse.Namespace) -> int:
    """Entry point of ``uavplan paper``."""
    seeds = args.seeds if args.seeds is not None else (QUICK_SEEDS if args.quick else 20)
    iterations = (
        args.iterations
        if args.iterations is not None
        else (QUICK_ITERATIONS if args.quick else None)
    )
    at_least("--seeds", seeds, 1)
    at_least("--iterations", iterations, 1)
    at_least("--workers", args.workers, 1)
    at_least("--first-seed", args.first_seed, 0)
    algorithms = choose("--algorithms", args.algorithms, ALGORITHMS, "algorithm")
    handlings = choose("--handlings", args.handlings, list(HANDLINGS))
    starts = choose("--starts", args.starts, list(STARTS))
    extra = oltc_params(args.oltc_param)
    level = epsilon_level(args.epsilon)
    mission = load_mission(args.mission)
    ids = [u.id for u in mission.uavs]
    uav = args.uav or ids[0]
    if uav not in ids:
        raise InputError("--uav", f"no UAV {uav!r} in {args.mission}; choose from {', '.join(ids)}")
    case = Case(args.mission.stem, mission, args.mission.parent, uav)

    started = datetime.now(UTC)
    wall = time.perf_counter()
    ref = case_reference(case)
    seed_list = list(range(args.first_seed, args.first_seed + seeds))
    tasks = paper_tasks(case, handlings, starts, algorithms, seed_list, iterations, extra, level)
    with progress_bar(len(tasks), "paper", "plan", not args.no_progress) as bar:
        outcomes = run_all(tasks, args.workers, bar)
    wall = time.perf_counter() - wall
    floor = q_floor(case_scenario(case).uav(uav).problem, ref.bound)
    rows = summarize_paper(outcomes, ref.bound, handlings, starts, algorithms, floor)

    command = (
        f"uavplan paper --mission {args.mission} --uav {uav} --seeds {seeds}"
        f" --first-seed {args.first_seed}"
        + (f" --iterations {iterations}" if iterations is not None else "")
        + f" --algorithms {','.join(algorithms)} --handlings {','.join(handlings)}"
        + f" --starts {','.join(starts)} --workers {args.workers}"
        + f" --out-dir {args.out_dir} --stem {args.stem}"
        + "".join(f" --oltc-param {k}={v}" for k, v in extra.items())
        + (f" --epsilon {args.epsilon}" if level is not None else "")
    )
    eps = level or EpsilonSettings()
    budget = f"{iterations} iterations" if iterations is not None else "the mission's iterations"
    planner = mission.planner
    paper = ", ".join(f"{a} {PAPER_LENGTHS_KM[a]:.2f} km" for a in algorithms)
    text = (
        f"# Table 8 reproduced: {case.name}/{uav}\n\n"
        f"- Command: `{command}`\n"
        f"- Date: {started.isoformat(timespec='seconds')}\n"
        f"- Machine: {machine_description()}\n"
        f"- Settings: {seeds} seeds per row; {budget} (mission: population "
        f"{planner.population}, {planner.iterations} iterations, {planner.waypoints} "
        f"waypoints); {args.workers} worker(s); wall time {wall:.1f} s\n"
        + (
            "- OLTC-MFO's own parameters: "
            + ", ".join(f"`{k}` = {v}" for k, v in extra.items())
            + " (the baselines run with their defaults)\n"
            if extra
            else ""
        )
        + f"- Floor of Q (2 x bound + 2 x segments x min_agl_m): {floor:.6g}\n"
        f"- Lower bound (horizontal): {ref.bound / 1000:.3f} km; straight line "
        f"{ref.straight / 1000:.3f} km; reference route {ref.reference_length / 1000:.3f} km\n"
        f"- The paper's Table 8 (its own terrain, not published): {paper}\n\n"
        "## How to read this\n\n"
        "- *Handling*: `count` is the paper's penalty (eq. 8, gamma times the number of "
        "violated constraints); `graded` adds how far each is violated, squashed into [0, 1); "
        "`violation` is gamma times the total normalised violation; `feasibility` is Deb's "
        'rules on that violation (`planner.constraints.mode = "feasibility"`), each threat '
        "measured by its chord plus the segments' intrusion depths (`threat_measure` "
        '`"chord_depth"`, the axis encoding\'s default); `chord` is the same with the chord '
        'alone (`threat_measure = "chord"`); `epsilon` is `feasibility` with the '
        f"epsilon level (`planner.constraints.epsilon`: quantile {eps.quantile:g}, fraction "
        f"{eps.fraction:g}, exponent {eps.exponent:g}).\n"
        "- *Start*: `random` is the paper's initial population (uniform in the box; Tent "
        'chaos for TCSA-MFO); `geometric` is `planner.initialization = "geometric"` (smooth '
        "random routes near the axis in the height band); `reference` is the warm start (the "
        "reference planner's route as the first moth).\n"
        "- *Feasible*: the feasibility report's verdict. *Ratio*: horizontal length over the "
        "lower bound. *Q*: eq. 8 with the count penalty and the mission's weights, the same "
        "yardstick whatever the handling. *p Q*, *p length*: two-sided Wilcoxon rank-sum "
        "p-values of OLTC-MFO against the row's algorithm, same handling and start; *p Q "
        "paired*: the two-sided Wilcoxon signed-rank p-value on Q with run s of OLTC-MFO and "
        "run s of the row's algorithm as a pair (with the geometric start, run s of every "
        "algorithm starts from the same population: the pairs differ only by the "
        "algorithm; *Met, paired* is the bar with these p-values). *Q below "
        "seed*: how much the refinement lowered Q below the warm start's seed (median, %); "
        "*gap to floor closed*: that gain as a share of the seed's Q minus the floor of Q "
        "(what any refinement could gain at most).\n\n"
        f"## OLTC-MFO against the bar (feasible in >= {BAR_FEASIBLE * 20:.0f}/20, median "
        f"ratio <= {BAR_RATIO}, lower Q than each baseline with p < {BAR_P})\n\n"
        + bar_table(rows)
        + "\n## Results\n\n"
        + paper_table(rows)
    )
    out: Path = args.out_dir
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{args.stem}.md").write_text(text)
    write_csv(rows, PAPER_FIELDS, out / f"{args.stem}.csv")
    print(text, end="")
    print(f"\nwrote {out / (args.stem + '.md')} and {args.stem}.csv ({wall:.1f} s)")
    return 0
