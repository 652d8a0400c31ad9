"""The paper's Table 8 reproduced: MFO, TCSA-MFO and OLTC-MFO under each constraint handling.

For one UAV of one mission (the paper's single-UAV scenario by default), every
algorithm plans with ``seeds`` seeds under each constraint handling
(:data:`planner_core.evaluation.quality.HANDLINGS`: the paper's ``count``
penalty, the ``graded`` and continuous ``violation`` penalties, Deb's
``feasibility`` rules) and each start (:data:`STARTS`: the paper's ``random``
initial population, the ``geometric`` one of :mod:`planner_core.problem.initial`,
and the ``reference`` warm start). Per handling, start and algorithm: the share
of feasible routes (the feasibility report), the median horizontal length and
its ratio to the lower bound, the median cost ``Q`` (eq. 8 with the count
penalty, the same yardstick for every handling) and the two-sided Wilcoxon
rank-sum p-values of OLTC-MFO against each baseline on ``Q`` and on length.
Run ``s`` of every algorithm and handling uses seed ``s``; results do not depend
on the number of worker processes.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planner_core.evaluation.quality import (
    Case,
    Outcome,
    Task,
)
from planner_core.evaluation.table6 import ranksum_p, signed_rank_p
from planner_core.model.mission import EpsilonSettings
from planner_core.problem.objective import RouteProblem
from planner_core.search.optimizers import ALGORITHMS, REFERENCE_ALGORITHM, algorithm_label

#: Starts by name: ``(planner.warm_start, planner.initialization)``.
STARTS: dict[str, tuple[str, str]] = {
    "random": ("none", "random"),
    "geometric": ("none", "geometric"),
    "reference": ("reference", "random"),
}
#: The paper's Table 8 route lengths (km) on its own, unpublished terrain.
PAPER_LENGTHS_KM: dict[str, float] = {"mfo": 783.66, "tcsa_mfo": 760.12, "oltc_mfo": 738.29}
#: The issue's bar for OLTC-MFO without the warm start.
BAR_FEASIBLE = 18 / 20
BAR_RATIO = 1.05
BAR_P = 0.05


def paper_tasks(
    case: Case,
    handlings: Sequence[str],
    starts: Sequence[str],
    algorithms: Sequence[str],
    seeds: Sequence[int],
    iterations: int | None = None,
    oltc_params: dict[str, float | int | bool] | None = None,
    epsilon: EpsilonSettings | None = None,
) -> list[Task]:
    """One task per handling, start, algorithm and seed, in that order.

    ``oltc_params`` are added to OLTC-MFO's ``planner.params`` (its options the
    baselines do not have, e.g. ``chaos_weight_min``); ``epsilon`` is the level of
    the ``epsilon`` handling for every algorithm (None: the defaults).
    """
    extra = tuple(sorted((oltc_params or {}).items()))
    tasks = []
    for h in handlings:
        for st in starts:
            warm, init = STARTS[st]
            for a in algorithms:
                params = extra if a == REFERENCE_ALGORITHM else ()
                for s in seeds:
                    tasks.append(
                        Task(
                            case,
                            a,
                            s,
                            warm,
                            iterations,
                            None,
                            handling=h,
                            initialization=init,
                            params=params,
                            epsilon=epsilon,
                        )
                    )
    return tasks


def start_name(o: Outcome) -> str:
    """The :data:`STARTS` name of an outcome."""
    for name, (warm, init) in STARTS.items():
        if (o.warm_start, o.initialization) == (warm, init):
            return name
    raise ValueError(f"no start named for warm_start={o.warm_start!r} and {o.initialization!r}")


@dataclass(frozen=True)
class PaperRow:
    """The runs of one algorithm under one handling and start (lengths horizontal, m)."""

    handling: str
    start: str
    algorithm: str
    runs: int
    feasible: int
    median_length: float
    median_ratio: float
    min_ratio: float
    max_ratio: float
    median_q: float
    median_height_cost: float
    median_seconds: float
    p_q: float | None
    p_length: float | None
    p_q_paired: float | None  # signed-rank on Q, OLTC-MFO's run and this one paired by seed
    median_q_gain: float  # % below the warm start's seed (NaN without one)
    median_gain_share: float  # % of the seed's gap to the floor of Q closed (NaN without seed)

    @property
    def meets_bar(self) -> bool:
        """Feasible in >= 18/20 and the median ratio within 1.05 (the p-values apart)."""
        return self.feasible >= BAR_FEASIBLE * self.runs and self.median_ratio <= BAR_RATIO


def q_floor(problem: RouteProblem, bound: float) -> float:
    """A lower bound of ``Q`` over feasible routes: ``mu1*2*bound + mu2*2*(D+1)*min_agl``.

    The 3-D length is at least the horizontal one, at least ``bound``; every
    segment's mean height above ground is at least ``min_agl``.
    """
    w = problem.weights
    segments = problem.encoding.n_waypoints + 1
    return w.range * 2.0 * bound + w.height * 2.0 * segments * problem.limits.min_agl


def _median(values: np.ndarray) -> float:
    return math.nan if np.all(np.isnan(values)) else float(np.nanmedian(values))


def paired_p(reference: Sequence[Outcome], runs: Sequence[Outcome]) -> float:
    """Signed-rank p on Q of the runs of the two algorithms that share a seed.

    With the geometric start (and, for MFO against OLTC-MFO, the random one)
    run ``s`` of every algorithm starts from the same initial population, so the
    pairs share their start: this test asks whether, from the same start,
    OLTC-MFO ends lower, without the spread between starts that the rank-sum
    test counts as noise. NaN when no seed is shared.
    """
    mine = {o.seed: o.q for o in reference}
    theirs = {o.seed: o.q for o in runs}
    seeds = sorted(mine.keys() & theirs.keys())
    if not seeds:
        return math.nan
    return signed_rank_p([mine[s] for s in seeds], [theirs[s] for s in seeds])


def summarize_paper(
    outcomes: Sequence[Outcome],
    bound: float,
    handlings: Sequence[str],
    starts: Sequence[str],
    algorithms: Sequence[str],
    floor: float = math.nan,
) -> list[PaperRow]:
    """One :class:`PaperRow` per handling, start and algorithm, in the orders given.

    ``floor`` is :func:`q_floor`, for the share of the possible gain the refinement closes.
    """
    groups: dict[tuple[str, str, str], list[Outcome]] = {}
    for o in outcomes:
        groups.setdefault((o.handling, start_name(o), o.algorithm), []).append(o)
    rows = []
    for h in handlings:
        for st in starts:
            ref = groups.get((h, st, REFERENCE_ALGORITHM))
            for a in algorithms:
                runs = sorted(groups[(h, st, a)], key=lambda o: o.seed)
                length = np.array([o.horizontal_length for o in runs])
                q = np.array([o.q for o in runs])
                gain = np.array([100.0 * (1.0 - o.q / o.seed_q) for o in runs])
                share = np.array([100.0 * (o.seed_q - o.q) / (o.seed_q - floor) for o in runs])
                p_q = p_len = p_pair = None
                if ref is not None and a != REFERENCE_ALGORITHM:
                    p_q = ranksum_p([o.q for o in ref], q)
                    p_len = ranksum_p([o.horizontal_length for o in ref], length)
                    p_pair = paired_p(ref, runs)
                rows.append(
                    PaperRow(
                        handling=h,
                        start=st,
                        algorithm=a,
                        runs=len(runs),
                        feasible=sum(o.feasible for o in runs),
                        median_length=float(np.median(length)),
                        median_ratio=float(np.median(length / bound)),
                        min_ratio=float(length.min() / bound),
                        max_ratio=float(length.max() / bound),
                        median_q=float(np.median(q)),
                        median_height_cost=float(np.median([o.height_cost for o in runs])),
                        median_seconds=float(np.median([o.seconds for o in runs])),
                        p_q=p_q,
                        p_length=p_len,
                        p_q_paired=p_pair,
                        median_q_gain=_median(gain),
                        median_gain_share=_median(share),
                    )
                )
    return rows


PAPER_FIELDS = tuple(f.name for f in dataclasses.fields(PaperRow))


def _p(v: float | None) -> str:
    return "—" if v is None else f"{v:.3g}"


def paper_table(rows: Sequence[PaperRow]) -> str:
    """The rows as a Markdown table."""
    lines = [
        "| Handling | Start | Algorithm | Feasible | Median km | Ratio median (min to max) "
        "| Median Q | Median height cost km | p Q | p length | p Q paired | Q below seed % "
        "| Gap to floor closed % | s/run |",
        "|" + "---|" * 14,
    ]
    for r in rows:
        gain = " | ".join(
            "—" if math.isnan(g) else f"{g:.3g}" for g in (r.median_q_gain, r.median_gain_share)
        )
        lines.append(
            f"| {r.handling} | {r.start} | {r.algorithm} | {r.feasible}/{r.runs} "
            f"| {r.median_length / 1000:.1f} "
            f"| {r.median_ratio:.4f} ({r.min_ratio:.4f} to {r.max_ratio:.4f}) "
            f"| {r.median_q:.6g} | {r.median_height_cost / 1000:.2f} | {_p(r.p_q)} "
            f"| {_p(r.p_length)} | {_p(r.p_q_paired)} | {gain} | {r.median_seconds:.2f} |"
        )
    return "\n".join(lines) + "\n"


def bar_table(rows: Sequence[PaperRow]) -> str:
    """OLTC-MFO against the issue's bar, per handling and start.

    *Bar met* takes the rank-sum p-values (the runs as independent samples);
    *met, paired* the signed-rank ones (run ``s`` of each algorithm paired by its
    shared start, :func:`paired_p`).
    """
    by = {(r.handling, r.start, r.algorithm): r for r in rows}
    baselines = [a for a in ALGORITHMS if a != REFERENCE_ALGORITHM]
    lines = [
        "| Handling | Start | Feasible (>= 18/20) | Median ratio (<= 1.05) | "
        + "".join(f"p Q vs {algorithm_label(b)} (< 0.05) | " for b in baselines)
        + "".join(f"paired p Q vs {algorithm_label(b)} | " for b in baselines)
        + f"{algorithm_label(REFERENCE_ALGORITHM)}'s Q lower | Bar met | Met, paired |",
        "|" + "---|" * (7 + 2 * len(baselines)),
    ]
    for r in rows:
        if r.algorithm != REFERENCE_ALGORITHM:
            continue
        ps, paired, lower = [], [], []
        for base in baselines:
            other = by.get((r.handling, r.start, base))
            if other is None:
                continue
            ps.append(other.p_q)
            paired.append(other.p_q_paired)
            lower.append(r.median_q < other.median_q)
        complete = len(ps) == len(baselines)

        def below(values: list[float | None]) -> bool:
            return all(p is not None and p < BAR_P for p in values)

        met = r.meets_bar and below(ps) and all(lower) and complete
        met_paired = r.meets_bar and below(paired) and all(lower) and complete
        dash = " | ".join("—" for _ in baselines)
        cells = " | ".join(_p(p) for p in ps) if complete else dash
        paired_cells = " | ".join(_p(p) for p in paired) if complete else dash
        lines.append(
            f"| {r.handling} | {r.start} | {r.feasible}/{r.runs} | {r.median_ratio:.4f} "
            f"| {cells} | {paired_cells} | {'yes' if all(lower) else 'no'} "
            f"| {'**yes**' if met else 'no'} | {'**yes**' if met_paired else 'no'} |"
        )
    return "\n".join(lines) + "\n"
