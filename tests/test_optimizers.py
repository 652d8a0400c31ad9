"""Tests of the optimizers: update equations with injected draws, the classes, the registry."""

from __future__ import annotations

import math
from dataclasses import FrozenInstanceError

import numpy as np
import pytest

from planner_core.errors import OptimizerError
from planner_core.search.optimizers import (
    MFO,
    OLTCMFO,
    OPTIMIZERS,
    TCSAMFO,
    MFOParams,
    OLTCMFOParams,
    Progress,
    TCSAMFOParams,
    get_optimizer,
    make_optimizer,
)
from planner_core.search.optimizers.chaos import logistic_tent, tent, tent_sequence
from planner_core.search.optimizers.mfo import (
    a_schedule,
    cos_2pi,
    flame_numbers,
    matlab_round,
    merge_flames,
    spiral_factor,
    spiral_t,
    spiral_update,
)
from planner_core.search.optimizers.oltc_mfo import (
    cauchy_factors,
    cauchy_mask,
    cauchy_trial,
    chaos_weight,
    chaotic_trial,
    random_opposition,
)
from planner_core.search.optimizers.tcsa_mfo import metropolis_accept, tent_population

E = math.e


def sphere(x: np.ndarray) -> np.ndarray:
    return np.sum((x - 0.3) ** 2, axis=1)


class Recorder:
    """Objective that records every batch it is called with (copies)."""

    def __init__(self, fn=sphere, n_var: int | None = None) -> None:
        self.fn = fn
        self.n_var = n_var
        self.calls: list[np.ndarray] = []

    def __call__(self, x: np.ndarray) -> np.ndarray:
        assert x.ndim == 2, "the objective must always get a 2-D array"
        if self.n_var is not None:
            assert x.shape[1] == self.n_var
        self.calls.append(np.array(x, copy=True))
        return self.fn(x)

    @property
    def rows(self) -> int:
        return sum(c.shape[0] for c in self.calls)


def small(name: str, **kw: object):
    return make_optimizer(
        name, population=kw.pop("population", 6), iterations=kw.pop("iterations", 15), **kw
    )


LB = np.array([-1.0, -2.0, 0.0])
UB = np.array([1.0, 2.0, 5.0])


# --------------------------------------------------------------------------- MFO equations


def test_matlab_round_rounds_halves_away_from_zero() -> None:
    assert matlab_round(np.array([2.5, 3.5, 0.5, 1.49, -2.5])).tolist() == [3, 4, 1, 1, -3]


def test_flame_number_schedule_hand_computed() -> None:
    # N=4, T=2: l=1 -> 4 - 1.5 = 2.5 -> 3 (MATLAB; numpy's half-to-even would give 2); l=2 -> 1.
    assert flame_numbers(4, 2).tolist() == [3, 1]
    # N=8, T=2: 8 - 3.5 = 4.5 -> 5 (numpy would give 4).
    assert flame_numbers(8, 2).tolist() == [5, 1]
    # N=10, T=4: 10 - l*2.25 = 7.75, 5.5, 3.25, 1 -> 8, 6, 3, 1.
    assert flame_numbers(10, 4).tolist() == [8, 6, 3, 1]
    sched = flame_numbers(30, 1000)
    assert sched[0] == 30  # round(29.971)
    assert sched[499] == 16  # round(15.5)
    assert sched[-1] == 1
    assert np.all(np.diff(sched) <= 0)


def test_a_schedule_goes_linearly_from_minus_one_to_minus_two() -> None:
    np.testing.assert_allclose(a_schedule(4), [-1.25, -1.5, -1.75, -2.0])


def test_spiral_factor_with_injected_draws() -> None:
    # a = -1: t = (a - 1)*r + 1 = 1 - 2r.
    r = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    t = spiral_t(-1.0, r)
    np.testing.assert_allclose(t, [1.0, 0.5, 0.0, -0.5, -1.0])
    expected = [E, -math.sqrt(E), 1.0, -math.exp(-0.5), 1.0 / E]
    np.testing.assert_allclose(spiral_factor(t, 1.0), expected, rtol=1e-12, atol=1e-15)
    # b scales the exponent: t = 1, b = 2 -> e^2.
    assert spiral_factor(np.array([1.0]), 2.0)[0] == pytest.approx(E**2)


def test_spiral_update_hand_computed() -> None:
    moths = np.array([[0.0, 0.0], [1.0, 2.0], [4.0, -1.0]])
    flames = np.array([[1.0, 1.0], [2.0, 0.0], [3.0, 3.0]])
    factor = np.array([[1.0, -1.0], [E, 0.5], [2.0, -0.25]])
    out = spiral_update(moths, flames, 2, factor)
    # moth 0: D = |F0 - M0| = (1, 1) -> (1*1 + 1, 1*-1 + 1)
    # moth 1: D = (1, 2) -> (e + 2, 2*0.5 + 0)
    # moth 2 is beyond flame_no = 2: D = |F2 - M2| = (1, 4) measured to its own flame,
    #   centre the last flame F1 = (2, 0) -> (1*2 + 2, 4*-0.25 + 0)
    np.testing.assert_allclose(out, [[2.0, 0.0], [E + 2.0, 1.0], [4.0, -1.0]])
    # With every flame in use, moth 2 spirals around its own flame: (1*2 + 3, -1 + 3).
    np.testing.assert_allclose(spiral_update(moths, flames, 3, factor)[2], [5.0, 2.0])
    # In place on the moths gives the same.
    m = moths.copy()
    spiral_update(m, flames, 2, factor, out=m)
    np.testing.assert_allclose(m, out)


def test_merge_keeps_best_n_of_moths_and_flames_stably() -> None:
    moths = np.array([[0.0], [1.0], [2.0]])
    flames = np.array([[10.0], [11.0], [12.0]])
    new, cost = merge_flames(moths, np.array([5.0, 1.0, 3.0]), flames, np.array([0.5, 3.0, 9.0]))
    # costs 0.5 (flame 10), 1 (moth 1), 3 (moth 2 before flame 11: moths first on ties)
    np.testing.assert_array_equal(new[:, 0], [10.0, 1.0, 2.0])
    np.testing.assert_array_equal(cost, [0.5, 1.0, 3.0])


def test_mfo_class_replays_the_pure_equations() -> None:
    """Three iterations of MFO, recomputed from the documented draw order."""
    n, iters, seed = 4, 3, 123
    rec = Recorder()
    lb, ub = LB[:2], UB[:2]
    res = MFO(MFOParams(population=n, iterations=iters)).minimize(
        rec, lb, ub, np.random.default_rng(seed)
    )
    rng = np.random.default_rng(seed)
    moths = lb + rng.random((n, 2)) * (ub - lb)
    costs = sphere(moths)
    order = np.argsort(costs, kind="stable")
    flames, fcost = moths[order], costs[order]
    draws = rng.random((iters, n, 2))  # one block covers all iterations here
    history = []
    fno, a = flame_numbers(n, iters), a_schedule(iters)
    np.testing.assert_array_equal(rec.calls[0], moths)
    for it in range(1, iters + 1):
        factor = spiral_factor(spiral_t(a[it - 1], draws[it - 1]), 1.0)
        moths = np.clip(spiral_update(moths, flames, int(fno[it - 1]), factor), lb, ub)
        np.testing.assert_allclose(rec.calls[it], moths, rtol=0, atol=1e-15)
        costs = sphere(moths)
        flames, fcost = merge_flames(moths, costs, flames, fcost)
        history.append(fcost[0])
    np.testing.assert_allclose(res.history, history)
    np.testing.assert_allclose(res.x, flames[0])
    assert res.evaluations == n * (iters + 1) == rec.rows


# --------------------------------------------------------------------------- OLTC-MFO equations


def test_random_opposition_hand_computed_and_clipped() -> None:
    lb, ub = np.array([-1.0, 0.0, 10.0]), np.array([1.0, 10.0, 20.0])
    x = np.array([[0.5, 2.0, 10.0]])
    rand = np.array([[0.5, 0.1, 0.1]])
    # lb + ub - rand*x = (0 - 0.25, 10 - 0.2, 30 - 1) -> the last is clipped to 20
    np.testing.assert_allclose(random_opposition(x, lb, ub, rand), [[-0.25, 9.8, 20.0]])


def test_logistic_tent_hand_computed() -> None:
    # x < 0.5: r x (1-x) + (4-r)/2 x ; x >= 0.5: r x (1-x) + (4-r)/2 (1-x); mod 1
    assert logistic_tent(np.array(0.2), 0.5) == pytest.approx(0.5 * 0.2 * 0.8 + 1.75 * 0.2)
    assert logistic_tent(np.array(0.6), 0.5) == pytest.approx(0.5 * 0.6 * 0.4 + 1.75 * 0.4)
    assert logistic_tent(np.array(0.9), 3.0) == pytest.approx(0.27 + 0.05)
    assert logistic_tent(np.array(0.5), 2.0) == 0.0  # 1.0 mod 1
    # r = 4 is the logistic map
    assert logistic_tent(np.array(0.3), 4.0) == pytest.approx(4 * 0.3 * 0.7)


def test_tent_maps() -> None:
    np.testing.assert_allclose(tent(np.array([0.2, 0.7]), 2.0), [0.4, 0.6])
    seq = tent_sequence(np.array([0.2, 0.7]), 3, 2.0)
    np.testing.assert_allclose(seq, [[0.2, 0.7], [0.4, 0.6], [0.8, 0.8]])


def test_chaotic_trial_is_convex_combination() -> None:
    best = np.array([1.0, 1.0])
    z = np.array([0.5, 0.25])
    lb, ub = np.array([-1.0, -1.0]), np.array([1.0, 3.0])
    # chaotic point lb + z (ub - lb) = (0, 0); halfway to it from (1, 1)
    np.testing.assert_allclose(chaotic_trial(best, z, lb, ub, 0.5), [[0.5, 0.5]])
    np.testing.assert_allclose(chaotic_trial(best, z, lb, ub, 1.0), [[0.0, 0.0]])


def test_cauchy_mutation_hand_computed() -> None:
    x = np.array([3.0, -2.0, 5.0])
    xi = np.array([[0.75, 0.25, 0.75]])  # tan(pi/4) = 1, tan(-pi/4) = -1
    mask = np.array([[True, True, False]])
    f = cauchy_factors(xi, mask)
    np.testing.assert_allclose(f, [[2.0, 0.0, 1.0]], atol=1e-15)
    # X + X*cauchy = (3 + 3, -2 - (-2), 5 unchanged)
    lb, ub = np.full(3, -10.0), np.full(3, 10.0)
    np.testing.assert_allclose(cauchy_trial(x, f, lb, ub), [[6.0, 0.0, 5.0]], atol=1e-15)
    # and it is clipped: xi close to 1 gives a huge step
    big = cauchy_factors(np.array([[0.999, 0.5, 0.5]]), mask)
    assert cauchy_trial(x, big, lb, ub)[0, 0] == 10.0


def test_cauchy_factors_are_the_full_formula_bit_for_bit() -> None:
    # only the mutating dimensions' tangents are computed: the same bits as
    # 1 + tan((xi - 1/2) pi) * mask over every dimension
    rng = np.random.default_rng(5)
    xi = rng.random((20, 4, 30))
    mask = rng.random((20, 4, 30)) < 0.1
    full = 1.0 + np.tan((xi - 0.5) * np.pi) * mask
    np.testing.assert_array_equal(cauchy_factors(xi, mask), full)
    assert cauchy_factors(xi, mask).tobytes() == full.tobytes()


def test_cauchy_mask_forces_one_dimension() -> None:
    u = np.array([[0.1, 0.9, 0.5], [0.9, 0.9, 0.9]])
    m = cauchy_mask(u, np.array([1, 2]), 0.3)
    np.testing.assert_array_equal(m, [[True, True, False], [False, False, True]])


def test_oltc_initial_population_is_best_of_random_and_opposite() -> None:
    n, seed = 5, 7
    rec = Recorder()
    opt = OLTCMFO(OLTCMFOParams(population=n, iterations=1, chaos_probability=0.0))
    opt.minimize(rec, LB, UB, np.random.default_rng(seed))
    rng = np.random.default_rng(seed)
    moths = LB + rng.random((n, 3)) * (UB - LB)
    opposite = random_opposition(moths, LB, UB, rng.random((n, 3)))
    np.testing.assert_allclose(rec.calls[0], np.concatenate([moths, opposite]))
    both = rec.calls[0]
    best = both[np.argmin(sphere(both))]
    # Next call: the Cauchy trial of the best of the 2N.
    rng.random(3)  # chaotic state
    rng.random(1)  # chaos trigger
    xi, u, forced = rng.random((1, 1, 3)), rng.random((1, 1, 3)), rng.integers(0, 3, (1, 1))
    factors = cauchy_factors(xi, cauchy_mask(u, forced, 1 / 3))[0]
    np.testing.assert_allclose(rec.calls[1], cauchy_trial(best, factors, LB, UB))
    assert np.any(rec.calls[1][0] != best)
    # Then the N moths.
    assert rec.calls[2].shape == (n, 3)
    assert [c.shape[0] for c in rec.calls] == [2 * n, 1, n]


def test_oltc_chaos_state_carries_across_iterations() -> None:
    n, seed, iters = 4, 11, 2
    rec = Recorder()
    best_after: list[np.ndarray] = []
    opt = OLTCMFO(OLTCMFOParams(population=n, iterations=iters, chaos_probability=1.0))
    opt.minimize(
        rec, LB, UB, np.random.default_rng(seed), callback=lambda p: best_after.append(p.best_x)
    )
    rng = np.random.default_rng(seed)
    rng.random((n, 3))
    rng.random((n, 3))
    z0 = rng.random(3)  # third draw: the chaotic state
    z1 = logistic_tent(z0, opt.params.chaos_r)
    z2 = logistic_tent(z1, opt.params.chaos_r)
    # call order: [2N], chaos, Cauchy, [N], chaos, Cauchy, [N]
    assert [c.shape[0] for c in rec.calls] == [2 * n, 1, 1, n, 1, 1, n]
    # iteration 1: weight (T - 1 + 1)/T = 1, the trial is the chaotic point itself
    np.testing.assert_allclose(rec.calls[1][0], LB + z1 * (UB - LB))
    # iteration 2: weight 1/2 around the best flame after iteration 1
    w = 0.5
    expected = (1 - w) * best_after[0] + w * (LB + z2 * (UB - LB))
    np.testing.assert_allclose(rec.calls[4][0], expected, rtol=1e-12)


def test_chaos_weight_hand_computed() -> None:
    # linear (the default): (T - l + 1)/T
    assert chaos_weight(1, 1000) == 1.0 and chaos_weight(1000, 1000) == 1 / 1000
    assert chaos_weight(501, 1000) == 0.5
    # geometric: w**((l - 1)/T): 1e-4**0 = 1, 1e-4**0.5 = 1e-2, 1e-4**0.999 at the end
    assert chaos_weight(1, 1000, 1e-4) == 1.0
    assert chaos_weight(501, 1000, 1e-4) == pytest.approx(1e-2, rel=1e-12)
    assert chaos_weight(1000, 1000, 1e-4) == pytest.approx(10 ** (-4 * 0.999), rel=1e-12)
    assert chaos_weight(7, 10, 1.0) == 1.0


@pytest.mark.parametrize("weight_min", [None, 1e-3])
def test_oltc_class_replays_the_pure_equations(weight_min: float | None) -> None:
    """OLTC-MFO recomputed from the documented draw order, with eq. (22) acceptance."""
    n, iters, seed, trials = 5, 12, 1, 2
    params = OLTCMFOParams(
        population=n, iterations=iters, cauchy_trials=trials, chaos_weight_min=weight_min
    )
    rec = Recorder()
    res = OLTCMFO(params).minimize(rec, LB, UB, np.random.default_rng(seed))
    rng = np.random.default_rng(seed)
    moths = LB + rng.random((n, 3)) * (UB - LB)
    both = np.concatenate([moths, random_opposition(moths, LB, UB, rng.random((n, 3)))])
    costs = sphere(both)
    keep = np.argsort(costs, kind="stable")[:n]
    flames, fcost = both[keep], costs[keep]
    moths = both[np.sort(keep)]  # survivors in their original order
    z = rng.random(3)
    chaos_u = rng.random(iters)
    xi = rng.random((iters, trials, 3))
    u = rng.random((iters, trials, 3))
    forced = rng.integers(0, 3, size=(iters, trials))
    r = rng.random((iters, n, 3))
    factors = cauchy_factors(xi, cauchy_mask(u, forced, 1 / 3))
    fno, a = flame_numbers(n, iters), a_schedule(iters)
    calls = iter(rec.calls[1:])
    history, accepted = [], []
    for it in range(1, iters + 1):
        if chaos_u[it - 1] < 0.2:
            z = logistic_tent(z, params.chaos_r)
            # linear from 1 to 1/T, or geometric from 1 to about weight_min
            linear = (iters - it + 1) / iters
            w = linear if weight_min is None else weight_min ** ((it - 1) / iters)
            trial = chaotic_trial(flames[0], z, LB, UB, w)
            np.testing.assert_allclose(next(calls), trial)
            c = sphere(trial)[0]
            if c - fcost[0] < 0:
                flames[0], fcost[0] = trial[0], c
        trial = cauchy_trial(flames[0], factors[it - 1], LB, UB)
        np.testing.assert_allclose(next(calls), trial)
        c = sphere(trial)
        j = int(np.argmin(c))
        accepted.append(bool(c[j] - fcost[0] < 0))
        if accepted[-1]:
            flames[0], fcost[0] = trial[j], c[j]
        factor = spiral_factor(spiral_t(a[it - 1], r[it - 1]), 1.0)
        moths = np.clip(spiral_update(moths, flames, int(fno[it - 1]), factor), LB, UB)
        np.testing.assert_allclose(next(calls), moths, atol=1e-15)
        flames, fcost = merge_flames(moths, sphere(moths), flames, fcost)
        history.append(fcost[0])
    assert next(calls, None) is None
    # the seed exercises the chaos step and both outcomes of the Cauchy test
    assert np.count_nonzero(chaos_u < 0.2) >= 2
    assert any(accepted) and not all(accepted)
    np.testing.assert_allclose(res.history, history)
    np.testing.assert_allclose(res.x, flames[0])
    assert res.evaluations == rec.rows


# --------------------------------------------------------------------------- TCSA-MFO equations


def test_tent_population_and_metropolis() -> None:
    pop = tent_population(
        np.array([0.2, 0.7]), 3, np.array([0.0, -1.0]), np.array([10.0, 1.0]), 2.0
    )
    np.testing.assert_allclose(pop, [[2.0, 0.4], [4.0, 0.2], [8.0, 0.6]])
    assert metropolis_accept(-1.0, 1.0, 0.99)
    assert metropolis_accept(1.0, 1.0, 0.3)  # exp(-1) = 0.368
    assert not metropolis_accept(1.0, 1.0, 0.4)
    assert not metropolis_accept(math.nan, 1.0, 0.0)


def test_tcsa_initial_population_is_a_tent_orbit() -> None:
    n, seed = 5, 3
    rec = Recorder()
    TCSAMFO(TCSAMFOParams(population=n, iterations=1)).minimize(
        rec, LB, UB, np.random.default_rng(seed)
    )
    z0 = np.random.default_rng(seed).random(3)
    np.testing.assert_allclose(rec.calls[0], tent_population(z0, n, LB, UB, 1.99))
    assert [c.shape[0] for c in rec.calls] == [n, 1, n]


def test_tcsa_class_replays_the_pure_equations() -> None:
    """TCSA-MFO recomputed from the documented draw order, Metropolis included."""
    n, iters, seed = 4, 8, 17
    params = TCSAMFOParams(population=n, iterations=iters, cooling_rate=0.5)
    rec = Recorder()
    res = TCSAMFO(params).minimize(rec, LB, UB, np.random.default_rng(seed))
    rng = np.random.default_rng(seed)
    moths = tent_population(rng.random(3), n, LB, UB, params.tent_mu)
    mcost = sphere(moths)
    temp0 = float(np.std(mcost))
    keep = np.argsort(mcost, kind="stable")
    flames, fcost = moths[keep], mcost[keep]
    r = rng.random((iters, n, 3))
    g = rng.standard_normal((iters, 3))
    u = rng.random(iters)
    fno, a = flame_numbers(n, iters), a_schedule(iters)
    best = float(fcost[0])
    calls = iter(rec.calls[1:])
    history, worse_accepted = [], 0
    for it in range(1, iters + 1):
        sigma = 0.1 * (iters - it + 1) / iters
        trial = np.clip(flames[0] + sigma * (UB - LB) * g[it - 1], LB, UB)[None]
        np.testing.assert_allclose(next(calls), trial)
        c = float(sphere(trial)[0])
        best = min(best, c)
        delta = c - float(fcost[0])
        if metropolis_accept(delta, temp0 * 0.5 ** (it - 1), float(u[it - 1])):
            worse_accepted += delta > 0
            flames[0], fcost[0] = trial[0], c
        factor = spiral_factor(spiral_t(a[it - 1], r[it - 1]), 1.0)
        moths = np.clip(spiral_update(moths, flames, int(fno[it - 1]), factor), LB, UB)
        np.testing.assert_allclose(next(calls), moths, atol=1e-15)
        mcost = sphere(moths)
        best = min(best, float(mcost.min()))
        flames, fcost = merge_flames(moths, mcost, flames, fcost)
        history.append(best)
    assert next(calls, None) is None
    assert worse_accepted > 0  # the seed exercises the Metropolis branch
    np.testing.assert_allclose(res.history, history)
    assert res.cost == pytest.approx(history[-1])


def test_tcsa_reports_best_ever_even_after_accepting_worse() -> None:
    # A huge temperature accepts nearly every perturbation, worse or not.
    res = small("tcsa_mfo", initial_temperature=1e9, iterations=30).minimize(
        sphere, LB, UB, np.random.default_rng(5)
    )
    assert np.all(np.diff(res.history) <= 0)
    assert res.cost == pytest.approx(sphere(res.x[None])[0])


# --------------------------------------------------------------------------- common behaviour


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_determinism_same_seed_same_result_different_seed_differs(name: str) -> None:
    opt = small(name)
    a = opt.minimize(sphere, LB, UB, np.random.default_rng(42))
    b = opt.minimize(sphere, LB, UB, np.random.default_rng(42))
    c = opt.minimize(sphere, LB, UB, np.random.default_rng(43))
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    assert a.cost == b.cost and a.evaluations == b.evaluations
    assert not np.array_equal(a.x, c.x)
    assert a.cost != c.cost


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_result_is_consistent_and_evaluations_counted(name: str) -> None:
    rec = Recorder(n_var=3)
    res = small(name).minimize(rec, LB, UB, np.random.default_rng(0))
    assert res.algorithm == name
    assert res.iterations == 15 and res.history.shape == (15,) and not res.stopped
    assert np.all(np.diff(res.history) <= 0)
    assert res.history[-1] == res.cost
    assert res.cost == pytest.approx(sphere(res.x[None])[0])
    assert np.all((res.x >= LB) & (res.x <= UB))
    assert res.evaluations == rec.rows
    # every evaluated row is inside the bounds
    rows = np.concatenate(rec.calls)
    assert np.all((rows >= LB) & (rows <= UB))


def test_evaluation_counts_per_algorithm() -> None:
    n, t = 6, 15
    rng = np.random.default_rng
    assert small("mfo").minimize(sphere, LB, UB, rng(0)).evaluations == n * (t + 1)
    assert small("tcsa_mfo").minimize(sphere, LB, UB, rng(0)).evaluations == n + t * (n + 1)
    no_chaos = small("oltc_mfo", chaos_probability=0.0, cauchy_trials=2)
    assert no_chaos.minimize(sphere, LB, UB, rng(0)).evaluations == 2 * n + t * (n + 2)
    always = small("oltc_mfo", chaos_probability=1.0)
    assert always.minimize(sphere, LB, UB, rng(0)).evaluations == 2 * n + t * (n + 2)


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_callback_progress_and_stop(name: str) -> None:
    seen: list[Progress] = []

    def cb(p: Progress) -> bool:
        seen.append(p)
        return p.iteration == 5

    res = small(name).minimize(sphere, LB, UB, np.random.default_rng(1), callback=cb)
    assert res.stopped and res.iterations == 5 and res.history.shape == (5,)
    assert [p.iteration for p in seen] == [1, 2, 3, 4, 5]
    assert [p.best_cost for p in seen] == res.history.tolist()
    assert seen[-1].evaluations == res.evaluations
    assert all(np.diff([p.evaluations for p in seen]) > 0)
    np.testing.assert_array_equal(seen[-1].best_x, res.x)
    with pytest.raises(FrozenInstanceError):
        seen[0].iteration = 3  # type: ignore[misc]


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_warm_start_seeds_replace_first_moths(name: str) -> None:
    rec = Recorder()
    optimum = np.full(3, 0.3)
    outside = np.array([9.0, -9.0, 2.0])  # clipped to (1, -2, 2)
    res = small(name).minimize(
        rec, LB, UB, np.random.default_rng(0), initial=np.stack([optimum, outside])
    )
    np.testing.assert_allclose(rec.calls[0][0], optimum)
    np.testing.assert_allclose(rec.calls[0][1], [1.0, -2.0, 2.0])
    assert res.cost == 0.0  # the seeded optimum is never lost
    # The other initial moths are the same random ones as without seeds.
    rec2 = Recorder()
    small(name).minimize(rec2, LB, UB, np.random.default_rng(0))
    np.testing.assert_array_equal(rec.calls[0][2:6], rec2.calls[0][2:6])


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_nan_costs_rank_worst(name: str) -> None:
    def half_nan(x: np.ndarray) -> np.ndarray:
        return np.where(x[:, 0] > 0.0, np.nan, sphere(x))

    res = small(name).minimize(half_nan, LB, UB, np.random.default_rng(0))
    assert math.isfinite(res.cost) and res.x[0] <= 0.0
    assert res.cost == pytest.approx(sphere(res.x[None])[0])
    res = small(name).minimize(
        lambda x: np.full(x.shape[0], np.nan), LB, UB, np.random.default_rng(0)
    )
    assert res.cost == math.inf and np.all((res.x >= LB) & (res.x <= UB))


def test_mfo_finds_the_sphere_minimum() -> None:
    lb, ub = -np.ones(5) * 10, np.ones(5) * 10
    res = make_optimizer("mfo", population=20, iterations=300).minimize(
        sphere, lb, ub, np.random.default_rng(0)
    )
    assert res.cost < 1e-6
    np.testing.assert_allclose(res.x, 0.3, atol=1e-3)


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("lower", "upper"),
    [
        ([0.0, 0.0], [1.0]),
        ([0.0, 1.0], [1.0, 1.0]),
        ([0.0, np.inf], [1.0, np.inf]),
        ([[0.0, 0.0]], [[1.0, 1.0]]),
        ([], []),
        (["a"], ["b"]),
    ],
)
def test_bad_bounds_name_bounds(lower: object, upper: object) -> None:
    with pytest.raises(OptimizerError) as err:
        small("mfo").minimize(sphere, lower, upper, np.random.default_rng(0))
    assert err.value.field == "bounds"


def test_bad_arguments_name_their_field() -> None:
    opt = small("mfo")
    with pytest.raises(OptimizerError, match="Generator") as err:
        opt.minimize(sphere, LB, UB, 42)  # type: ignore[arg-type]
    assert err.value.field == "rng"
    with pytest.raises(OptimizerError) as err:
        opt.minimize(sphere, LB, UB, np.random.default_rng(0), initial=np.zeros((7, 3)))
    assert err.value.field == "initial"
    with pytest.raises(OptimizerError) as err:
        opt.minimize(sphere, LB, UB, np.random.default_rng(0), initial=np.zeros((2, 4)))
    assert err.value.field == "initial"
    with pytest.raises(OptimizerError) as err:
        opt.minimize(lambda x: np.zeros((x.shape[0], 1)), LB, UB, np.random.default_rng(0))
    assert err.value.field == "objective"


@pytest.mark.parametrize(
    ("cls", "kwargs", "field"),
    [
        (MFOParams, {"population": 1}, "population"),
        (MFOParams, {"population": True}, "population"),
        (MFOParams, {"population": 3.0}, "population"),
        (MFOParams, {"iterations": 0}, "iterations"),
        (MFOParams, {"b": 0.0}, "b"),
        (MFOParams, {"b": math.nan}, "b"),
        (OLTCMFOParams, {"chaos_probability": 1.5}, "chaos_probability"),
        (OLTCMFOParams, {"chaos_r": 0.0}, "chaos_r"),
        (OLTCMFOParams, {"chaos_r": 4.5}, "chaos_r"),
        (OLTCMFOParams, {"cauchy_rate": 0.0}, "cauchy_rate"),
        (OLTCMFOParams, {"cauchy_trials": 0}, "cauchy_trials"),
        (OLTCMFOParams, {"chaos_weight_min": 0.0}, "chaos_weight_min"),
        (OLTCMFOParams, {"chaos_weight_min": 1.5}, "chaos_weight_min"),
        (OLTCMFOParams, {"chaos_weight_min": math.nan}, "chaos_weight_min"),
        (OLTCMFOParams, {"population": 0}, "population"),
        (TCSAMFOParams, {"cooling_rate": 1.0}, "cooling_rate"),
        (TCSAMFOParams, {"initial_temperature": -1.0}, "initial_temperature"),
        (TCSAMFOParams, {"perturbation_scale": 0}, "perturbation_scale"),
        (TCSAMFOParams, {"tent_mu": 2.5}, "tent_mu"),
    ],
)
def test_params_validation_names_the_field(cls: type, kwargs: dict, field: str) -> None:
    with pytest.raises(OptimizerError) as err:
        cls(**kwargs)
    assert err.value.field == field
    assert field in str(err.value)


def test_params_defaults_are_the_papers() -> None:
    p = OLTCMFOParams()
    assert (p.population, p.iterations, p.b, p.chaos_probability) == (30, 1000, 1.0, 0.2)
    assert p.chaos_weight_min is None  # the linear chaotic weight
    with pytest.raises(FrozenInstanceError):
        p.population = 5  # type: ignore[misc]


# --------------------------------------------------------------------------- registry


def test_registry() -> None:
    assert set(OPTIMIZERS) == {"mfo", "oltc_mfo", "tcsa_mfo"}
    assert get_optimizer("oltc_mfo") is OLTCMFO
    for name, cls in OPTIMIZERS.items():
        assert cls.name == name
        assert isinstance(cls(), cls)
    with pytest.raises(OptimizerError) as err:
        get_optimizer("x")
    assert err.value.field == "planner.algorithm"
    assert err.value.reason == "unknown algorithm 'x'; choose one of mfo, oltc_mfo, tcsa_mfo"


def test_make_optimizer_builds_params_and_rejects_unknown_keywords() -> None:
    opt = make_optimizer("oltc_mfo", chaos_r=3.9, population=12)
    assert isinstance(opt, OLTCMFO)
    assert opt.params == OLTCMFOParams(population=12, chaos_r=3.9)
    with pytest.raises(OptimizerError, match="cooling_rate") as err:
        make_optimizer("mfo", cooling_rate=0.5, population=10)
    assert err.value.field == "cooling_rate"
    with pytest.raises(OptimizerError) as err:
        make_optimizer("tcsa_mfo", cooling_rate=2.0)
    assert err.value.field == "cooling_rate"
    with pytest.raises(OptimizerError) as err:
        MFO(OLTCMFOParams())  # a subclass of MFOParams whose extra fields MFO would ignore
    assert err.value.field == "params"


def test_wrong_params_type_is_rejected() -> None:
    with pytest.raises(OptimizerError) as err:
        OLTCMFO(MFOParams())
    assert err.value.field == "params"


def test_cos_2pi_matches_numpy() -> None:
    t = np.random.default_rng(0).uniform(-3.0, 3.0, 1000)
    t = np.concatenate([t, [0.0, 0.25, 0.5, -0.5, 1.0, -2.0, 0.75]])
    np.testing.assert_allclose(cos_2pi(t), np.cos(2 * np.pi * t), rtol=0, atol=4e-15)
    assert cos_2pi(np.array([0.5]))[0] == -1.0


# --------------------------------------------------------------------------- batches of runs


def _same(a, b) -> None:
    """Two results are bit for bit equal."""
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    np.testing.assert_array_equal(a.violation_history, b.violation_history)
    assert (a.cost, a.violation, a.evaluations, a.iterations) == (
        b.cost,
        b.violation,
        b.evaluations,
        b.iterations,
    )


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
@pytest.mark.parametrize("function", ["rastrigin", "shifted_penalized_2"])
def test_batch_runs_are_bit_for_bit_the_single_runs(name: str, function: str) -> None:
    """Three runs advanced as one array give exactly what each gives alone.

    300 iterations of N = 30, D = 30: 34 spiral blocks and two blocks of chaos and
    Cauchy draws (256 + 44), as in the Table 6 runs.
    """
    from planner_core.evaluation.functions import get_function

    fn = get_function(function, 30)
    opt = make_optimizer(name, population=30, iterations=300)
    seeds = [np.random.SeedSequence(9, spawn_key=(r,)) for r in range(3)]
    batch = opt.minimize_batch(fn, fn.lower, fn.upper, [np.random.default_rng(s) for s in seeds])
    assert len(batch) == 3
    for seed, got in zip(seeds, batch, strict=True):
        _same(got, opt.minimize(fn, fn.lower, fn.upper, np.random.default_rng(seed)))
    assert len({r.cost for r in batch}) == 3  # independent runs, not copies


def constrained(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sphere around 0.3 with the violation of x0 <= 0.1 and x1 >= -1.5."""
    return sphere(x), np.maximum(0.0, x[:, 0] - 0.1) + np.maximum(0.0, -1.5 - x[:, 1])


@pytest.mark.parametrize(
    ("name", "extra"),
    [("mfo", {}), ("tcsa_mfo", {}), ("oltc_mfo", {"cauchy_trials": 3, "chaos_probability": 0.5})],
)
def test_batch_under_the_feasibility_rules_with_seeds(name: str, extra: dict) -> None:
    """Deb's rules, warm-start seeds and several Cauchy trials: still run by run exact."""
    from planner_core.search.optimizers import FeasibilityRanking

    opt = make_optimizer(name, ranking=FeasibilityRanking(), population=8, iterations=40, **extra)
    seeds = np.array([[0.5, 0.0, 1.0]])
    batch = opt.minimize_batch(
        constrained, LB, UB, [np.random.default_rng(s) for s in (3, 4, 5, 6)], initial=seeds
    )
    for s, got in zip((3, 4, 5, 6), batch, strict=True):
        alone = opt.minimize(constrained, LB, UB, np.random.default_rng(s), initial=seeds)
        _same(got, alone)
        assert got.violation == 0.0


def test_batch_rejects_shared_generators_and_per_run_levels() -> None:
    from planner_core.search.optimizers import EpsilonLevel, FeasibilityRanking

    g = np.random.default_rng(0)
    with pytest.raises(OptimizerError) as err:
        small("mfo").minimize_batch(sphere, LB, UB, [g, g])
    assert err.value.field == "rngs"
    with pytest.raises(OptimizerError) as err:
        small("mfo").minimize_batch(sphere, LB, UB, [])
    assert err.value.field == "rngs"
    eps = make_optimizer(
        "mfo", ranking=FeasibilityRanking(EpsilonLevel()), population=4, iterations=3
    )
    with pytest.raises(OptimizerError) as err:
        eps.minimize_batch(constrained, LB, UB, [np.random.default_rng(i) for i in range(2)])
    assert err.value.field == "ranking"
    # one run with an epsilon level is a single run
    (one,) = eps.minimize_batch(constrained, LB, UB, [np.random.default_rng(1)])
    _same(one, eps.minimize(constrained, LB, UB, np.random.default_rng(1)))
