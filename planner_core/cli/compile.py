"""``uavplan compile [MISSION ...]``: compile the planner's kernels ahead of time.

Runs what :mod:`planner_core.pipeline.warm` plans, what the bench loads
(:func:`planner_core.evaluation.table6.load_kernels`) and every UAV of the mission
files given (two iterations each; ``scripts/bootstrap`` and the Dockerfile give the
examples) under numba's JIT, so that every kernel they call is compiled, or loaded from the
cache, for the types it is called with. Then it compiles every kernel called from
Python, for each of those types, into the extension module of
:mod:`planner_core.model.aot` with numba's ``pycc`` (for the architecture's generic
CPU, so that the module runs on any machine of that architecture), and writes the
table of the types beside it. A variant with a type the table cannot check (anything
but float64, int64 and bool scalars and aligned arrays of a fixed dtype) is left to
the JIT. Needs a C compiler and Python's headers (pycc links the module); where they
are missing (the Docker image has neither) or the build fails, it says so, exits 0,
and the kernels run on numba's JIT, whose cache it has filled.
Run it again after changing a source of ``planner_core`` (a new fingerprint has no
module until then).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import sysconfig
import tempfile
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from planner_core.model import aot, jit


def describe(ty: Any) -> str | dict[str, Any] | None:
    """The table's entry for numba type ``ty``; None for a type it cannot check."""
    from numba.core import types

    if isinstance(ty, types.Array):
        if not ty.aligned or ty.layout not in ("C", "F", "A"):
            return None
        return {
            "dtype": str(ty.dtype),
            "ndim": ty.ndim,
            "layout": ty.layout,
            "readonly": not ty.mutable,
        }
    for name in aot.SCALARS:
        if ty == getattr(types, "boolean" if name == "bool" else name):
            return name
    return None


def exports() -> list[tuple[jit.Kernel, str, Any, list[Any]]]:
    """(kernel, export name, signature, table types) of every variant."""
    out = []
    for kernel in jit.KERNELS:
        if not kernel.called or kernel.dispatcher is None:
            continue
        for i, args in enumerate(kernel.dispatcher.signatures):
            kinds = [describe(ty) for ty in args]
            if any(kind is None for kind in kinds):
                continue
            signature = kernel.dispatcher.overloads[args].signature
            export = f"{kernel.name.replace('.', '__')}__{i}"
            out.append((kernel, export, signature, kinds))
    return out


def exercise(path: Path) -> None:
    """``uavplan plan`` of the mission file ``path`` for two iterations (output discarded)."""
    import contextlib
    import io

    from planner_core.cli.main import main as uavplan

    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()):
        argv = ["plan", str(path), "-o", os.path.join(tmp, "plan.geojson"), "--iterations", "2"]
        code = uavplan([*argv, "--workers", "1", "--no-progress"])
    if code not in (0, 1):  # 1: planned, not feasible
        raise RuntimeError(f"uavplan plan {path} exited {code}")


def missing_toolchain() -> str | None:
    """What pycc would miss here to link the module (None: a C compiler and Python's headers)."""
    header = Path(sysconfig.get_paths()["include"]) / "Python.h"
    if not header.is_file():
        return f"no Python headers ({header})"
    compiler = (sysconfig.get_config_var("CC") or "cc").split()[0]
    if shutil.which(compiler) is None:
        return f"no C compiler ({compiler})"
    return None


def build(missions: Sequence[Path] = ()) -> int:
    """Fill numba's cache, then compile and install the module; the number of variants."""
    from planner_core.evaluation.table6 import load_kernels
    from planner_core.pipeline.warm import warm_up

    warm_up()
    load_kernels()
    for path in missions:
        try:
            exercise(path)
        except Exception as exc:  # a mission that cannot be planned here adds no types
            print(f"{path}: not planned ({type(exc).__name__}: {exc})", file=sys.stderr)
    missing = missing_toolchain()
    if missing is not None:  # before pycc's half a minute of code generation
        raise RuntimeError(f"{missing}; numba's cache is compiled")
    variants = exports()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pycc's pending deprecation
        from numba.pycc import CC
    target = aot.folder()
    staging = tempfile.mkdtemp(prefix="aot-", dir=target.parent)
    os.chmod(staging, 0o755)  # as the cache folder (mkdtemp makes it private)
    try:
        cc = CC(aot.MODULE)
        cc.output_dir = staging
        table: dict[str, list[dict[str, Any]]] = {}
        for kernel, export, signature, kinds in variants:
            cc.export(export, signature)(kernel.py_func)
            table.setdefault(kernel.name, []).append({"export": export, "args": kinds})
        cc.compile()
        with open(os.path.join(staging, aot.TABLE), "w", encoding="utf-8") as f:
            json.dump({"numpy": np.__version__, "kernels": table}, f, indent=1, sort_keys=True)
        shutil.rmtree(target, ignore_errors=True)
        os.replace(staging, target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return len(variants)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``compile`` options to ``parser``."""
    parser.add_argument(
        "missions",
        nargs="*",
        type=Path,
        metavar="MISSION",
        help="mission files to plan for two iterations first, so that the kernels are "
        "compiled for the types their plans use",
    )
    parser.add_argument(
        "--if-missing",
        action="store_true",
        help="do nothing when this version of the sources has its module already",
    )


def run(args: argparse.Namespace) -> int:
    """Build the module (always exit 0: without it the kernels run on numba's JIT)."""
    if args.if_missing and aot.module_path().is_file():
        print(f"kernels compiled ahead of time already ({aot.module_path()})")
        return 0
    os.environ["UAVPLAN_AOT"] = "0"  # every kernel on the JIT while the build runs
    t0 = time.perf_counter()
    try:
        n = build(args.missions)
    except Exception as exc:  # any failure leaves the JIT in charge
        print(
            f"kernels not compiled ahead of time ({type(exc).__name__}: {exc}); "
            "they run on numba's JIT",
            file=sys.stderr,
        )
        return 0
    print(
        f"{n} kernel variants compiled ahead of time in {time.perf_counter() - t0:.1f} s "
        f"({aot.module_path()})"
    )
    return 0
