"""The kernels compiled ahead of time: this version's module and the checks of its calls.

``uavplan compile`` (:mod:`planner_core.cli.compile`, run by ``scripts/bootstrap``
and the Dockerfile) compiles every kernel the planner and the bench call, for the types they
were called with, into one extension module in :func:`planner_core.model.jit.cache_folder`
(``aot/``), beside a table of those types (``signatures.json``). Loading it takes a
millisecond and needs no numba.

Its functions check nothing: given an array of another type, layout or
writability than they were compiled for, they would read it as if it had theirs. So
every call goes through :func:`entry`'s wrapper, which runs a compiled variant only
when every argument has exactly the type of that variant (the type numba's dispatcher
would give it, or a writable array where the variant only reads), and numba's
dispatcher otherwise. ``UAVPLAN_AOT=0`` in the environment turns the module off (the
build itself runs so, and a test compares the two).
"""

from __future__ import annotations

import functools
import importlib.util
import json
import os
import sysconfig
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from planner_core.model.jit import cache_folder

#: The extension module's name (its ``PyInit_`` symbol).
MODULE = "uavplan_kernels"
#: The table beside it: {"numpy": the version the module was built against, "kernels":
#: kernel name -> list of {"export": name, "args": [type, ...]}}.
TABLE = "signatures.json"
#: Scalar types of the table and the Python types that numba types as them.
SCALARS: dict[str, tuple[type, ...]] = {
    "float64": (float, np.float64),
    "int64": (int, np.int64),
    "bool": (bool, np.bool_),
}


def folder() -> Path:
    """Where this version's module and table are (they may not exist)."""
    return cache_folder() / "aot"


def module_path() -> Path:
    """The module's file in :func:`folder`."""
    return folder() / f"{MODULE}{sysconfig.get_config_var('EXT_SUFFIX')}"


def enabled() -> bool:
    """False when ``UAVPLAN_AOT=0`` is set."""
    return os.environ.get("UAVPLAN_AOT", "1") != "0"


@functools.cache
def _loaded() -> tuple[ModuleType | None, dict[str, list[dict[str, Any]]]]:
    """The module and its kernels' table; (None, {}) when there is none to use.

    None too when it was built against another numpy (its C interface) or does not
    load: the kernels then run on the JIT, never fail for the module.
    """
    path, table_path = module_path(), folder() / TABLE
    if not (enabled() and path.is_file() and table_path.is_file()):
        return None, {}
    table = json.loads(table_path.read_text(encoding="utf-8"))
    if table.get("numpy") != np.__version__:
        return None, {}
    spec = importlib.util.spec_from_file_location(MODULE, path)
    if spec is None or spec.loader is None:  # pragma: no cover - a file of that suffix
        return None, {}
    try:
        module = importlib.util.module_from_spec(spec)  # loads the shared object
        spec.loader.exec_module(module)
    except (ImportError, OSError):  # a broken or foreign build: the JIT instead
        return None, {}
    return module, table["kernels"]


def _check(kind: str | dict[str, Any]) -> Callable[[Any], bool]:
    """Whether a value has exactly the type ``kind`` of the table."""
    if isinstance(kind, str):
        scalars = SCALARS[kind]
        return lambda v: type(v) in scalars
    dtype, ndim, layout = np.dtype(kind["dtype"]), kind["ndim"], kind["layout"]
    writable = not kind["readonly"]
    flag = {"C": "C_CONTIGUOUS", "F": "F_CONTIGUOUS"}.get(layout)

    def check(v: Any) -> bool:
        if type(v) is not np.ndarray or v.dtype != dtype or v.ndim != ndim:
            return False
        flags = v.flags
        return flags.aligned and (flag is None or flags[flag]) and (flags.writeable or not writable)

    return check


def accepts(args: Sequence[Any]) -> Callable[[tuple[Any, ...]], bool]:
    """Whether a call's arguments have exactly the types ``args`` of the table."""
    checks = [_check(kind) for kind in args]
    n = len(checks)

    def accept(values: tuple[Any, ...]) -> bool:
        if len(values) != n:
            return False
        for check, value in zip(checks, values, strict=True):  # noqa: SIM110 - all() is 2x slower
            if not check(value):
                return False
        return True

    return accept


def entry(name: str, fallback: Callable[..., Any]) -> Callable[..., Any] | None:
    """The compiled variants of kernel ``name``, checked, else ``fallback``; None if none."""
    module, table = _loaded()
    if module is None or name not in table:
        return None
    variants = [(accepts(v["args"]), getattr(module, v["export"])) for v in table[name]]
    if len(variants) == 1:  # most kernels: one test, no loop
        ((accept, compiled),) = variants
        return lambda *args: compiled(*args) if accept(args) else fallback(*args)

    def call(*args: Any) -> Any:
        for accept, compiled in variants:
            if accept(args):
                return compiled(*args)
        return fallback(*args)

    return call
