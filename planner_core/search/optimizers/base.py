"""The common optimizer interface: objective, bounds, parameters, progress, result.

An optimizer minimizes a *vectorized* objective: it is called with a 2-D array of
candidate vectors, shape ``(k, n_var)`` (also for a single trial vector, ``k = 1``)
and returns their costs, shape ``(k,)``. The bounds are two ``(n_var,)`` arrays.
Every random draw comes from the ``numpy.random.Generator`` passed to
:meth:`Optimizer.minimize`. An optional callback receives a :class:`Progress` once
per iteration and stops the run by returning ``True``.

Every algorithm runs *batches*: ``R`` independent runs, each with its own
generator, advanced together as arrays with a leading run axis (shape
``(R, N, n_var)`` for the moths), so that numpy's per-call overhead is paid once
per iteration instead of once per run. Run ``r`` of a batch draws exactly what
a single run with generator ``r`` draws, in the same order, and makes the same
floating-point operations, so its result is bit for bit that of
:meth:`Optimizer.minimize` (a single run is a batch of one).
:meth:`Optimizer.minimize_batch` is what ``uavplan bench`` uses.

Algorithms are small classes in the style of pymoo: ``_initialize`` builds the
state (evaluating the first population), ``_advance`` performs one iteration;
the update equations live in their modules as pure functions whose random draws
are arguments, so that tests can inject them.
"""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import Any, ClassVar, Generic, TypeVar

import numpy as np

from planner_core.errors import OptimizerError, finite_number
from planner_core.search.optimizers.ranking import CostRanking, FeasibilityRanking, Ranking
from planner_core.search.optimizers.termination import (
    RAN_ALL_ITERATIONS,
    AnyOf,
    ExternalStop,
    Termination,
)

#: A vectorized objective: (k, n_var) candidates -> (k,) costs (lower is better), or a
#: constrained one: -> ``(costs, violations)``, two (k,) arrays (violation 0: feasible).
Objective = Callable[[np.ndarray], "np.ndarray | tuple[np.ndarray, np.ndarray]"]

#: A progress callback: called once per iteration; returning True stops the run.
Callback = Callable[["Progress"], "bool | None"]


@dataclass(frozen=True)
class Progress:
    """What a callback learns after each iteration.

    Attributes
    ----------
    iteration : int
        Iterations completed so far (1-based).
    best_cost : float
        Best cost found so far.
    evaluations : int
        Objective rows evaluated so far.
    best_x : numpy.ndarray, shape (n_var,)
        A copy of the best vector found so far.
    best_violation : float
        Its total constraint violation (0: feasible, or an unconstrained objective).
    """

    iteration: int
    best_cost: float
    evaluations: int
    best_x: np.ndarray
    best_violation: float = 0.0


@dataclass(frozen=True)
class OptimizeResult:
    """Outcome of one run.

    Attributes
    ----------
    x : numpy.ndarray, shape (n_var,)
        Best vector found (inside the bounds).
    cost : float
        Its cost.
    evaluations : int
        Objective rows evaluated (initial and opposition populations, every
        iteration's moths, every chaos, Cauchy or annealing trial).
    iterations : int
        Iterations performed (fewer than requested if a criterion stopped the run).
    history : numpy.ndarray, shape (iterations,)
        Cost of the best solution after each iteration (non-increasing under
        the cost ranking; under the feasibility rules it may rise when a
        feasible solution replaces a cheaper infeasible one).
    stopped : bool
        True if a termination criterion (or the callback) stopped the run.
    algorithm : str
        Registry name of the algorithm.
    violation : float
        Total constraint violation of ``x`` (0: feasible or unconstrained).
    violation_history : numpy.ndarray, shape (iterations,)
        Violation of the best solution after each iteration (non-increasing
        under the feasibility rules without an epsilon level).
    stopped_by : str
        The name of the termination criterion that ended the run
        (:mod:`planner_core.search.optimizers.termination`):
        ``"max_iterations"`` when it performed all its iterations.
    """

    x: np.ndarray
    cost: float
    evaluations: int
    iterations: int
    history: np.ndarray
    stopped: bool
    algorithm: str
    violation: float = 0.0
    violation_history: np.ndarray = field(default_factory=lambda: np.zeros(0))
    stopped_by: str = RAN_ALL_ITERATIONS


# --------------------------------------------------------------------------- validation


def check_int(name: str, value: Any, minimum: int) -> None:
    """Raise OptimizerError(name) unless ``value`` is an integer >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise OptimizerError(name, f"must be an integer, got {value!r}")
    if value < minimum:
        raise OptimizerError(name, f"must be >= {minimum}, got {value}")


#: ``check_real(name, value, low=..., high=..., low_open=..., high_open=...)``: raise
#: OptimizerError(name) unless ``value`` is a finite real in the given range.
check_real = partial(finite_number, error=OptimizerError)


@dataclass(frozen=True)
class MFOParams:
    """Parameters of Moth-Flame Optimization (paper Table 5 defaults).

    Attributes
    ----------
    population : int
        Number of moths N (also the initial number of flames), >= 2.
    iterations : int
        Number of iterations T, >= 1.
    b : float
        Logarithmic spiral shape constant, > 0 (Mirjalili uses 1).
    """

    population: int = 30
    iterations: int = 1000
    b: float = 1.0

    def __post_init__(self) -> None:
        check_int("population", self.population, 2)
        check_int("iterations", self.iterations, 1)
        check_real("b", self.b, low=0.0, low_open=True)


def validate_bounds(lower: Any, upper: Any) -> tuple[np.ndarray, np.ndarray]:
    """Check and convert the bounds.

    Parameters
    ----------
    lower, upper : array_like, shape (n_var,)
        Box bounds; finite, ``lower < upper`` in every coordinate.

    Returns
    -------
    tuple of numpy.ndarray, each shape (n_var,)
        Float copies of ``lower`` and ``upper``.

    Raises
    ------
    OptimizerError
        Naming ``bounds``.
    """
    try:
        lb = np.array(lower, dtype=float)
        ub = np.array(upper, dtype=float)
    except (TypeError, ValueError) as exc:
        raise OptimizerError("bounds", f"lower and upper must be numeric arrays ({exc})") from exc
    if lb.ndim != 1 or ub.ndim != 1:
        raise OptimizerError(
            "bounds", f"lower and upper must be 1-D, got shapes {lb.shape} and {ub.shape}"
        )
    if lb.shape != ub.shape:
        raise OptimizerError(
            "bounds", f"lower and upper differ in shape: {lb.shape} and {ub.shape}"
        )
    if lb.size == 0:
        raise OptimizerError("bounds", "there must be at least one variable")
    if not (np.all(np.isfinite(lb)) and np.all(np.isfinite(ub))):
        raise OptimizerError("bounds", "lower and upper must be finite")
    bad = np.flatnonzero(lb >= ub)
    if bad.size:
        i = int(bad[0])
        raise OptimizerError(
            "bounds", f"lower must be < upper in every coordinate; index {i}: {lb[i]} >= {ub[i]}"
        )
    return lb, ub


def validate_initial(
    initial: Any, n_var: int, population: int, lb: np.ndarray, ub: np.ndarray
) -> np.ndarray | None:
    """Check the warm-start solutions and clip them to the bounds.

    Parameters
    ----------
    initial : array_like, shape (k, n_var) or (n_var,), or None
        Seed solutions, ``k <= population``; a 1-D array is one seed.
    n_var, population : int
        Problem size and population size.
    lb, ub : numpy.ndarray, shape (n_var,)
        Bounds.

    Returns
    -------
    numpy.ndarray, shape (k, n_var), or None
        Clipped float copy.
    """
    if initial is None:
        return None
    try:
        seeds = np.array(initial, dtype=float)
    except (TypeError, ValueError) as exc:
        raise OptimizerError("initial", f"must be a numeric array ({exc})") from exc
    if seeds.ndim == 1:
        seeds = seeds[None, :]
    if seeds.ndim != 2 or seeds.shape[1] != n_var:
        raise OptimizerError("initial", f"must have shape (k, {n_var}), got {seeds.shape}")
    if seeds.shape[0] > population:
        raise OptimizerError(
            "initial", f"has {seeds.shape[0]} rows, more than the population ({population})"
        )
    if not np.all(np.isfinite(seeds)):
        raise OptimizerError("initial", "must be finite")
    return np.clip(seeds, lb, ub)


def random_population(rand: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """Uniform population ``lb + rand * (ub - lb)`` (MFO.m's initialization).

    ``rand`` are uniform draws in [0, 1), shape (..., n, n_var); the result has its shape.
    """
    return lb + rand * (ub - lb)


def clip_to_bounds(x: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """Clip ``x`` (shape (..., n_var)) to ``[lb, ub]`` in place and return it."""
    np.maximum(x, lb, out=x)
    np.minimum(x, ub, out=x)
    return x


class Evaluator:
    """Calls the objective, checks its answer and counts evaluated rows.

    Parameters
    ----------
    objective : Objective
        The user's vectorized objective: costs, or ``(costs, violations)``.
    """

    __slots__ = ("_zeros", "count", "objective")

    def __init__(self, objective: Objective) -> None:
        if not callable(objective):
            raise OptimizerError("objective", "must be callable")
        self.objective = objective
        self.count = 0
        self._zeros: dict[int, np.ndarray] = {}

    def __call__(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Evaluate ``x`` (shape (k, n_var)); return costs and violations (each (k,), float).

        An objective that returns costs only has violation 0 everywhere (a
        shared read-only array). NaN costs or violations are ranked worst by
        the sorts and never accepted by the comparisons of the algorithms.
        """
        answer = self.objective(x)
        k = x.shape[0]
        if isinstance(answer, tuple):
            if len(answer) != 2:
                raise OptimizerError(
                    "objective",
                    f"must return costs or (costs, violations), got {len(answer)} items",
                )
            costs = np.asarray(answer[0], dtype=float)
            violations = np.asarray(answer[1], dtype=float)
            if violations.shape != (k,):
                raise OptimizerError(
                    "objective",
                    f"violations must have shape ({k},) for input {x.shape}, "
                    f"got {violations.shape}",
                )
        else:
            costs = np.asarray(answer, dtype=float)
            violations = self._zeros.get(k)
            if violations is None:
                violations = np.zeros(k)
                violations.flags.writeable = False
                self._zeros[k] = violations
        if costs.shape != (k,):
            raise OptimizerError(
                "objective", f"must return shape ({k},) for input {x.shape}, got {costs.shape}"
            )
        self.count += k
        return costs, violations


class StrictRecord(Evaluator):
    """An :class:`Evaluator` that keeps the best row it ever evaluated by Deb's plain rules.

    For a ranking with a level (the epsilon schedule) the swarm compares routes
    with violations up to the level as feasible, so its best flame, and the
    optimizer's record of the best, may trade a truly feasible route for a
    cheaper, slightly infeasible one while the level is above 0, and the feasible
    one is lost (a feasible warm start, say). The run's result is judged by the
    plain rules: this record, which sees every evaluated row, is what a relaxed
    run returns. One run only (a level is kept per run).
    """

    __slots__ = ("best_cost", "best_violation", "best_x", "rules")

    def __init__(self, objective: Objective, n_var: int) -> None:
        super().__init__(objective)
        self.rules = FeasibilityRanking()
        self.best_x = np.full(n_var, np.nan)
        self.best_cost = math.inf
        self.best_violation = math.inf

    def __call__(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        costs, violations = super().__call__(x)
        i = int(self.rules.order(costs, violations)[0])
        c, v = float(costs[i]), float(violations[i])
        if self.rules.better(c, v, self.best_cost, self.best_violation):
            self.best_x = np.array(x[i], dtype=float)
            self.best_cost, self.best_violation = c, v
        return costs, violations


class State:
    """Mutable state of a batch of ``R`` runs (algorithms add their own attributes).

    Attributes
    ----------
    lb, ub : numpy.ndarray, shape (n_var,)
        Bounds.
    evaluate : Evaluator
        Counting objective (all runs' rows).
    rngs : tuple of numpy.random.Generator, length R
        Each run's generator.
    ranking : Ranking
        How two solutions compare.
    runs : int
        R.
    evaluations : numpy.ndarray of int, shape (R,)
        Objective rows evaluated per run.
    best_x : numpy.ndarray, shape (R, n_var)
        Best vector so far of every run (a private copy).
    best_cost, best_violation : numpy.ndarray, shape (R,)
        Their costs and violations.
    """

    def __init__(
        self,
        lb: np.ndarray,
        ub: np.ndarray,
        evaluate: Evaluator,
        rngs: tuple[np.random.Generator, ...],
        ranking: Ranking | None = None,
    ) -> None:
        self.lb = lb
        self.ub = ub
        self.evaluate = evaluate
        self.rngs = rngs
        self.runs = len(rngs)
        self.ranking = ranking if ranking is not None else CostRanking()
        self.evaluations = np.zeros(self.runs, dtype=np.int64)
        self.best_x = np.empty((self.runs, lb.size))
        self.best_cost = np.full(self.runs, math.inf)
        self.best_violation = np.full(self.runs, math.inf)

    def draw(self, method: str, *args: Any, **kwargs: Any) -> np.ndarray:
        """Call ``method`` of every run's generator with the same arguments; stack the draws.

        Returns an array of shape ``(R, *shape)``: row ``r`` is what generator ``r``
        returns on its own.
        """
        if self.runs == 1:
            return np.asarray(getattr(self.rngs[0], method)(*args, **kwargs))[None]
        if method == "random" and len(args) == 1 and not kwargs:
            # Straight into one array (the same stream as a draw of that shape).
            shape = args[0] if isinstance(args[0], tuple) else (args[0],)
            out = np.empty((self.runs, *shape))
            for g, row in zip(self.rngs, out, strict=True):
                g.random(shape, out=row)
            return out
        return np.stack([getattr(g, method)(*args, **kwargs) for g in self.rngs])

    def evaluate_runs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Evaluate ``m`` rows of every run, ``x`` shape (R, m, n_var); costs and violations (R, m).

        The objective gets one (R*m, n_var) array, run 0's rows first (for one run
        a view of ``x``, read-only if ``x`` is).
        """
        r, m = x.shape[0], x.shape[1]
        costs, violations = self.evaluate(x.reshape(r * m, x.shape[2]))
        self.evaluations += m
        return costs.reshape(r, m), violations.reshape(r, m)

    def evaluate_some(self, runs: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Evaluate one row for each run in ``runs`` (shape (k,)), ``x`` shape (k, n_var)."""
        costs, violations = self.evaluate(x)
        self.evaluations[runs] += 1
        return costs, violations

    def offer(self, x: np.ndarray, cost: np.ndarray, violation: np.ndarray) -> None:
        """Keep ``x[r]`` (shape (R, n_var)) as run r's best if the ranking prefers it."""
        better = self.ranking.better_many(cost, violation, self.best_cost, self.best_violation)
        if better.any():
            self.best_cost[better] = cost[better]
            self.best_violation[better] = violation[better]
            self.best_x[better] = x[better]


StateT = TypeVar("StateT", bound=State)


class Optimizer(ABC, Generic[StateT]):
    """Base class of the optimizers; subclasses set ``name``, ``label`` and ``params_type``.

    Parameters
    ----------
    params : params_type, optional
        Frozen parameter dataclass; ``params_type()`` (the paper's defaults) if None.
    ranking : Ranking, optional
        How two solutions compare (:mod:`planner_core.search.optimizers.ranking`);
        None: :class:`CostRanking`, the published algorithms' comparison.
    """

    name: ClassVar[str]
    #: Display name in reports and pictures ("OLTC-MFO").
    label: ClassVar[str]
    params_type: ClassVar[type]

    def __init__(self, params: Any = None, ranking: Ranking | None = None) -> None:
        if ranking is not None and not isinstance(ranking, Ranking):
            raise OptimizerError("ranking", f"must be a Ranking, got {type(ranking).__name__}")
        self.ranking = ranking if ranking is not None else CostRanking()
        if params is None:
            params = self.params_type()
        # Exact type: OLTCMFOParams is an MFOParams, but MFO would silently ignore
        # its extra fields.
        if type(params) is not self.params_type:
            raise OptimizerError(
                "params",
                f"{self.name} takes {self.params_type.__name__}, got {type(params).__name__}",
            )
        self.params = params

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r}, ranking={self.ranking!r})"

    def minimize(
        self,
        objective: Objective,
        lower: Any,
        upper: Any,
        rng: np.random.Generator,
        callback: Callback | None = None,
        initial: Any = None,
        termination: Termination | None = None,
    ) -> OptimizeResult:
        """Minimize ``objective`` over the box ``[lower, upper]``.

        Parameters
        ----------
        objective : Objective
            Vectorized: (k, n_var) -> (k,) costs, or ``(costs, violations)`` for the
            feasibility ranking. Always called with a 2-D array; the array may be a
            read-only view reused by the next call (copy it to keep it).
        lower, upper : array_like, shape (n_var,)
            Bounds (finite, ``lower < upper``).
        rng : numpy.random.Generator
            Source of every random draw.
        callback : callable, optional
            ``callback(progress) -> bool | None``, called after every iteration;
            returning True stops the run (an :class:`ExternalStop` asked after
            ``termination``).
        initial : array_like, shape (k, n_var), optional
            Seed solutions (``k <= population``) that replace the first ``k`` random
            initial moths (clipped to the bounds). With None the algorithm is exactly
            the published one.
        termination : Termination, optional
            When to stop before the ``iterations`` parameter
            (:mod:`planner_core.search.optimizers.termination`); None: run them all.

        Returns
        -------
        OptimizeResult
        """
        if callback is not None:
            stop = ExternalStop(callback)
            termination = stop if termination is None else AnyOf(termination, stop)
        if termination is not None and not isinstance(termination, Termination):
            raise OptimizerError(
                "termination", f"must be a Termination, got {type(termination).__name__}"
            )
        return self._run(objective, lower, upper, (rng,), termination, initial)[0]

    def minimize_batch(
        self,
        objective: Objective,
        lower: Any,
        upper: Any,
        rngs: Sequence[np.random.Generator],
        initial: Any = None,
    ) -> list[OptimizeResult]:
        """Run ``len(rngs)`` independent minimizations together, all iterations each.

        Result ``r`` is bit for bit ``self.minimize(objective, lower, upper,
        rngs[r], initial=initial)``; the runs advance as one array, so the whole
        batch costs little more than one run when the objective is cheap.

        Parameters
        ----------
        objective : Objective
            As for :meth:`minimize`; it gets the rows of several runs in one call
            (each row must be evaluated on its own, as the benchmark functions do).
        lower, upper : array_like, shape (n_var,)
        rngs : sequence of numpy.random.Generator, length R >= 1
            One generator per run (distinct objects).
        initial : array_like, shape (k, n_var), optional
            Seeds for every run.

        Returns
        -------
        list of OptimizeResult, length R
        """
        rngs = tuple(rngs)
        if not rngs:
            raise OptimizerError("rngs", "needs at least one generator")
        if len({id(g) for g in rngs}) != len(rngs):
            raise OptimizerError("rngs", "every run needs its own generator object")
        if len(rngs) > 1 and self.ranking.per_run_state:
            raise OptimizerError(
                "ranking",
                f"{self.ranking!r} keeps a level per run (an epsilon schedule); "
                "run such runs one at a time",
            )
        return self._run(objective, lower, upper, rngs, None, initial)

    def _run(
        self,
        objective: Objective,
        lower: Any,
        upper: Any,
        rngs: tuple[Any, ...],
        termination: Termination | None,
        initial: Any,
    ) -> list[OptimizeResult]:
        """The iteration loop of a batch of ``len(rngs)`` runs (a termination only for one)."""
        lb, ub = validate_bounds(lower, upper)
        for rng in rngs:
            if not isinstance(rng, np.random.Generator):
                raise OptimizerError(
                    "rng", f"must be a numpy.random.Generator, got {type(rng).__name__}"
                )
        population: int = self.params.population
        iterations: int = self.params.iterations
        seeds = validate_initial(initial, lb.size, population, lb, ub)
        ranking = self.ranking
        # A relaxed ranking (one run): the result is the best row by the plain rules.
        record = StrictRecord(objective, lb.size) if ranking.per_run_state else None
        evaluator = record if record is not None else Evaluator(objective)
        state = self._initialize(State(lb, ub, evaluator, rngs, ranking), seeds)
        runs = len(rngs)
        history = np.empty((runs, iterations))
        violation_history = np.empty((runs, iterations))
        stopped_by = RAN_ALL_ITERATIONS
        stopped = False
        done = 0
        advance = self._advance
        staged = ranking.uses_violation
        if termination is not None:
            termination.start()
        for iteration in range(1, iterations + 1):
            if staged:
                ranking.at_iteration(iteration)
            advance(state, iteration)
            if record is not None:
                state.best_cost[0] = record.best_cost
                state.best_violation[0] = record.best_violation
                state.best_x[0] = record.best_x
            history[:, iteration - 1] = state.best_cost
            violation_history[:, iteration - 1] = state.best_violation
            done = iteration
            if termination is not None and termination.done(
                Progress(
                    iteration,
                    float(state.best_cost[0]),
                    state.evaluate.count,
                    state.best_x[0].copy(),
                    float(state.best_violation[0]),
                )
            ):
                stopped_by = termination.fired.name
                stopped = True
                break
        return [
            OptimizeResult(
                x=state.best_x[r].copy(),
                cost=float(state.best_cost[r]),
                evaluations=int(state.evaluations[r]),
                iterations=done,
                history=history[r, :done].copy(),
                stopped=stopped,
                algorithm=self.name,
                violation=float(state.best_violation[r]),
                violation_history=violation_history[r, :done].copy(),
                stopped_by=stopped_by,
            )
            for r in range(runs)
        ]

    @abstractmethod
    def _initialize(self, state: State, seeds: np.ndarray | None) -> StateT:
        """Draw and evaluate the first population of every run; return the (extended) state."""

    @abstractmethod
    def _advance(self, state: StateT, iteration: int) -> None:
        """Perform iteration ``iteration`` (1-based) of every run and update ``state.best_*``."""
