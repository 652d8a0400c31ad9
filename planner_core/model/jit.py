"""The planner's compiled kernels: ahead of time where built, numba's JIT otherwise.

Every kernel is declared once, ``name = kernel(name_py)``, from a plain Python function
that stays the reference (tests run it uncompiled). Nothing is compiled or imported at
that point: a :class:`Kernel` resolves on its first call, so a process that plans with
the ahead-of-time module (:mod:`planner_core.model.aot`) never imports numba (its import
and its first compilation context cost about 0.6 s of a ``uavplan plan`` process).

- If this version's ahead-of-time module exports the kernel for the types of the
  arguments given (checked on every call, :mod:`planner_core.model.aot`), that machine
  code runs.
- Otherwise numba's dispatcher does (``njit(cache=True, nogil=True)``), compiling the
  kernel or loading it from the cache folder below; a kernel called from another
  kernel's compiled code is always that dispatcher (numba types a :class:`Kernel` as
  its dispatcher).

Where numba caches: one folder per version of the sources. numba keys a cached kernel
by the timestamp and size of the file that defines it, and nothing else: a kernel that
calls a jitted function of another module keeps its old machine code when only that
other module changed. That was seen after a merge, where the guide's search kept
running the previous segment test and found no route. So :func:`cache_folder` is
``<base>/<fingerprint>``, where the fingerprint hashes every source file of
``planner_core``, and any change to any source starts from a fresh cache (and from no
ahead-of-time module, which lives in the same folder). The base is ``NUMBA_CACHE_DIR``
when it is set (the Docker image compiles into ``/opt/uavplan/numba-cache`` at build
time). Otherwise it is ``planner_core/__pycache__/numba`` when that folder is writable,
else ``~/.cache/uavplan/numba``. Only in that default base are the folders of earlier
fingerprints removed.
"""

from __future__ import annotations

import contextlib
import functools
import gc
import hashlib
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

PACKAGE = Path(__file__).resolve().parents[1]

#: Every kernel declared so far, in the order of declaration.
KERNELS: list[Kernel] = []


def fingerprint(root: Path = PACKAGE) -> str:
    """A hash of every ``*.py`` file under ``root``: their paths and their bytes."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def _default_base() -> Path:
    inside = PACKAGE / "__pycache__" / "numba"
    with contextlib.suppress(OSError):
        inside.mkdir(parents=True, exist_ok=True)
        if os.access(inside, os.W_OK):
            return inside
    return Path.home() / ".cache" / "uavplan" / "numba"


@functools.cache
def cache_folder() -> Path:
    """This version's folder of compiled code (made, earlier versions' removed; once)."""
    given = os.environ.get("NUMBA_CACHE_DIR")
    base = Path(given) if given else _default_base()
    folder = base / fingerprint()
    if not given and base.is_dir():
        for old in base.iterdir():
            if old.is_dir() and old.name != folder.name:
                shutil.rmtree(old, ignore_errors=True)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@functools.cache
def numba_module() -> ModuleType | None:
    """numba, imported on first need and caching into :func:`cache_folder`; None without it."""
    collecting = gc.isenabled()
    gc.disable()  # a large import that frees little: no collections meanwhile (0.3 s of a plan)
    try:  # numba is a hard dependency, but keep the library importable without it
        import numba
        from numba.core import types
        from numba.extending import typeof_impl
    except ImportError:  # pragma: no cover - exercised only where numba is missing
        return None
    finally:
        if collecting:
            gc.enable()
    numba.config.CACHE_DIR = str(cache_folder())
    typeof_impl.register(Kernel)(lambda kernel, _c: types.Dispatcher(kernel.dispatcher))
    return numba


class Kernel:
    """``py_func`` compiled: ahead of time for the types exported, numba's JIT otherwise.

    Call it as the function itself (positional arguments). ``py_func`` is the Python
    function; :attr:`dispatcher` numba's (None without numba, and the kernel then runs
    ``py_func``); :attr:`called` tells that it was called from Python (an entry point,
    which the ahead-of-time build exports).
    """

    __slots__ = ("_call", "_dispatcher", "called", "name", "py_func")

    def __init__(self, py_func: Callable[..., Any]) -> None:
        self.py_func = py_func
        self.name = f"{py_func.__module__}.{py_func.__name__}"
        self.called = False
        self._dispatcher: Any = None
        self._call: Callable[..., Any] = self._first_call
        KERNELS.append(self)

    def __call__(self, *args: Any) -> Any:
        return self._call(*args)

    def __repr__(self) -> str:
        return f"<kernel {self.name}>"

    @property
    def dispatcher(self) -> Any:
        """numba's dispatcher of ``py_func`` (made on first use; None without numba)."""
        if self._dispatcher is None:
            numba = numba_module()
            if numba is not None:
                self._dispatcher = numba.njit(cache=True, nogil=True)(self.py_func)
        return self._dispatcher

    def jit(self, *args: Any) -> Any:
        """Run numba's dispatcher (or ``py_func`` without numba)."""
        return (self.dispatcher or self.py_func)(*args)

    def _first_call(self, *args: Any) -> Any:
        from planner_core.model import aot

        self.called = True
        self._call = aot.entry(self.name, self.jit) or self.dispatcher or self.py_func
        return self._call(*args)


def kernel(py_func: Callable[..., Any]) -> Kernel:
    """The compiled kernel of ``py_func`` (see the module's documentation)."""
    return Kernel(py_func)
