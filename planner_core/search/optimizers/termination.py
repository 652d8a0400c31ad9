"""When a run stops: termination criteria as objects, combinable, each with its name.

In the style of pymoo's termination objects. A :class:`Termination` is asked
after every iteration (:meth:`Termination.done` with the iteration's
:class:`~planner_core.search.optimizers.base.Progress`) whether the run should
end; :meth:`Termination.start` is called once before the first iteration.

- :class:`MaxIterations` (``"max_iterations"``): after ``n`` iterations. A run
  always ends after its ``iterations`` parameter (which also shapes the
  algorithms' schedules); this criterion can end it sooner.
- :class:`TimeLimit` (``"time_limit"``): once the wall clock reaches a deadline,
  ``seconds`` after :meth:`start`, or an absolute ``time.perf_counter()`` value
  (a budget that began before the optimizer, e.g. with the guide planner).
- :class:`Stall` (``"stall"``): the best cost improved by no more than ``tol``
  (relative) over the last ``iterations`` iterations. Only a feasible best
  counts (violation 0; always so for an unconstrained objective): under the
  feasibility rules an infeasible best's cost may rise while its violation
  falls, so the window starts again while the best is infeasible.
- :class:`ExternalStop` (``"external_stop"``): a callable says stop (the CLI's
  Ctrl-C, the worker's cancellation through its progress callback).
- :class:`AnyOf` (``a | b``): stops when any of them does, asking them in
  order; its ``fired`` is the criterion that stopped the run.

The optimizer reports the name of what stopped a run in
``OptimizeResult.stopped_by`` (``"max_iterations"`` when it ran all its
iterations).
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import TYPE_CHECKING, ClassVar

from planner_core.errors import OptimizerError

if TYPE_CHECKING:
    from planner_core.search.optimizers.base import Progress

__all__ = [
    "RAN_ALL_ITERATIONS",
    "AnyOf",
    "ExternalStop",
    "MaxIterations",
    "Stall",
    "Termination",
    "TimeLimit",
]

#: ``stopped_by`` of a run that performed all its iterations.
RAN_ALL_ITERATIONS = "max_iterations"


class Termination(ABC):
    """A termination criterion; subclasses set ``name`` and implement :meth:`done`."""

    name: ClassVar[str]

    def start(self) -> None:  # noqa: B027 (most criteria keep no state)
        """A run begins (reset any state)."""

    @abstractmethod
    def done(self, progress: Progress) -> bool:
        """Whether the run should stop after the iteration ``progress`` describes."""

    @property
    def fired(self) -> Termination:
        """The criterion that decided (itself, for a single criterion)."""
        return self

    def __or__(self, other: Termination) -> AnyOf:
        return AnyOf(self, other)


class MaxIterations(Termination):
    """Stop after ``n`` iterations (n >= 1)."""

    name = "max_iterations"

    def __init__(self, n: int) -> None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise OptimizerError("max_iterations", f"must be an integer >= 1, got {n!r}")
        self.n = n

    def __repr__(self) -> str:
        return f"MaxIterations({self.n})"

    def done(self, progress: Progress) -> bool:
        return progress.iteration >= self.n


class TimeLimit(Termination):
    """Stop once the wall clock (``time.perf_counter``) reaches a deadline.

    Parameters
    ----------
    seconds : float, optional
        The budget, counted from :meth:`start` (> 0).
    deadline : float, optional
        An absolute ``time.perf_counter()`` value instead (exactly one of the two).
    """

    name = "time_limit"

    def __init__(self, seconds: float | None = None, *, deadline: float | None = None) -> None:
        if (seconds is None) == (deadline is None):
            raise OptimizerError("time_limit", "give seconds or a deadline, not both or neither")
        value = seconds if seconds is not None else deadline
        if isinstance(value, bool) or not isinstance(value, int | float) or math.isnan(value):
            raise OptimizerError("time_limit", f"must be a number, got {value!r}")
        if seconds is not None and not seconds > 0:
            raise OptimizerError("time_limit", f"seconds must be > 0, got {seconds!r}")
        self.seconds = seconds
        self.deadline = deadline if deadline is not None else math.inf

    def __repr__(self) -> str:
        if self.seconds is not None:
            return f"TimeLimit({self.seconds})"
        return f"TimeLimit(deadline={self.deadline})"

    def start(self) -> None:
        if self.seconds is not None:
            self.deadline = time.perf_counter() + self.seconds

    def done(self, progress: Progress) -> bool:
        return time.perf_counter() >= self.deadline


class Stall(Termination):
    """Stop when the best improved by at most ``tol`` (relative) in ``iterations``.

    "The best" in the order of Deb's rules: while it is infeasible, its total
    violation ``v``; once feasible, its cost ``c``. After iteration ``l`` (the best
    on the same side since ``l - K``, ``K = iterations``): stop if
    ``c_{l-K} - c_l <= tol * |c_{l-K}|`` (feasible), or
    ``v_{l-K} - v_l <= tol * v_{l-K}`` (infeasible: its violation has stopped
    falling, so the run will not become feasible; its cost may rise meanwhile).
    The window starts again when the best becomes feasible.
    """

    name = "stall"

    def __init__(self, iterations: int, tol: float) -> None:
        if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 1:
            raise OptimizerError("stall_iterations", f"must be an integer >= 1, got {iterations!r}")
        if isinstance(tol, bool) or not isinstance(tol, int | float) or not 0.0 <= tol < math.inf:
            raise OptimizerError("stall_tol", f"must be a finite number >= 0, got {tol!r}")
        self.iterations = iterations
        self.tol = float(tol)
        self._best: list[float] = []
        self._infeasible = False

    def __repr__(self) -> str:
        return f"Stall({self.iterations}, {self.tol})"

    def start(self) -> None:
        self._best.clear()
        self._infeasible = False

    def done(self, progress: Progress) -> bool:
        infeasible = progress.best_violation > 0
        if infeasible != self._infeasible:  # the other side of Deb's order: a new window
            self._best.clear()
            self._infeasible = infeasible
        value = progress.best_violation if infeasible else progress.best_cost
        self._best.append(float(value))
        if len(self._best) <= self.iterations:
            return False
        past = self._best[-1 - self.iterations]
        del self._best[0]  # keep the window only
        if math.isinf(past):  # no finite violation yet (NaN routes): not a stall
            return False
        return past - self._best[-1] <= self.tol * abs(past)


class ExternalStop(Termination):
    """Stop when ``should_stop(progress)`` returns True (cancellation, interruption)."""

    name = "external_stop"

    def __init__(self, should_stop: Callable[[Progress], bool | None]) -> None:
        if not callable(should_stop):
            raise OptimizerError("callback", "must be callable")
        self.should_stop = should_stop

    def __repr__(self) -> str:
        return f"ExternalStop({self.should_stop!r})"

    def done(self, progress: Progress) -> bool:
        return bool(self.should_stop(progress))


class AnyOf(Termination):
    """Stop when any criterion does (asked in order, each after every iteration)."""

    name = "any_of"

    def __init__(self, *criteria: Termination) -> None:
        flat: list[Termination] = []
        for c in criteria:
            if not isinstance(c, Termination):
                raise OptimizerError(
                    "termination", f"must be a Termination, got {type(c).__name__}"
                )
            flat.extend(c.criteria if isinstance(c, AnyOf) else (c,))
        if not flat:
            raise OptimizerError("termination", "AnyOf needs at least one criterion")
        self.criteria = tuple(flat)
        self._fired: Termination | None = None

    def __repr__(self) -> str:
        return " | ".join(repr(c) for c in self.criteria)

    @property
    def fired(self) -> Termination:
        return self._fired if self._fired is not None else self

    def start(self) -> None:
        self._fired = None
        for c in self.criteria:
            c.start()

    def done(self, progress: Progress) -> bool:
        for c in self.criteria:
            if c.done(progress):
                self._fired = c
                return True
        return False
