"""The kernels compiled ahead of time: built, checked on every call, the JIT's results."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from planner_core.model import aot
from planner_core.search.optimizers import spiral_kernels

REPO = Path(__file__).resolve().parents[1]
C2 = {"dtype": "float64", "ndim": 2, "layout": "C", "readonly": False}


def test_scalars_are_checked_as_numba_types_them() -> None:
    f, i, b = aot.accepts(["float64"]), aot.accepts(["int64"]), aot.accepts(["bool"])
    assert f((1.5,)) and f((np.float64(1.5),))
    assert not f((1,)) and not f((np.float32(1.5),)) and not f((True,))
    assert i((3,)) and i((np.int64(3),))
    assert not i((True,)) and not i((3.0,)) and not i((np.int32(3),))
    assert b((True,)) and b((np.bool_(False),)) and not b((1,))


def test_arrays_are_checked_for_dtype_rank_layout_and_writability() -> None:
    c2 = aot.accepts([C2])
    x = np.zeros((3, 4))
    assert c2((x,))
    assert not c2((x.astype(np.float32),))  # dtype
    assert not c2((x.astype(np.int64),))
    assert not c2((x[0],))  # rank
    assert not c2((np.asfortranarray(x),))  # layout
    assert not c2((x[:, ::2],))
    assert not c2((x.tolist(),))  # not an array
    assert not c2((x, x))  # count
    ro = x.copy()
    ro.flags.writeable = False
    assert not c2((ro,))  # the variant may write into it
    assert aot.accepts([{**C2, "readonly": True}])((ro,))
    assert aot.accepts([{**C2, "readonly": True}])((x,))  # a read-only variant only reads
    assert aot.accepts([{**C2, "layout": "A"}])((x[:, ::2],))
    assert not aot.accepts([{"dtype": "bool", "ndim": 1, "layout": "C", "readonly": False}])(
        (np.zeros(3, dtype=np.uint8),)
    )


def test_the_module_of_this_version_is_built() -> None:
    """scripts/bootstrap runs ``uavplan compile``; a failed build fails here."""
    assert aot.module_path().is_file(), "run: python -m planner_core compile examples/*.json"
    built = json.loads((aot.folder() / aot.TABLE).read_text())
    assert built["numpy"] == np.__version__
    table = built["kernels"]
    for name in (
        "planner_core.problem.kernels._segment_exact_py",
        "planner_core.problem.kernels._terrain_terms_py",
        "planner_core.search.guide.lattice._search_py",
        "planner_core.search.optimizers.spiral_kernels._spiral_factors_py",
        "planner_core.evaluation.function_kernels._rastrigin_py",
    ):
        assert table.get(name), name


def test_a_call_runs_the_compiled_variant_only_for_its_exact_types() -> None:
    kernel = spiral_kernels.spiral_factors
    fallback_calls: list[int] = []

    def fallback(*args: object) -> None:
        fallback_calls.append(len(args))
        kernel.jit(*args)

    call = aot.entry(kernel.name, fallback)
    assert call is not None
    rng = np.random.default_rng(3)
    r = rng.random((6, 20))
    a = np.linspace(-1.0, -2.0, 3)
    compiled, jitted = r.copy(), r.copy()
    call(compiled, a, 0.75)
    kernel.jit(jitted, a, 0.75)
    assert fallback_calls == []
    assert compiled.view(np.int64).tolist() == jitted.view(np.int64).tolist()
    assert not np.array_equal(compiled, r)
    strided = np.zeros((6, 40))[:, ::2]  # a C variant would write into the wrong cells
    strided[:] = r
    call(strided, a, 0.75)
    assert fallback_calls == [3]
    assert strided.view(np.int64).tolist() == jitted.view(np.int64).tolist()
    call(r.copy(), a, 1)  # an int where the variant has a float64
    assert fallback_calls == [3, 3]


def _plan_in_a_fresh_process(tmp_path: Path, aot_on: bool) -> tuple[bool, list[object]]:
    out = tmp_path / f"plan-{aot_on}.geojson"
    code = (
        "import sys\n"
        "from planner_core.cli.main import main\n"
        f"argv = ['plan', {str(REPO / 'examples' / 'paper-1uav.json')!r}, '-o', {str(out)!r},\n"
        "        '--iterations', '30', '--workers', '1', '--no-progress']\n"
        "code = main(argv)\n"
        "print('NUMBA', 'numba' in sys.modules, code)\n"
    )
    env = {**os.environ, "UAVPLAN_AOT": "1" if aot_on else "0"}
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    line = next(x for x in done.stdout.splitlines() if x.startswith("NUMBA"))
    features = json.loads(out.read_text())["features"]
    routes = [f["geometry"] for f in features if f["geometry"]["type"] == "LineString"]
    assert routes
    return line.split()[1] == "True", routes


@pytest.mark.slow
def test_a_plan_on_the_module_imports_no_numba_and_is_the_jit_plan(tmp_path: Path) -> None:
    numba_with, routes_with = _plan_in_a_fresh_process(tmp_path, aot_on=True)
    numba_without, routes_without = _plan_in_a_fresh_process(tmp_path, aot_on=False)
    assert not numba_with
    assert numba_without
    assert routes_with == routes_without


def test_without_a_toolchain_compile_says_so_and_leaves_the_kernels_on_the_jit(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import sysconfig

    from planner_core.cli import compile as compile_cmd

    real = sysconfig.get_config_var
    monkeypatch.setattr(
        sysconfig, "get_config_var", lambda n: "no-such-cc -pthread" if n == "CC" else real(n)
    )
    assert compile_cmd.missing_toolchain() == "no C compiler (no-such-cc)"

    def build(missions: object) -> int:
        raise RuntimeError(compile_cmd.missing_toolchain())

    monkeypatch.setattr(compile_cmd, "build", build)
    monkeypatch.setenv("UAVPLAN_AOT", "1")  # run() sets it to 0: restored after the test
    args = compile_cmd.argparse.Namespace(missions=[], if_missing=False)
    assert compile_cmd.run(args) == 0
    err = capsys.readouterr().err
    assert "not compiled ahead of time" in err and "no-such-cc" in err


def test_a_module_built_against_another_numpy_is_not_used(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Its C interface may differ: the kernels run on the JIT instead of failing."""
    target = tmp_path / "aot"
    target.mkdir()
    (target / aot.TABLE).write_text(json.dumps({"numpy": "0.0.0", "kernels": {"k": []}}))
    (target / aot.module_path().name).write_bytes(b"not a shared object")
    monkeypatch.setattr(aot, "folder", lambda: target)
    aot._loaded.cache_clear()
    try:
        assert aot._loaded() == (None, {})
        (target / aot.TABLE).write_text(json.dumps({"numpy": np.__version__, "kernels": {}}))
        aot._loaded.cache_clear()
        assert aot._loaded() == (None, {})  # a file that does not load as a module
    finally:
        aot._loaded.cache_clear()
