"""Speed of the ``uavplan plan`` process against the planner's own time, and a baseline.

    python benchmarks/bench_plan.py [--repeats 5] [--baseline /path/to/other/checkout]

The mission is issue 21's: one UAV on an 80 km x 80 km map with an inline grid
DEM of 161 x 161 points (500 m; the synthetic hills of the ``easy`` comparison
scenario, seed 1, and its threats), 40 waypoints, 1000 iterations of OLTC-MFO
(``benchmarks/scenarios.py``). It is written once to a temporary file.

Each repeat runs, one after the other (interleaved, so that the machine's load
hits every variant alike):

- ``python -c "import numpy"``: the floor of any Python process here;
- ``uavplan plan`` of this checkout, of this checkout with ``UAVPLAN_AOT=0`` (the
  kernels on numba's JIT and its cache, not the ahead-of-time module of ``uavplan
  compile``), and of ``--baseline`` (another checkout, e.g. the main branch's
  worktree) if given, each as a fresh process (``python -m planner_core plan``,
  ``PYTHONPATH`` set to the checkout).

For every process it records the wall time, the CPU time (user + system, from
``getrusage`` of the children) and the planner's own time as the command
prints it (``planned in X s``: building the scenario, optimizing and checking
the route). The first repeat also warms the numba cache of each checkout and is
not counted. Every repeat also runs ``benchmarks/plan_phases.py`` (the same
command in a process with timers around its phases: imports, parsing and
validating the mission, building the scenario, loading the compiled kernels,
planning, building and writing the GeoJSON) and the table after the first one
gives each phase's median CPU and wall seconds, with what is left of the
process (interpreter start, exit). The machine's load average is printed before and after: on a
shared machine wall times move with it, CPU times much less.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

GRID_RESOLUTION_M = 500.0
PLANNED = re.compile(r"planned in ([0-9.]+) s")


def issue_mission() -> dict[str, Any]:
    """Issue 21's mission: the ``easy`` scenario of seed 1 on a 161 x 161 inline grid."""
    import numpy as np
    from scenarios import easy

    from planner_core.model.mission import SyntheticDem
    from planner_core.problem.scenario import load_terrain

    m = easy(1)
    dem = {**m["dem"], "resolution_m": GRID_RESOLUTION_M}
    terrain = load_terrain(SyntheticDem.model_validate(dem))
    assert terrain.shape == (161, 161), terrain.shape
    m["dem"] = {
        "kind": "grid",
        "heights": np.round(terrain.heights, 1).tolist(),
        "resolution_m": GRID_RESOLUTION_M,
        "corner": [0.0, 0.0],
    }
    m["crs"] = "EPSG:32633"
    m["origin"] = {"lon": 13.4, "lat": 52.5}
    m["name"] = "issue21-1uav"
    return m


def timed(cmd: list[str], env: dict[str, str], cwd: Path) -> tuple[float, float, str]:
    """Run ``cmd`` in ``cwd``; return its wall time, CPU time (s) and stdout.

    ``cwd`` must be outside every checkout: ``python -m`` puts it first on the path.
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if done.returncode not in (0, 1):  # 1: planned, but not feasible
        raise SystemExit(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr}")
    return wall, cpu, done.stdout


def env_for(checkout: Path, **extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(checkout)
    env.update(extra)
    return env


def summary(values: list[float]) -> str:
    return f"{statistics.median(values):.3f} (min {min(values):.3f})"


def print_phases(runs: list[dict[str, Any]]) -> None:
    """The median seconds of every phase of ``plan_phases.py`` over ``runs``."""
    names = list(runs[0]["phases"])
    calls = runs[0]["calls"]
    print("\n| phase of one plan process (plan_phases.py) | CPU | wall |")
    print("|---|---|---|")
    for name in names:
        cpu = statistics.median(r["phases"][name]["cpu"] for r in runs)
        wall = statistics.median(r["phases"][name]["wall"] for r in runs)
        note = f" ({calls[name]} calls)" if calls[name] > 1 else ""
        print(f"| {name}{note} | {cpu:.3f} | {wall:.3f} |")
    counted = [n for n in names if n != "kernel load"]  # inside "plan"
    rest_cpu = statistics.median(
        r["process"]["cpu"] - sum(r["phases"][n]["cpu"] for n in counted) for r in runs
    )
    rest_wall = statistics.median(
        r["process"]["wall"] - sum(r["phases"][n]["wall"] for n in counted) for r in runs
    )
    print(f"| rest: interpreter start and exit | {rest_cpu:.3f} | {rest_wall:.3f} |")
    total_cpu = statistics.median(r["process"]["cpu"] for r in runs)
    total_wall = statistics.median(r["process"]["wall"] for r in runs)
    print(f"| whole process | {total_cpu:.3f} | {total_wall:.3f} |")
    print(f"GeoJSON documents built per plan: {calls.get('geojson', 0)}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="counted repeats (default 5)")
    ap.add_argument("--baseline", type=Path, help="another checkout to compare with")
    args = ap.parse_args()
    py = sys.executable
    variants: dict[str, dict[str, str]] = {
        "this": env_for(REPO),
        "this, UAVPLAN_AOT=0": env_for(REPO, UAVPLAN_AOT="0"),
    }
    if args.baseline is not None:
        variants["baseline"] = env_for(args.baseline.resolve())
    with tempfile.TemporaryDirectory() as tmp:
        mission = Path(tmp) / "issue21-1uav.json"
        mission.write_text(json.dumps(issue_mission()), encoding="utf-8")
        print(f"mission: {mission.stat().st_size / 1000:.0f} kB; load before {os.getloadavg()}")
        phase_runs: list[dict[str, Any]] = []
        rows: dict[str, dict[str, list[float]]] = {
            name: {"wall": [], "cpu": [], "planner": []} for name in ["numpy", *variants]
        }
        for repeat in range(args.repeats + 1):
            wall, cpu, _ = timed([py, "-c", "import numpy"], env_for(REPO), Path(tmp))
            if repeat:
                rows["numpy"]["wall"].append(wall)
                rows["numpy"]["cpu"].append(cpu)
            phases_cmd = [py, str(REPO / "benchmarks" / "plan_phases.py"), str(mission),
                          str(Path(tmp) / "phases.geojson")]  # fmt: skip
            wall, cpu, stdout = timed(phases_cmd, env_for(REPO), Path(tmp))
            if repeat:
                report = json.loads(stdout.split("PHASES ", 1)[1])
                report["process"] = {"wall": wall, "cpu": cpu}
                phase_runs.append(report)
            for i, (name, env) in enumerate(variants.items()):
                out = Path(tmp) / f"variant{i}.geojson"
                cmd = [py, "-m", "planner_core", "plan", str(mission), "-o", str(out)]
                wall, cpu, stdout = timed([*cmd, "--no-progress"], env, Path(tmp))
                match = PLANNED.search(stdout)
                if match is None:
                    raise SystemExit(f"no 'planned in' in the output of {name}:\n{stdout}")
                if repeat:
                    rows[name]["wall"].append(wall)
                    rows[name]["cpu"].append(cpu)
                    rows[name]["planner"].append(float(match.group(1)))
        routes = [
            [f["geometry"] for f in json.loads(p.read_text())["features"]]
            for p in sorted(Path(tmp).glob("variant*.geojson"))
        ]
        print(f"same routes in every variant: {all(r == routes[0] for r in routes)}")
        numba = [r["numba_imported"] for r in phase_runs if "numba_imported" in r]
        print(f"plan_phases.py: numba imported in {sum(numba)} of {len(numba)} runs")
    print(f"load after {os.getloadavg()}; {args.repeats} repeats, median (min), seconds\n")
    print("| process | wall | CPU (user + sys) | planner's own (wall) | wall - planner |")
    print("|---|---|---|---|---|")
    for name, r in rows.items():
        planner = summary(r["planner"]) if r["planner"] else "-"
        rest = (
            summary([w - p for w, p in zip(r["wall"], r["planner"], strict=True)])
            if r["planner"]
            else "-"
        )
        label = "python -c 'import numpy'" if name == "numpy" else f"uavplan plan ({name})"
        print(f"| {label} | {summary(r['wall'])} | {summary(r['cpu'])} | {planner} | {rest} |")
    print_phases(phase_runs)
    for other in variants:
        if other == "this":
            continue
        for key in ("wall", "cpu"):
            ratio = statistics.median(rows[other][key]) / statistics.median(rows["this"][key])
            print(f"\n{other} / this, median {key}: {ratio:.2f}x", end="")
    print()


if __name__ == "__main__":
    main()
