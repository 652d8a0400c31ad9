"""Plan a mission file offline: every UAV in parallel, coordinated, written as GeoJSON.

    uavplan plan mission.json -o plan.geojson [--png plan.png] [--qgc DIR] [--kml plan.kml]

Exit code 0 when the plan is feasible, 1 when it was planned but some
constraint or the coordination could not be met (the GeoJSON says which), and 2
on bad input (with a one-line reason).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from planner_core.errors import InputError
from planner_core.model.mission import Mission, load_mission
from planner_core.model.terrain.remote import RemoteAccess, default_cache_dir
from planner_core.outputs.exports import qgc_for_uav
from planner_core.outputs.geojson import plan_to_geojson
from planner_core.outputs.qgc import dumps_plan
from planner_core.pipeline.mission import MissionPlan, Overrides, plan_mission
from planner_core.search.optimizers import ALGORITHMS

#: Run as its process's own command, ``uavplan plan`` ends without the interpreter's
#: teardown once its files are written (:func:`planner_core.cli.main._exit_at_once`).
EXIT_AT_ONCE = True


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("mission", type=Path, help="the mission document (JSON)")
    add_output_arguments(p)


def add_output_arguments(p: argparse.ArgumentParser) -> None:
    """The options of planning and writing a plan (shared with ``uavplan replan``)."""
    p.add_argument("-o", "--output", type=Path, required=True, help="GeoJSON plan to write")
    p.add_argument("--png", type=Path, help="also render the plan to this PNG")
    p.add_argument("--qgc", type=Path, metavar="DIR", help="also write <uav>.plan files here")
    p.add_argument("--kml", type=Path, help="also write the plan as KML (routes, zones, threats)")
    p.add_argument("--workers", type=int, help="processes planning UAVs in parallel")
    p.add_argument("--algorithm", help=f"override planner.algorithm ({', '.join(ALGORITHMS)})")
    p.add_argument("--seed", type=int, help="override planner.seed")
    p.add_argument("--iterations", type=int, help="override planner.iterations")
    p.add_argument("--population", type=int, help="override planner.population")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")


def _check_overrides(args: argparse.Namespace) -> None:
    if args.algorithm is not None and args.algorithm not in ALGORITHMS:
        raise InputError(
            "--algorithm",
            f"unknown algorithm {args.algorithm!r}; choose one of " + ", ".join(ALGORITHMS),
        )
    for name in ("iterations", "population", "workers"):
        value = getattr(args, name)
        if value is not None and value < (2 if name == "population" else 1):
            raise InputError(f"--{name}", f"must be at least {2 if name == 'population' else 1}")
    if args.seed is not None and args.seed < 0:
        raise InputError("--seed", "must be non-negative")


class _Bars:
    """One tqdm bar per UAV, fed from the planner's progress callback."""

    def __init__(self, ids: list[str], total: int, enabled: bool) -> None:
        self.bars: dict[str, Any] = {}
        if not enabled:
            return
        from tqdm import tqdm

        for i, uid in enumerate(ids):
            self.bars[uid] = tqdm(
                total=total,
                position=i,
                desc=f"{uid:>8s}",
                unit="it",
                leave=True,
                dynamic_ncols=True,
                file=sys.stderr,
            )

    def update(self, uid: str, iteration: int, cost: float) -> None:
        bar = self.bars.get(uid)
        if bar is not None:
            bar.update(iteration - bar.n)
            bar.set_postfix_str(f"best {cost:.6g}", refresh=False)

    def close(self) -> None:
        for bar in self.bars.values():
            bar.close()


_REPLANNED = {
    "kept": "keeps the rest of its route",
    "section": "keeps its route but the section that meets a new threat, planned again",
    "whole": "has the rest of its route planned anew",
}


def _summary(plan: MissionPlan, seconds: float) -> str:
    lines = []
    for r in plan.routes:
        s = plan.schedule(r.uav_id)
        rep = r.report
        status = "feasible" if rep.feasible else "VIOLATES " + ", ".join(rep.violated)
        speed = (
            f", {s.speed_mps:.1f} m/s, departs {s.departure_s:.0f} s, arrives {s.arrival_s:.1f} s"
            if s
            else ""
        )
        lines.append(
            f"  {r.uav_id}: {rep.length_m / 1000:.3f} km{speed}, {status} "
            f"({r.method or r.algorithm}, {r.iterations} it, {r.seconds:.2f} s)"
        )
        if r.infeasibility is not None:
            lines.append(
                f"    {r.uav_id} cannot be planned feasibly: {r.infeasibility['statement']}"
            )
    tc = plan.coordination
    if tc is not None:
        common = tc.mode == "simultaneous_arrival" and not any(tc.offsets_s)
        if tc.feasible and tc.common_window is not None and common:
            lines.append(
                f"  common window {tc.common_window.earliest_s:.1f}-"
                f"{tc.common_window.latest_s:.1f} s, arrival at {tc.arrival_s:.1f} s"
            )
        elif tc.feasible:
            lines.append(f"  {tc.mode}: last arrival at {tc.mission_end_s:.1f} s")
        lines.extend(f"  {note}" for note in tc.notes if note.startswith("arrival order"))
        for reason in tc.reasons:
            lines.append(f"  no {tc.mode.replace('_', ' ')}: {reason}")
    if plan.separation is not None:
        lines.append(
            f"  separation: min {plan.separation.min_distance_m:.0f} m, "
            f"{len(plan.separation.conflicts)} conflict(s) left"
        )
    for action in plan.actions:
        lines.append(f"  resolved: {action}")
    for note in plan.notes:
        if note.startswith("the parent's"):
            lines.append(f"  replan: {note}")
    for r in plan.routes:
        if "replan" in r.extra:
            lines.append(f"  replan: {r.uav_id} {_REPLANNED[r.extra['replan']]}")
    lines.append(f"  {'feasible' if plan.feasible else 'NOT feasible'}; planned in {seconds:.2f} s")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    _check_overrides(args)
    mission = load_mission(args.mission)
    return plan_and_write(mission, args.mission.resolve().parent, args)


def plan_and_write(mission: Mission, base_dir: Path, args: argparse.Namespace) -> int:
    """Plan ``mission``, write the GeoJSON (and ``--png``, ``--qgc``), print the summary.

    ``args`` holds the options of :func:`add_arguments` but the mission file.
    Returns the exit code: 0 when the plan is feasible, else 1.
    """
    overrides = Overrides(args.algorithm, args.seed, args.iterations, args.population)
    total = args.iterations or mission.planner.iterations
    bars = _Bars([u.id for u in mission.uavs], total, not args.no_progress and sys.stderr.isatty())
    t0 = time.perf_counter()
    try:
        plan = plan_mission(
            mission,
            base_dir,
            overrides=overrides,
            workers=args.workers,
            progress=bars.update,
            remote=RemoteAccess(cache_dir=default_cache_dir()),
        )
    finally:
        bars.close()
    seconds = time.perf_counter() - t0
    doc = plan_to_geojson(plan)
    if doc["mission"]["dem"]["kind"] == "file":  # keep the plan renderable from elsewhere
        dem_path = Path(doc["mission"]["dem"]["path"])
        if not dem_path.is_absolute():
            doc["mission"]["dem"]["path"] = str((base_dir / dem_path).resolve())
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(doc, allow_nan=False), encoding="utf-8")
    written = [str(args.output)]
    if args.qgc is not None:
        args.qgc.mkdir(parents=True, exist_ok=True)
        for r in plan.routes:
            path = args.qgc / f"{mission.name}-{r.uav_id}.plan"
            path.write_text(dumps_plan(qgc_for_uav(doc, r.uav_id)), encoding="utf-8")
            written.append(str(path))
    if args.kml is not None:
        from planner_core.outputs.kml import plan_to_kml

        args.kml.parent.mkdir(parents=True, exist_ok=True)
        args.kml.write_text(plan_to_kml(doc), encoding="utf-8")
        written.append(str(args.kml))
    if args.png is not None:
        from planner_core.outputs.render import render_plan

        render_plan(
            doc, args.png, base_dir=base_dir, remote=RemoteAccess(cache_dir=default_cache_dir())
        )
        written.append(str(args.png))
    print(f"{mission.name}: {len(plan.routes)} UAV(s)")
    print(_summary(plan, seconds))
    print("wrote " + ", ".join(written))
    return 0 if plan.feasible else 1
