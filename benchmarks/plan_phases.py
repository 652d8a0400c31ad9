"""Where the time of one ``uavplan plan`` process goes, phase by phase (CPU and wall).

    python benchmarks/plan_phases.py MISSION.json OUT.geojson

Runs ``uavplan plan MISSION -o OUT --no-progress --workers 1`` through
``planner_core.cli.main.main()`` in this process, exactly as ``python -m
planner_core plan`` does, with timers
around its phases (each a function the command calls; nothing else is changed):

- ``import``: importing the command's modules (``planner_core.cli.main`` and what
  ``plan`` imports when the parser is built);
- ``parse``: ``load_mission`` (reading the JSON, validating it, the inline grid);
- ``scenario``: ``build_scenario`` (terrain, threats, frames);
- ``kernel load``: the first call of each compiled kernel in the process (loading
  the ahead-of-time module, or numba's dispatcher and its cache where the module
  has no variant for the call; in a checkout before ``planner_core.model.jit.Kernel``,
  numba's ``Dispatcher._compile_for_args``), counted inside the next phase too;
- ``plan``: ``plan_route`` per UAV (guide, optimizer, checks) and
  ``coordinate_plan``;
- ``geojson``: ``plan_to_geojson`` (building the document) and ``json.dumps``
  plus the file write (``write``).

It prints one JSON object: the seconds of every phase (wall and CPU of this
process), the count of ``plan_to_geojson`` calls (the command must build the
document once) and the total from the start of the interpreter
(``time.process_time`` is the CPU since the start; the wall total is measured by
the caller, :mod:`bench_plan`).
"""

from __future__ import annotations

import gc
import json
import sys
import time
from collections.abc import Callable
from typing import Any

_T0_CPU = time.process_time()
PHASES: dict[str, list[float]] = {}
CALLS: dict[str, int] = {}


def _add(name: str, wall: float, cpu: float) -> None:
    w, c = PHASES.setdefault(name, [0.0, 0.0])
    PHASES[name] = [w + wall, c + cpu]
    CALLS[name] = CALLS.get(name, 0) + 1


def timer(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` with its wall and CPU seconds added to phase ``name``."""

    def wrapped(*args: Any, **kwargs: Any) -> Any:
        w, c = time.perf_counter(), time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            _add(name, time.perf_counter() - w, time.process_time() - c)

    return wrapped


def main() -> None:
    mission, out = sys.argv[1], sys.argv[2]
    w, c = time.perf_counter(), time.process_time()
    gc.disable()  # as main() imports
    import planner_core.cli.plan as cli_plan
    from planner_core.cli import main as cli_main

    cli_main.build_parser("plan")  # what `uavplan plan` imports (only its own command)
    gc.enable()
    _add("import", time.perf_counter() - w, time.process_time() - c)

    import planner_core.pipeline.mission as pm

    cli_plan.load_mission = timer("parse", cli_plan.load_mission)
    pm.build_scenario = timer("scenario", pm.build_scenario)
    pm.plan_route = timer("plan", pm.plan_route)
    pm.coordinate_plan = timer("plan", pm.coordinate_plan)
    cli_plan.plan_to_geojson = timer("geojson", cli_plan.plan_to_geojson)
    from planner_core.model import jit

    if hasattr(jit, "Kernel"):
        jit.Kernel._first_call = timer("kernel load", jit.Kernel._first_call)
        for k in jit.KERNELS:  # those declared already hold the method of before
            k._call = k._first_call
    else:  # a checkout of before the ahead-of-time kernels
        from numba.core.dispatcher import Dispatcher

        Dispatcher._compile_for_args = timer("kernel load", Dispatcher._compile_for_args)
    real_dumps = json.dumps
    cli_plan.json.dumps = timer("write", real_dumps)  # type: ignore[attr-defined]
    sys.argv = ["uavplan", "plan", mission, "-o", out, "--no-progress", "--workers", "1"]
    at_once: list[int] = []  # main() ends the process at once: this report first
    exit_at_once = cli_main._exit_at_once
    cli_main._exit_at_once = at_once.append  # type: ignore[assignment]
    code = cli_main.main()  # as the process's own command (as `uavplan` calls it)
    json.dumps = real_dumps
    report = {
        "exit": code,
        "phases": {k: {"wall": v[0], "cpu": v[1]} for k, v in PHASES.items()},
        "calls": CALLS,
        "cpu_total": time.process_time(),
        "cpu_before_main": _T0_CPU,
        "numba_imported": "numba" in sys.modules,
    }
    sys.stdout.write("PHASES " + real_dumps(report) + "\n")
    if at_once:
        exit_at_once(at_once[0])


if __name__ == "__main__":
    main()
