"""Moth-Flame Optimization, as in Mirjalili's 2015 ``MFO.m`` (paper eqs. 11-16).

One iteration ``l = 1..T`` (N moths, T iterations, b the spiral constant):

* flame number ``round(N - l*((N-1)/T))`` (MATLAB's ``round``: halves away from
  zero, not numpy's half-to-even);
* ``a = -1 + l*(-1/T)`` goes linearly from -1 to -2; ``t = (a-1)*rand + 1`` is
  drawn independently for every moth *and every dimension*;
* every moth i moves on the logarithmic spiral ``D*exp(b*t)*cos(2*pi*t) + F``
  with ``D = |F_i - M_i|`` measured to its own flame i; moths i beyond the flame
  number spiral around the last flame ``F_flame_no`` (still with ``D`` measured to
  flame i, as ``MFO.m`` does);
* moths are clipped to the bounds and evaluated; the flames become the best N of
  the previous flames and the new moths (a stable sort of ``[moths; flames]``,
  so ties keep ``MFO.m``'s order). "Best" is the injected ranking's order
  (:mod:`planner_core.search.optimizers.ranking`): the cost, as in ``MFO.m``, by
  default; Deb's feasibility rules for constrained objectives.

The one deliberate difference from ``MFO.m``: there the merge uses
``previous_population``, the moths of the *previous* iteration, so each iteration's
moths enter the flames one iteration late (the second iteration merges the initial
moths with themselves and the last iteration's moths are never used). Here, as in
the MFO paper's text and docs/model.md, the flames are the best N of the previous
flames and the moths just evaluated. The loop is arranged as initialize (evaluate
the first N moths, sort them into flames) then T iterations of spiral, evaluate,
merge, so a run costs ``N*(T+1)`` evaluations and its last moths are used.

The update equations are pure functions below (random draws are arguments); the
class precomputes the schedules and draws the spiral's uniform numbers in blocks
of iterations, which is the same algorithm with fewer numpy calls. The state
carries a leading run axis (:mod:`planner_core.search.optimizers.base`): a batch of
R runs moves R swarms with the same numpy calls, each run drawing from its own
generator exactly what a single run draws.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from planner_core.search.optimizers.base import (
    MFOParams,
    Optimizer,
    State,
    random_population,
)
from planner_core.search.optimizers.ranking import CostRanking, Ranking
from planner_core.search.optimizers.spiral_kernels import (
    merge_by_cost,
    spiral_factors,
    spiral_move,
)

#: Spiral draws per block of iterations. 8192 doubles (64 KiB) stay below glibc's
#: mmap threshold and in cache; larger blocks measured slower (page faults).
BLOCK_DRAWS = 1 << 13


# --------------------------------------------------------------------------- pure update equations


def matlab_round(x: np.ndarray) -> np.ndarray:
    """Round halves away from zero, as MATLAB's ``round`` does (numpy rounds half to even)."""
    x = np.asarray(x, dtype=float)
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


def flame_numbers(population: int, iterations: int) -> np.ndarray:
    """Flame-number schedule, eq. (16): ``round(N - l*((N-1)/T))`` for ``l = 1..T``.

    Parameters
    ----------
    population : int
        N.
    iterations : int
        T.

    Returns
    -------
    numpy.ndarray of int, shape (T,)
        Entry ``l - 1`` is the flame number of iteration ``l``; it ends at 1.
    """
    it = np.arange(1, iterations + 1, dtype=float)
    return matlab_round(population - it * ((population - 1) / iterations)).astype(np.intp)


def a_schedule(iterations: int) -> np.ndarray:
    """``a = -1 + l*(-1/T)`` for ``l = 1..T``, shape (T,): from just below -1 down to -2."""
    it = np.arange(1, iterations + 1, dtype=float)
    return -1.0 + it * (-1.0 / iterations)


def cos_2pi(t: np.ndarray) -> np.ndarray:
    """``cos(2*pi*t)`` elementwise, as accurate as ``np.cos(2*np.pi*t)`` and faster.

    numpy's float64 ``cos`` here is scalar libm code whose cost grows with the size
    of the argument. Reducing ``t`` exactly, ``v = |t - rint(t)|`` in [0, 1/2], and
    using ``cos(2*pi*v) = sin(2*pi*(1/4 - v))`` keeps the argument in
    [-pi/2, pi/2]: on a block of 8100 spiral draws 68 us against 99 us, errors of a
    few 1e-16 (the order of the rounding of ``2*pi*t`` itself). On the 900 values of
    one benchmark-function call the extra numpy calls cancel the gain, so only the
    spiral uses it.
    """
    v = t - np.rint(t)
    np.abs(v, out=v)
    np.subtract(0.25, v, out=v)
    v *= 2.0 * np.pi
    np.sin(v, out=v)
    return v


def spiral_t(a: np.ndarray | float, r: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Spiral parameter ``t = (a - 1)*r + 1`` from uniform draws ``r`` in [0, 1).

    ``a`` broadcasts against ``r`` (a scalar, or shape (K, 1, 1) for a block of
    K iterations of (N, n_var) draws). The result lies in ``(a, 1]``. ``out`` may
    be ``r`` itself.
    """
    out = np.multiply(np.asarray(a, dtype=float) - 1.0, r, out=out)
    out += 1.0
    return out


def spiral_factor(t: np.ndarray, b: float, overwrite_t: bool = False) -> np.ndarray:
    """Logarithmic-spiral factor ``exp(b*t)*cos(2*pi*t)`` (eq. 15 without ``D`` and ``F``).

    With ``overwrite_t`` the array ``t`` is used as scratch space (saves an allocation).
    """
    out = cos_2pi(t)
    scratch = t if overwrite_t else np.array(t, dtype=float)
    if b != 1.0:
        scratch *= b
    np.exp(scratch, out=scratch)
    out *= scratch
    return out


def spiral_update(
    moths: np.ndarray,
    flames: np.ndarray,
    flame_no: int,
    factor: np.ndarray,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Move every moth on its spiral, eq. (15) (not yet clipped to the bounds).

    Moth ``i`` (0-based) goes to ``|F_i - M_i| * factor_i + F_c`` with ``c = i`` if
    ``i < flame_no`` and ``c = flame_no - 1`` (the last flame) otherwise.

    Parameters
    ----------
    moths, flames : numpy.ndarray, shape (..., N, n_var)
        Current moths and the flames sorted best first (leading axes: runs).
    flame_no : int
        Number of flames in use, 1 <= flame_no <= N.
    factor : numpy.ndarray, shape (..., N, n_var)
        ``spiral_factor(t, b)`` for the draws of this iteration.
    out : numpy.ndarray, shape (..., N, n_var), optional
        Where to write the result; may be ``moths`` itself.

    Returns
    -------
    numpy.ndarray, shape (..., N, n_var)
        New moth positions.
    """
    if out is None:
        out = np.empty_like(moths, dtype=float)
    np.subtract(flames, moths, out=out)
    np.abs(out, out=out)
    out *= factor
    if flame_no >= flames.shape[-2]:
        out += flames
    else:
        out[..., :flame_no, :] += flames[..., :flame_no, :]
        out[..., flame_no:, :] += flames[..., flame_no - 1 : flame_no, :]
    return out


def select_best(costs: np.ndarray, n: int) -> np.ndarray:
    """Indices of the ``n`` lowest costs, best first; ties keep their order (stable).

    (For 2N = 60 a stable ``argsort`` measured faster than ``argpartition`` plus a
    sort of the N survivors: 2.8 us against 4.9 us.)
    """
    return costs.argsort(kind="stable")[:n]


def merge_flames(
    moths: np.ndarray,
    moth_costs: np.ndarray,
    flames: np.ndarray,
    flame_costs: np.ndarray,
    ranking: Ranking | None = None,
    moth_violations: np.ndarray | None = None,
    flame_violations: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Best N of ``[moths; flames]`` (stable: moths first on ties, as ``MFO.m``).

    Parameters
    ----------
    moths : numpy.ndarray, shape (N, n_var)
    moth_costs : numpy.ndarray, shape (N,)
    flames : numpy.ndarray, shape (N_f, n_var)
    flame_costs : numpy.ndarray, shape (N_f,)
    ranking : Ranking, optional
        None: by cost (:class:`CostRanking`).
    moth_violations, flame_violations : numpy.ndarray, shapes (N,) and (N_f,), optional
        Violations for the ranking (None: 0).

    Returns
    -------
    tuple of numpy.ndarray, shapes (N, n_var) and (N,)
        New flames and their costs, best first.
    """
    both = np.concatenate([moths, flames])
    both_costs = np.concatenate([moth_costs, flame_costs])
    mv = np.zeros(len(moth_costs)) if moth_violations is None else moth_violations
    fv = np.zeros(len(flame_costs)) if flame_violations is None else flame_violations
    order = (ranking or CostRanking()).order(both_costs, np.concatenate([mv, fv]))
    keep = order[: moths.shape[0]]
    return both[keep], both_costs[keep]


# --------------------------------------------------------------------------- the algorithm


class MothFlameState(State):
    """State of a batch of R MFO-family runs.

    ``pool`` (shape (R, 2N, n_var)) holds each run's moths in rows ``[0, N)`` and
    its flames, sorted best first, in rows ``[N, 2N)``; ``pool_cost`` and
    ``pool_violation`` (shape (R, 2N)) their costs and violations.
    ``factors`` is the current block of spiral factors, shape (R, K, N, n_var),
    valid for iterations ``block_start + 1 .. block_start + K``.
    """

    def __init__(self, base: State, population: int) -> None:
        super().__init__(base.lb, base.ub, base.evaluate, base.rngs, base.ranking)
        n_var = base.lb.size
        runs = base.runs
        self.n = population
        self.pool = np.empty((runs, 2 * population, n_var))
        self.pool_cost = np.empty((runs, 2 * population))
        self.pool_violation = np.zeros((runs, 2 * population))
        self.moths = self.pool[:, :population]
        self.flames = self.pool[:, population:]
        self.moth_cost = self.pool_cost[:, :population]
        self.flame_cost = self.pool_cost[:, population:]
        self.moth_violation = self.pool_violation[:, :population]
        self.flame_violation = self.pool_violation[:, population:]
        # Row r's pool starts at flat row r*2N: the merge gathers with one index.
        self.pool_rows = self.pool.reshape(runs * 2 * population, n_var)
        self.row_offset = (2 * population) * np.arange(runs)[:, None]
        self.run_index = np.arange(runs)
        # A read-only view of the moths: what the objective receives (for one run,
        # without a copy).
        self.moths_view = self.moths.view()
        self.moths_view.flags.writeable = False
        self.block_start = 0
        self.factors = np.empty((runs, 0, population, n_var))
        self.flame_no: list[int] = []
        self.a = np.empty(0)

    def rank(self, costs: np.ndarray, violations: np.ndarray, n: int) -> np.ndarray:
        """Indices of the ``n`` best of every run by the ranking, best first, shape (R, n)."""
        return self.ranking.order(costs, violations)[:, :n]

    def gather(self, x: np.ndarray, keep: np.ndarray) -> np.ndarray:
        """``x[r, keep[r]]`` for every run r; ``x`` shape (R, k, ...), ``keep`` (R, n)."""
        return x[self.run_index[:, None], keep]

    def set_flames(self, x: np.ndarray, costs: np.ndarray, violations: np.ndarray) -> None:
        """Rank ``x`` (shape (R, k >= N, n_var)); keep each run's best N as its flames.

        Also starts the record of the best: the best flame, with a NaN cost or
        violation (only when all are NaN: rankings put NaN last) recorded as +inf.
        """
        keep = self.rank(costs, violations, self.n)
        self.flames[:] = self.gather(x, keep)
        self.flame_cost[:] = self.gather(costs, keep)
        self.flame_violation[:] = self.gather(violations, keep)
        best = self.flame_cost[:, 0]
        self.best_cost[:] = np.where(np.isnan(best), math.inf, best)
        v = self.flame_violation[:, 0]
        self.best_violation[:] = np.where(np.isnan(v), math.inf, v)
        self.best_x[:] = self.flames[:, 0]

    def merge(self) -> None:
        """The flames become the best N of each run's ``[moths; flames]`` (stable)."""
        keep = self.rank(self.pool_cost, self.pool_violation, self.n)
        rows = keep + self.row_offset
        self.flames[:] = self.pool_rows[rows]
        self.flame_cost[:] = self.pool_cost.ravel()[rows]
        self.flame_violation[:] = self.pool_violation.ravel()[rows]

    def replace_best_flames(
        self, runs: np.ndarray, x: np.ndarray, cost: np.ndarray, violation: np.ndarray
    ) -> None:
        """Put accepted trials ``x`` (shape (k, n_var)) in the place of the best flames of
        ``runs`` (shape (k,)).
        """
        self.flames[runs, 0] = x
        self.flame_cost[runs, 0] = cost
        self.flame_violation[runs, 0] = violation


class MFO(Optimizer[MothFlameState]):
    """Moth-Flame Optimization (Mirjalili 2015), vectorized over the population.

    Draw order (fixed, so that a seed reproduces a run): ``rng.random((N, n_var))``
    for the initial moths; then, per block of ``K = min(iterations left,
    max(1, 8192 // (N*n_var)))`` iterations, ``rng.random((K, N, n_var))`` for the
    spiral's ``t``.
    """

    name = "mfo"
    label = "MFO"
    params_type = MFOParams
    #: State class built by ``_new_state`` (variants extend it).
    state_type: ClassVar[type[MothFlameState]] = MothFlameState

    params: MFOParams

    # ---- initialization

    def _initial_moths(self, state: State, seeds: np.ndarray | None) -> np.ndarray:
        """Uniform random moths, shape (R, N, n_var); seeds replace every run's first rows."""
        rand = state.draw("random", (self.params.population, state.lb.size))
        moths = random_population(rand, state.lb, state.ub)
        if seeds is not None:
            moths[:, : seeds.shape[0]] = seeds
        return moths

    def _new_state(self, state: State) -> MothFlameState:
        s = self.state_type(state, self.params.population)
        s.flame_no = flame_numbers(self.params.population, self.params.iterations).tolist()
        s.a = a_schedule(self.params.iterations)
        return s

    def _initialize(self, state: State, seeds: np.ndarray | None) -> MothFlameState:
        s = self._new_state(state)
        moths = self._initial_moths(state, seeds)
        costs, violations = s.evaluate_runs(moths)
        s.ranking.start(violations[0], self.params.iterations)
        s.moths[:] = moths
        s.moth_cost[:] = costs
        s.moth_violation[:] = violations
        s.set_flames(moths, costs, violations)
        return s

    # ---- random blocks

    def _block_length(self, s: MothFlameState, iteration: int) -> int:
        per_iteration = s.n * s.lb.size
        return max(1, min(self.params.iterations - iteration + 1, BLOCK_DRAWS // per_iteration))

    def _refill(self, s: MothFlameState, iteration: int) -> None:
        """Draw the spiral numbers of the next block of iterations (from ``iteration``)."""
        k = self._block_length(s, iteration)
        r = s.draw("random", (k, s.n, s.lb.size))
        # spiral_factor(spiral_t(a, r), b) in one compiled pass, bit for bit.
        spiral_factors(
            r.reshape(-1, s.n * s.lb.size), s.a[iteration - 1 : iteration - 1 + k], self.params.b
        )
        s.factors = r
        s.block_start = iteration - 1

    # ---- one iteration

    def _advance(self, state: MothFlameState, iteration: int) -> None:
        self._spiral_step(state, iteration)

    def _spiral_step(self, s: MothFlameState, iteration: int) -> None:
        """Spiral every moth (eq. 15), clip, evaluate, merge into the flames."""
        k = iteration - 1 - s.block_start
        if k >= s.factors.shape[1]:
            self._refill(s, iteration)
            k = 0
        # spiral_update then clip_to_bounds, in place, in one compiled pass, bit for bit.
        spiral_move(s.pool, s.n, s.flame_no[iteration - 1], s.factors, k, s.lb, s.ub)
        s.moth_cost[:], s.moth_violation[:] = s.evaluate_runs(s.moths_view)
        if type(s.ranking) is CostRanking:
            # merge then offer, in one compiled pass, bit for bit.
            merge_by_cost(
                s.pool, s.pool_cost, s.pool_violation, s.n, s.best_x, s.best_cost, s.best_violation
            )
        else:
            s.merge()
            s.offer(s.flames[:, 0], s.flame_cost[:, 0], s.flame_violation[:, 0])


__all__ = [
    "MFO",
    "MothFlameState",
    "a_schedule",
    "cos_2pi",
    "flame_numbers",
    "matlab_round",
    "merge_flames",
    "select_best",
    "spiral_factor",
    "spiral_t",
    "spiral_update",
]
