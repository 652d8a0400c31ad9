"""Run a kernel test on both paths of the compiled kernels: ahead of time and numba's JIT."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import numba  # a hard dependency: a broken install fails here, never skips
import pytest

from planner_core.model import aot
from planner_core.model.jit import Kernel

PATHS = ("ahead-of-time", "jit")


def take_path(
    path: str, kernels: Iterable[Kernel], monkeypatch: pytest.MonkeyPatch
) -> Iterator[None]:
    """Make every kernel of ``kernels`` run on ``path`` until the test ends.

    On the ahead-of-time path a call runs the module's code when the arguments have the
    types of one of its variants (the checks of :func:`planner_core.model.aot.entry`),
    else the JIT, as in the planner; the module must export every one of the kernels.
    """
    for kernel in kernels:
        assert isinstance(kernel, Kernel)
        assert isinstance(kernel.dispatcher, numba.core.registry.CPUDispatcher)
        if path == "jit":
            monkeypatch.setattr(kernel, "_call", kernel.jit)
        else:
            compiled = aot.entry(kernel.name, kernel.jit)
            assert compiled is not None, (
                f"{kernel.name} is not in the ahead-of-time module "
                "(python -m planner_core.model.aot_build)"
            )
            monkeypatch.setattr(kernel, "_call", compiled)
    yield
