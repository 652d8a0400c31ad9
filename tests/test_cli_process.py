"""``uavplan`` as a process: the collector off while the command imports, then frozen.

Only a process's own command (``main()`` with no arguments, as the ``uavplan``
script and ``python -m planner_core`` call it) freezes what is imported; a
caller's ``main(argv)`` leaves the collector as it found it.
"""

from __future__ import annotations

import ast
import copy
import gc
import json
import os
import subprocess
import sys
from pathlib import Path

from planner_core.cli.main import main
from tests.conftest import SMALL_MISSION

REPO = Path(__file__).resolve().parents[1]


def _python(code: str, check: bool = False) -> subprocess.CompletedProcess[str]:
    """``python -c code`` in a fresh process with this checkout on the path."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=check
    )


def _small_mission(tmp_path: Path) -> Path:
    mission = tmp_path / "m.json"
    mission.write_text(json.dumps(copy.deepcopy(SMALL_MISSION)))
    return mission


def test_main_with_arguments_leaves_the_collector_alone() -> None:
    frozen = gc.get_freeze_count()
    assert main(["bench", "--runs", "0"]) == 2  # imports the command, then a bad input
    assert gc.isenabled()
    assert gc.get_freeze_count() == frozen


def test_the_process_command_freezes_what_it_imported() -> None:
    code = (
        "import gc, sys\n"
        "from planner_core.cli.main import main\n"
        "sys.argv = ['uavplan', 'bench', '--runs', '0']\n"
        "before = gc.get_freeze_count()\n"
        "rc = main()\n"
        "print(rc, gc.isenabled(), before, gc.get_freeze_count() > 1000)\n"
    )
    done = _python(code, check=True)
    assert done.stdout.split() == ["2", "True", "0", "True"]
    assert "uavplan bench: error: --runs: must be >= 1, got 0" in done.stderr


def _plan_process(mission: Path, out: Path) -> subprocess.CompletedProcess[str]:
    code = (
        "import atexit, sys\n"
        "from planner_core.cli.main import main\n"
        "atexit.register(lambda: print('interpreter teardown'))\n"
        f"sys.argv = ['uavplan', 'plan', {str(mission)!r}, '-o', {str(out)!r}, '--no-progress']\n"
        "sys.exit(main())\n"
    )
    return _python(code)


def test_plan_ends_its_process_at_once_with_its_output_and_exit_code(tmp_path: Path) -> None:
    mission = _small_mission(tmp_path)
    out = tmp_path / "plan.geojson"
    done = _plan_process(mission, out)
    doc = json.loads(out.read_text())
    feasible = doc["coordination"]["feasible"]
    assert done.returncode == (0 if feasible else 1), done.stderr
    # everything printed arrived (the streams are flushed), the teardown never ran
    assert done.stdout.splitlines()[-1] == f"wrote {out}"
    assert "interpreter teardown" not in done.stdout
    # bad input: exit 2 with its one-line reason, at once too
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**SMALL_MISSION, "uavs": []}))
    done = _plan_process(bad, out)
    assert done.returncode == 2 and "uavplan plan: error: uavs" in done.stderr
    assert "interpreter teardown" not in done.stdout


def test_a_command_without_exit_at_once_tears_down_as_usual() -> None:
    code = (
        "import atexit, sys\n"
        "from planner_core.cli.main import main\n"
        "atexit.register(lambda: print('interpreter teardown'))\n"
        "sys.argv = ['uavplan', 'bench', '--runs', '0']\n"
        "sys.exit(main())\n"
    )
    done = _python(code)
    assert done.returncode == 2 and done.stdout.strip() == "interpreter teardown"


def _scipy_parts(code: str) -> set[str]:
    """The scipy.optimize and scipy.sparse modules loaded after ``code``, in a fresh process."""
    probe = (
        f"{code}\n"
        "import sys\n"
        "print(sorted(m for m in sys.modules if m.startswith(('scipy.optimize',"
        " 'scipy.sparse'))))\n"
    )
    done = _python(probe, check=True)
    return set(ast.literal_eval(done.stdout.splitlines()[-1]))


def test_a_plan_imports_neither_scipy_optimize_nor_scipy_sparse(tmp_path: Path) -> None:
    # 0.4 s of every plan process before the LP went to highspy and the
    # visibility graph's Dijkstra to planner_core.search.graph (issue 21). numba's
    # BLAS check imports scipy.linalg, which in some scipy versions (1.16) imports
    # scipy.sparse itself: a plan may load what that loads, and nothing more.
    mission = _small_mission(tmp_path)
    out = tmp_path / "p.geojson"
    plan = _scipy_parts(
        "from planner_core.cli.main import main\n"
        f"assert main(['plan', {str(mission)!r}, '-o', {str(out)!r}, '--no-progress']) in (0, 1)"
    )
    numba_needs = _scipy_parts("import numpy, scipy.linalg.cython_blas")
    assert not any(m.startswith("scipy.optimize") for m in plan)
    assert plan <= numba_needs, sorted(plan - numba_needs)
