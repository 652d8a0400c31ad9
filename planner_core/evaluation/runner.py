"""The experiment runner of the evaluation tools: a process pool, a progress bar, the machine.

``uavplan bench`` (Table 6), ``uavplan quality`` and the OMPL comparison run
many independent, seeded tasks and report where they ran. :func:`run_tasks`
runs them in order, in worker processes when asked (results do not depend on
how many), :func:`progress_bar` shows how far they got and
:func:`machine_description` says on what machine.
"""

from __future__ import annotations

import os
import platform
import sys
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, Protocol, TypeVar

import numpy as np

__all__ = ["Progress", "machine_description", "progress_bar", "run_tasks"]

T = TypeVar("T")
R = TypeVar("R")


class Progress(Protocol):
    """What :func:`run_tasks` reports to: anything with ``update(n)`` (a tqdm bar)."""

    def update(self, n: float | None = 1) -> bool | None: ...


def run_tasks(
    run: Callable[[T], R],
    tasks: Sequence[T],
    workers: int = 1,
    progress: Progress | None = None,
    chunks_per_worker: int = 8,
    meanwhile: Callable[[], object] | None = None,
) -> list[R]:
    """``[run(t) for t in tasks]``, in ``workers`` processes when > 1; results in task order.

    Parameters
    ----------
    run : callable
        A module-level function (worker processes pickle it and the tasks).
    tasks : sequence
    workers : int
        Processes; 1 runs in this process.
    progress : Progress, optional
        Updated by 1 after each finished task.
    chunks_per_worker : int
        Tasks are sent in chunks of ``len(tasks) // (chunks_per_worker * workers)``
        (at least 1): fewer round trips, still balanced.
    meanwhile : callable, optional
        Run in a thread of this process once the worker processes exist (so that
        they do not inherit a thread), while this process only waits for them: work
        the caller needs afterwards, such as an import. With one worker it runs
        first.
    """
    out: list[R] = []
    if workers <= 1:
        if meanwhile is not None:
            meanwhile()
        for task in tasks:
            out.append(run(task))
            if progress is not None:
                progress.update(1)
        return out
    chunk = max(1, len(tasks) // (chunks_per_worker * workers))
    thread = None
    with ProcessPoolExecutor(max_workers=workers) as pool:
        # map submits every task: the worker processes are forked by then
        results = pool.map(run, tasks, chunksize=chunk)
        if meanwhile is not None:
            thread = threading.Thread(target=meanwhile, daemon=True)
            thread.start()
        for result in results:
            out.append(result)
            if progress is not None:
                progress.update(1)
    if thread is not None:
        thread.join()
    return out


def progress_bar(total: int, desc: str, unit: str, enabled: bool = True) -> Any:
    """A tqdm bar on stderr (a context manager); off when disabled or stderr is no terminal."""
    from tqdm import tqdm

    # disable=None lets tqdm turn itself off when stderr is not a terminal.
    return tqdm(
        total=total, desc=desc, unit=unit, disable=None if enabled else True, file=sys.stderr
    )


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"


def machine_description() -> str:
    """CPU model, logical cores, load average, OS, Python and numpy versions, on one line."""
    try:
        load = ", load average {:.1f} / {:.1f} / {:.1f} (1 / 5 / 15 min)".format(*os.getloadavg())
    except OSError:
        load = ""
    return (
        f"{_cpu_model()}, {os.cpu_count()} logical cores{load}, "
        f"{platform.system()} {platform.release()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}"
    )
