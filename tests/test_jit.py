"""Kernels: declared once, numba imported only when needed, its cache following every source."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numba

import planner_core.model.jit as jit
import planner_core.problem.kernels as kernels

PACKAGE = jit.PACKAGE


def test_every_kernel_is_declared_through_planner_core_jit() -> None:
    users = []
    for path in sorted(PACKAGE.rglob("*.py")):
        text = path.read_text()
        assert "njit(" not in text or path.name == "jit.py", path
        if path.name in ("jit.py", "compile.py"):
            continue
        assert not re.search(r"^\s*(from numba[ .]|import numba)", text, re.M), path
        if re.search(r"= kernel\(", text):
            users.append(path.name)
            assert "from planner_core.model.jit import kernel" in text, path
    assert {"kernels.py", "lattice.py", "validity.py", "zones.py"} <= set(users)


def test_numba_caches_into_the_folder_of_this_version_of_the_sources() -> None:
    numba = jit.numba_module()
    assert numba is not None
    assert str(jit.cache_folder()) == numba.config.CACHE_DIR
    assert jit.cache_folder().name == jit.fingerprint()
    assert jit.cache_folder().is_dir()


def test_a_kernel_is_its_python_function_compiled() -> None:
    k = kernels._segment_exact
    assert isinstance(k, jit.Kernel) and k.py_func is kernels._segment_exact_py
    assert isinstance(k.dispatcher, numba.core.registry.CPUDispatcher)
    assert k.dispatcher.py_func is kernels._segment_exact_py
    assert k in jit.KERNELS and k.name == "planner_core.problem.kernels._segment_exact_py"


def test_the_fingerprint_changes_with_any_file_and_only_with_sources(tmp_path: Path) -> None:
    tree = tmp_path / "pkg"
    (tree / "sub").mkdir(parents=True)
    (tree / "kernels.py").write_text("def f(x):\n    return g(x)\n")
    (tree / "sub" / "helper.py").write_text("def g(x):\n    return x + 1\n")
    first = jit.fingerprint(tree)
    (tree / "notes.txt").write_text("not a source")
    assert jit.fingerprint(tree) == first
    (tree / "sub" / "helper.py").write_text("def g(x):\n    return x + 2\n")  # the callee only
    changed = jit.fingerprint(tree)
    assert changed != first
    shutil.move(tree / "sub" / "helper.py", tree / "helper.py")  # same bytes, moved
    assert jit.fingerprint(tree) not in (first, changed)


def test_every_kernel_has_its_own_name() -> None:
    """The ahead-of-time module's exports and table are keyed by the kernels' names."""
    import importlib
    import pkgutil

    import planner_core

    for info in pkgutil.walk_packages(planner_core.__path__, "planner_core."):
        if "__main__" not in info.name:
            importlib.import_module(info.name)
    names = [k.name for k in jit.KERNELS]
    assert len(names) >= 40
    assert len(set(names)) == len(names)
