"""OLTC-MFO: MFO with random opposition, Logistic-Tent chaos and Cauchy mutation.

The paper's Algorithm 2 (eqs. 17-22) on top of :mod:`planner_core.search.optimizers.mfo`:

1. **Random opposition-based learning** of the initial population (eq. 18):
   ``OM = lb + ub - rand*M`` with ``rand`` drawn per moth and per dimension in
   [0, 1); ``OM`` is clipped to the bounds; the best N of ``[M; OM]`` (2N
   evaluations, stable sort) become the initial moths (kept in their order in
   ``[M; OM]``) and, sorted, the initial flames.
2. Each iteration, in the order of Algorithm 2 (after the flames are updated and
   before the moths move):

   a. **Logistic-Tent chaos** (eq. 19, Algorithm 1): one uniform draw per iteration;
      if it is below ``chaos_probability`` (0.2), the chaotic state ``z`` (one value
      per dimension, seeded from the generator at initialization and *carried
      across iterations*: it advances by one map step each time it is used) gives
      the trial ``X' = (1 - lam)*X_best + lam*(lb + z*(ub - lb))`` with
      ``lam = (T - l + 1)/T`` (or, with ``chaos_weight_min`` ``w``,
      ``lam = w**((l - 1)/T)``: see :func:`chaos_weight`).
   b. **Cauchy mutation** (eqs. 20-21) of the best flame:
      ``X' = X + X*tan((xi - 1/2)*pi)`` applied to a random subset of dimensions
      (each with probability ``cauchy_rate``, default ``1/n_var``, and always at
      least one, chosen uniformly), clipped to the bounds.

   Each trial is evaluated and replaces the best flame only if
   ``p = f(X') - f(X_best) < 0`` (eq. 22) or, under the feasibility ranking,
   if Deb's rules prefer it (:mod:`planner_core.search.optimizers.ranking`).
3. The moths then spiral around the flames exactly as in MFO.

Choices where the paper is ambiguous (kept deliberately):

* *Chaotic value into the bounds*: ``lb + z*(ub - lb)`` is the chaotic point; the
  trial is the convex combination with the best flame, with a weight shrinking
  linearly from 1 (a pure chaotic point, global search) to 1/T (a small chaotic
  step around the best, local search). Taking the chaotic point itself would be a
  random restart that is almost never better than the best flame; the
  combination also stays inside the bounds by construction.
  Measured on the paper's route scenario (geometric start, Deb's rules, 20
  seeds), the linear weight never produced an accepted trial (0 of about 4000):
  a step of 1/T of the way to a random point still moves all 80 coordinates by
  about 0.1 % of their range at once. ``chaos_weight_min`` (an option, off by
  default so that the benchmarks and the default algorithm stay as they were)
  makes the weight fall geometrically, ``w**((l - 1)/T)``, from 1 to about
  ``w``: the trial then searches at every scale from the whole box down to
  ``w`` of it, and the same number of trials is accepted tens of times per run.
* *Acceptance of the chaotic trial*: greedy (eq. 22's test), like the Cauchy
  trial, so that the best flame is never lost; the paper gives no test for it,
  and replacing the best flame unconditionally every fifth iteration would throw
  away the best solution the spiral is built around.
* *Per-dimension mutation*: the paper says that "each dimension judges whether
  there is variation"; mutating all 30 coordinates at once with heavy-tailed
  multiplicative noise is almost never accepted, so a random subset mutates, as in
  differential evolution's binomial crossover (about two dimensions on average with
  the default rate: the forced one plus each other with probability 1/n_var).
  ``cauchy_trials`` trials can be evaluated per iteration in one call (the best is
  tested); the default 1 keeps the paper's one mutation.
* *Opposition ``rand``*: per moth and per dimension (the paper's stated purpose
  is diversity).

Note that eq. (20) is multiplicative: a coordinate at 0 never mutates, and steps
shrink towards the origin; the opposition ``lb + ub - rand*x`` also pulls
towards the centre of symmetric bounds. Both favour functions whose optimum is at
the origin, which is why :mod:`planner_core.evaluation.functions` also has shifted variants.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner_core.search.optimizers.base import (
    MFOParams,
    State,
    check_int,
    check_real,
    clip_to_bounds,
)
from planner_core.search.optimizers.chaos import DEFAULT_LOGISTIC_TENT_R, logistic_tent
from planner_core.search.optimizers.mfo import MFO, MothFlameState

#: Iterations per block of chaos and Cauchy draws (they are few per iteration, so the
#: block is longer than the spiral's).
EXTRA_BLOCK = 256


@dataclass(frozen=True)
class OLTCMFOParams(MFOParams):
    """Parameters of OLTC-MFO.

    Attributes
    ----------
    population, iterations, b
        As in :class:`MFOParams`.
    chaos_probability : float
        Probability per iteration of the Logistic-Tent trial, in [0, 1] (paper: 0.2).
    chaos_r : float
        Logistic-Tent control parameter r in (0, 4]. Default 0.5: the map is
        chaotic for every r in (0, 4]; at 0.5 its invariant density is nearly
        uniform (see :data:`planner_core.search.optimizers.chaos.DEFAULT_LOGISTIC_TENT_R`).
    cauchy_rate : float or None
        Probability that a dimension mutates, in (0, 1]; None means ``1/n_var``.
        At least one dimension always mutates.
    cauchy_trials : int
        Cauchy trial vectors per iteration (evaluated together, best one tested), >= 1.
    chaos_weight_min : float or None
        None (default): the chaotic trial's weight falls linearly, ``(T - l + 1)/T``.
        A number ``w`` in (0, 1]: it falls geometrically, ``w**((l - 1)/T)``
        (:func:`chaos_weight`).
    """

    chaos_probability: float = 0.2
    chaos_r: float = DEFAULT_LOGISTIC_TENT_R
    cauchy_rate: float | None = None
    cauchy_trials: int = 1
    chaos_weight_min: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.chaos_weight_min is not None:
            check_real("chaos_weight_min", self.chaos_weight_min, low=0.0, high=1.0, low_open=True)
        check_real("chaos_probability", self.chaos_probability, low=0.0, high=1.0)
        check_real("chaos_r", self.chaos_r, low=0.0, high=4.0, low_open=True)
        if self.cauchy_rate is not None:
            check_real("cauchy_rate", self.cauchy_rate, low=0.0, high=1.0, low_open=True)
        check_int("cauchy_trials", self.cauchy_trials, 1)


# --------------------------------------------------------------------------- pure update equations


def random_opposition(
    x: np.ndarray, lb: np.ndarray, ub: np.ndarray, rand: np.ndarray
) -> np.ndarray:
    """Random opposite population, eq. (18): ``lb + ub - rand*x``, clipped to the bounds.

    Parameters
    ----------
    x : numpy.ndarray, shape (N, n_var)
    lb, ub : numpy.ndarray, shape (n_var,)
    rand : numpy.ndarray, shape (N, n_var)
        Uniform draws in [0, 1).

    Returns
    -------
    numpy.ndarray, shape (N, n_var)
    """
    return clip_to_bounds(lb + ub - rand * x, lb, ub)


def chaos_weight(iteration: int, iterations: int, weight_min: float | None = None) -> float:
    """The chaotic trial's weight ``lam`` at iteration ``iteration`` (1-based) of ``iterations``.

    ``weight_min`` None: ``(T - l + 1)/T``, linear from 1 to 1/T. Otherwise
    ``weight_min**((l - 1)/T)``, geometric from 1 to ``weight_min**((T - 1)/T)``.
    """
    if weight_min is None:
        return (iterations - iteration + 1) / iterations
    return float(weight_min ** ((iteration - 1) / iterations))


def chaotic_trial(
    best: np.ndarray, z: np.ndarray, lb: np.ndarray, ub: np.ndarray, weight: float
) -> np.ndarray:
    """Chaotic trial ``(1 - w)*best + w*(lb + z*(ub - lb))``, clipped to the bounds.

    Parameters
    ----------
    best : numpy.ndarray, shape (n_var,) or (k, n_var)
        Best flame (of each of k runs).
    z : numpy.ndarray, same shape as ``best``
        Chaotic state in [0, 1) (already advanced by :func:`logistic_tent`).
    lb, ub : numpy.ndarray, shape (n_var,)
    weight : float
        In (0, 1]; ``(T - l + 1)/T`` at iteration ``l``.

    Returns
    -------
    numpy.ndarray, shape (1, n_var) or (k, n_var)
    """
    point = lb + z * (ub - lb)
    trial = best + weight * (point - best)
    return clip_to_bounds(np.atleast_2d(trial), lb, ub)


def cauchy_factors(xi: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Multipliers ``1 + tan((xi - 1/2)*pi)*mask`` so that ``X*factor = X + X*cauchy``.

    Parameters
    ----------
    xi : numpy.ndarray, shape (..., n_var)
        Uniform draws in [0, 1) (eq. 21).
    mask : numpy.ndarray of bool, shape (..., n_var)
        Which dimensions mutate.
    """
    # Only the mutating dimensions' tangents: elsewhere 1.0 + tan * 0.0 is 1.0 exactly.
    out = np.ones(np.shape(xi))
    out[mask] = 1.0 + np.tan((xi[mask] - 0.5) * np.pi)
    return out


def cauchy_mask(u: np.ndarray, forced: np.ndarray, rate: float) -> np.ndarray:
    """Dimensions that mutate: ``u < rate``, plus the ``forced`` one of every trial.

    Parameters
    ----------
    u : numpy.ndarray, shape (..., n_var)
        Uniform draws in [0, 1).
    forced : numpy.ndarray of int, shape (...)
        A dimension index per trial that always mutates.
    rate : float
        Per-dimension probability.

    Returns
    -------
    numpy.ndarray of bool, shape (..., n_var)
    """
    mask = u < rate
    np.put_along_axis(mask, forced[..., None], True, axis=-1)
    return mask


def cauchy_trial(
    best: np.ndarray,
    factors: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Cauchy trials ``X + X*cauchy`` (eq. 20) as ``best * factors``, clipped.

    Parameters
    ----------
    best : numpy.ndarray, shape (..., n_var)
        Best flame (leading axes: runs).
    factors : numpy.ndarray, shape (..., trials, n_var)
        From :func:`cauchy_factors`.
    lb, ub : numpy.ndarray, shape (n_var,)

    Returns
    -------
    numpy.ndarray, shape (..., trials, n_var)
    """
    return clip_to_bounds(np.multiply(best[..., None, :], factors, out=out), lb, ub)


# --------------------------------------------------------------------------- the algorithm


class OLTCState(MothFlameState):
    """MFO state plus the chaotic states and the blocks of chaos and Cauchy draws.

    ``z`` has shape (R, n_var); ``chaos_draws`` (R, E) and ``cauchy`` (R, E,
    trials, n_var) hold the current block.
    """

    def __init__(self, base: State, population: int) -> None:
        super().__init__(base, population)
        self.z = np.empty((base.runs, base.lb.size))
        self.chaos_draws = np.empty((base.runs, 0))
        self.trials_start = 0
        self.cauchy = np.empty((base.runs, 0, 1, base.lb.size))
        self.trial_buffer = np.empty((base.runs, 1, base.lb.size))
        self.trial_view = self.trial_buffer


class OLTCMFO(MFO):
    """OLTC-MFO (paper Algorithm 2).

    Draw order: initial moths ``random((N, n_var))``, opposition
    ``random((N, n_var))``, chaotic state ``random(n_var)``. Then, at the start of
    every block of ``E = min(256, iterations left)`` iterations: chaos triggers
    ``random(E)``, Cauchy ``xi`` ``random((E, trials, n_var))``, mask draws
    ``random((E, trials, n_var))``, forced dimensions ``integers(0, n_var, (E, trials))``;
    and at the start of every spiral block (as in :class:`MFO`, after the former when
    both start at the same iteration) ``random((K, N, n_var))``.
    """

    name = "oltc_mfo"
    label = "OLTC-MFO"
    params_type = OLTCMFOParams

    state_type = OLTCState

    params: OLTCMFOParams

    def _initialize(self, state: State, seeds: np.ndarray | None) -> OLTCState:
        s = self._new_state(state)
        assert isinstance(s, OLTCState)
        moths = self._initial_moths(state, seeds)
        opposite = random_opposition(moths, s.lb, s.ub, s.draw("random", moths.shape[1:]))
        both = np.concatenate([moths, opposite], axis=1)
        costs, violations = s.evaluate_runs(both)
        s.ranking.start(violations[0], self.params.iterations)
        # The survivors stay moths in their original order (the flames are their
        # sorted copy); moths sorted like the flames would have D = |F_i - M_i| = 0
        # in the first spiral and N duplicated flames after it.
        keep = np.sort(s.rank(costs, violations, s.n), axis=1)
        s.moths[:] = s.gather(both, keep)
        s.moth_cost[:] = s.gather(costs, keep)
        s.moth_violation[:] = s.gather(violations, keep)
        s.set_flames(s.moths, s.moth_cost, s.moth_violation)
        s.z[:] = s.draw("random", s.lb.size)
        s.trial_buffer = np.empty((s.runs, self.params.cauchy_trials, s.lb.size))
        s.trial_view = s.trial_buffer.view()
        s.trial_view.flags.writeable = False
        return s

    def _refill_trials(self, s: OLTCState, iteration: int) -> None:
        """Draw chaos-trigger and Cauchy numbers for the next EXTRA_BLOCK iterations."""
        k = min(EXTRA_BLOCK, self.params.iterations - iteration + 1)
        p = self.params
        n_var = s.lb.size
        blocks = [
            (
                g.random(k),
                g.random((k, p.cauchy_trials, n_var)),
                g.random((k, p.cauchy_trials, n_var)),
                g.integers(0, n_var, size=(k, p.cauchy_trials)),
            )
            for g in s.rngs
        ]
        chaos, xi, u, forced = (np.stack(parts) for parts in zip(*blocks, strict=True))
        s.chaos_draws = chaos
        rate = 1.0 / n_var if p.cauchy_rate is None else p.cauchy_rate
        s.cauchy = cauchy_factors(xi, cauchy_mask(u, forced, rate))
        s.trials_start = iteration - 1

    def _advance(self, state: MothFlameState, iteration: int) -> None:
        assert isinstance(state, OLTCState)
        s = state
        k = iteration - 1 - s.trials_start
        if k >= s.chaos_draws.shape[1]:
            self._refill_trials(s, iteration)
            k = 0
        p = self.params
        best_many = s.ranking.better_many
        # Algorithm 1: Logistic-Tent perturbation of the best flame, in the runs
        # whose draw fires.
        fire = np.flatnonzero(s.chaos_draws[:, k] < p.chaos_probability)
        if fire.size:
            z = logistic_tent(s.z[fire], p.chaos_r)
            s.z[fire] = z
            weight = chaos_weight(iteration, p.iterations, p.chaos_weight_min)
            trial = chaotic_trial(s.flames[fire, 0], z, s.lb, s.ub, weight)
            cost, violation = s.evaluate_some(fire, trial)
            # eq. (22): f(X') - f(X_best) < 0, or the ranking's preference
            ok = best_many(cost, violation, s.flame_cost[fire, 0], s.flame_violation[fire, 0])
            if ok.any():
                s.replace_best_flames(fire[ok], trial[ok], cost[ok], violation[ok])
        # Eqs. (20)-(22): Cauchy mutation of the best flame, kept if it improves.
        trials = cauchy_trial(s.flames[:, 0], s.cauchy[:, k], s.lb, s.ub, out=s.trial_buffer)
        costs, violations = s.evaluate_runs(s.trial_view)
        if costs.shape[1] > 1:
            j = s.ranking.order(costs, violations)[:, 0]
            cost_j, violation_j = costs[s.run_index, j], violations[s.run_index, j]
            trial_j = trials[s.run_index, j]
        else:
            cost_j, violation_j, trial_j = costs[:, 0], violations[:, 0], trials[:, 0]
        ok = best_many(cost_j, violation_j, s.flame_cost[:, 0], s.flame_violation[:, 0])
        if ok.any():
            runs = np.flatnonzero(ok)
            s.replace_best_flames(runs, trial_j[runs], cost_j[runs], violation_j[runs])
        # (An accepted trial is the best flame, so the merge below records it as the best.)
        self._spiral_step(s, iteration)
