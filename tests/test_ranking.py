"""Rankings (cost, Deb's rules, epsilon level) by hand, and the optimizers under them."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from planner_core.errors import OptimizerError
from planner_core.search.optimizers import (
    OPTIMIZERS,
    CostRanking,
    EpsilonLevel,
    FeasibilityRanking,
    Progress,
    make_optimizer,
)
from planner_core.search.optimizers.ranking import COST_UNITS, VIOLATION_UNITS
from planner_core.search.optimizers.tcsa_mfo import spread

NAN = math.nan
INF = math.inf
LB = np.array([-1.0, -2.0, 0.0])
UB = np.array([1.0, 2.0, 3.0])


def sphere(x: np.ndarray) -> np.ndarray:
    return np.sum((x - 0.3) ** 2, axis=1)


def constrained_sphere(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sphere around 0.3 subject to ``x0 >= 0.8``: the constrained optimum is (0.8, 0.3, 0.3)."""
    return sphere(x), np.maximum(0.8 - x[:, 0], 0.0)


# --------------------------------------------------------------------------- Deb's rules by hand


def test_feasible_beats_infeasible_whatever_the_costs() -> None:
    deb = FeasibilityRanking()
    assert deb.better(10.0, 0.0, 1.0, 0.5)
    assert not deb.better(1.0, 0.5, 10.0, 0.0)


def test_of_two_infeasible_the_smaller_violation_wins() -> None:
    deb = FeasibilityRanking()
    assert deb.better(100.0, 0.2, 1.0, 0.3)
    assert not deb.better(1.0, 0.3, 100.0, 0.2)
    # equal violations: the cost decides
    assert deb.better(1.0, 0.3, 2.0, 0.3)
    assert not deb.better(2.0, 0.3, 2.0, 0.3)  # strict


def test_of_two_feasible_the_lower_cost_wins() -> None:
    deb = FeasibilityRanking()
    assert deb.better(5.0, 0.0, 6.0, 0.0)
    assert not deb.better(6.0, 0.0, 5.0, 0.0)
    assert not deb.better(5.0, 0.0, 5.0, 0.0)


def test_nan_is_never_better_and_anything_beats_it() -> None:
    deb = FeasibilityRanking()
    for a in ((NAN, 0.0), (1.0, NAN), (NAN, NAN)):
        assert not deb.better(*a, 5.0, 0.0)
        assert not deb.better(*a, 5.0, 9.0)
        assert deb.better(5.0, 9.0, *a)
    assert not deb.better(NAN, 0.0, NAN, 0.0)
    # the cost ranking never accepts a NaN either (eq. 22's test is False)
    cost = CostRanking()
    assert not cost.better(NAN, 0.0, 1.0, 0.0)
    assert not cost.better(1.0, 0.0, NAN, 0.0)


def test_feasibility_order_by_hand() -> None:
    cost = np.array([3.0, 1.0, 2.0, 0.5, 4.0, NAN, 1.0, 0.1])
    viol = np.array([0.0, 0.0, 0.4, 0.9, 0.4, 0.0, NAN, 0.4])
    order = FeasibilityRanking().order(cost, viol)
    # feasible by cost (1: 1.0, 0: 3.0), then infeasible by violation and cost
    # (7: 0.4/0.1, 2: 0.4/2.0, 4: 0.4/4.0, 3: 0.9), NaNs last in their order
    assert order.tolist() == [1, 0, 7, 2, 4, 3, 5, 6]
    # the cost ranking ignores violations: stable by cost, NaN last
    assert CostRanking().order(cost, viol).tolist() == [7, 3, 1, 6, 2, 0, 4, 5]


def test_order_is_stable_on_ties() -> None:
    cost = np.array([1.0, 1.0, 1.0, 1.0])
    viol = np.array([0.5, 0.0, 0.5, 0.0])
    assert FeasibilityRanking().order(cost, viol).tolist() == [1, 3, 0, 2]


def test_metropolis_differences_by_hand() -> None:
    deb = FeasibilityRanking()
    assert deb.difference(7.0, 0.0, 5.0, 0.0) == (2.0, COST_UNITS)  # both feasible
    assert deb.difference(7.0, 0.3, 5.0, 0.3) == (2.0, COST_UNITS)  # equally infeasible
    assert deb.difference(9.0, 0.0, 1.0, 0.2) == (-INF, VIOLATION_UNITS)  # becomes feasible
    assert deb.difference(1.0, 0.2, 9.0, 0.0) == (INF, VIOLATION_UNITS)  # loses feasibility
    delta, units = deb.difference(1.0, 0.5, 9.0, 0.25)
    assert delta == pytest.approx(0.25) and units == VIOLATION_UNITS
    assert math.isnan(deb.difference(NAN, 0.0, 1.0, 0.0)[0])
    assert deb.difference(1.0, 3.0, 1.0, NAN) == (-INF, VIOLATION_UNITS)
    assert CostRanking().difference(7.0, 0.9, 5.0, 0.0) == (2.0, COST_UNITS)


def test_epsilon_level_schedule_by_hand() -> None:
    eps = EpsilonLevel(quantile=0.5, fraction=0.5, exponent=2.0)
    # epsilon_0: the median of the finite initial violations
    assert eps.initial(np.array([0.0, 1.0, 3.0, NAN, 5.0])) == 2.0
    # T = 100: epsilon(l) = 2 * (1 - l/50)**2 until l = 50, then 0
    assert eps.level(2.0, 10, 100) == pytest.approx(2.0 * 0.8**2)
    assert eps.level(2.0, 25, 100) == pytest.approx(0.5)
    assert eps.level(2.0, 50, 100) == 0.0
    assert eps.level(2.0, 90, 100) == 0.0


def test_epsilon_ranking_treats_small_violations_as_feasible() -> None:
    deb = FeasibilityRanking(EpsilonLevel(quantile=1.0, fraction=0.5, exponent=1.0))
    deb.start(np.array([0.0, 0.4]), iterations=10)  # epsilon_0 = 0.4
    deb.at_iteration(1)  # 0.4 * (1 - 1/5) = 0.32
    assert deb.level == pytest.approx(0.32)
    assert deb.better(1.0, 0.3, 2.0, 0.0)  # 0.3 <= level: the cost decides
    assert not deb.better(1.0, 0.35, 2.0, 0.0)
    deb.at_iteration(5)  # level 0: the plain rules
    assert deb.level == 0.0
    assert not deb.better(1.0, 0.3, 2.0, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"quantile": 1.5}, "epsilon.quantile"),
        ({"fraction": 0.0}, "epsilon.fraction"),
        ({"exponent": -1.0}, "epsilon.exponent"),
        ({"exponent": "2"}, "epsilon.exponent"),
        ({"quantile": NAN}, "epsilon.quantile"),
    ],
)
def test_epsilon_level_validation_names_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(OptimizerError) as exc:
        EpsilonLevel(**kwargs)
    assert exc.value.field == field


def test_spread_is_the_std_of_finite_values_or_one() -> None:
    assert spread(np.array([1.0, 3.0, NAN, INF])) == 1.0
    assert spread(np.array([0.0, 4.0])) == 2.0
    assert spread(np.array([2.0, 2.0])) == 1.0
    assert spread(np.array([NAN])) == 1.0


# --------------------------------------------------------------------------- optimizers


def small(name: str, ranking: object = None, **extra: object):
    return make_optimizer(name, ranking=ranking, population=6, iterations=40, **extra)


RANKINGS = {
    "cost": lambda: CostRanking(),
    "feasibility": lambda: FeasibilityRanking(),
    "epsilon": lambda: FeasibilityRanking(EpsilonLevel()),
}


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
@pytest.mark.parametrize("ranking", sorted(RANKINGS))
def test_each_optimizer_under_each_ranking_is_deterministic_by_seed(
    name: str, ranking: str
) -> None:
    def run(seed: int):
        return small(name, RANKINGS[ranking]()).minimize(
            constrained_sphere, LB, UB, np.random.default_rng(seed)
        )

    a, b, c = run(7), run(7), run(8)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    np.testing.assert_array_equal(a.violation_history, b.violation_history)
    assert a.cost == b.cost and a.violation == b.violation and a.evaluations == b.evaluations
    assert not np.array_equal(a.x, c.x)


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_cost_ranking_is_the_default_bit_for_bit(name: str) -> None:
    plain = small(name).minimize(sphere, LB, UB, np.random.default_rng(3))
    explicit = small(name, CostRanking()).minimize(sphere, LB, UB, np.random.default_rng(3))
    # violations returned by the objective do not change the cost ranking's run
    ignored = small(name, CostRanking()).minimize(
        constrained_sphere, LB, UB, np.random.default_rng(3)
    )
    for r in (explicit, ignored):
        np.testing.assert_array_equal(plain.x, r.x)
        np.testing.assert_array_equal(plain.history, r.history)
        assert plain.evaluations == r.evaluations
    assert plain.violation == 0.0 and np.all(plain.violation_history == 0.0)


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_feasibility_rules_find_the_constrained_optimum(name: str) -> None:
    opt = make_optimizer(name, ranking=FeasibilityRanking(), population=20, iterations=300)
    res = opt.minimize(constrained_sphere, LB, UB, np.random.default_rng(0))
    assert res.violation == 0.0 and res.x[0] >= 0.8
    assert res.cost == pytest.approx(sphere(np.array([[0.8, 0.3, 0.3]]))[0], abs=1e-3)
    # by cost alone the same optimizer goes to the infeasible unconstrained optimum
    free = make_optimizer(name, population=20, iterations=300)
    res = free.minimize(constrained_sphere, LB, UB, np.random.default_rng(0))
    assert res.x[0] < 0.8 and res.violation == pytest.approx(0.8 - res.x[0])


def deb_not_worse(before: tuple[float, float], after: tuple[float, float]) -> bool:
    return not FeasibilityRanking().better(*before, *after)


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_best_so_far_never_gets_worse_under_the_feasibility_rules(name: str) -> None:
    # Greedy chaos/Cauchy acceptance (OLTC), Metropolis with a huge temperature
    # (TCSA accepts worse flames, but never reports them), flame merges.
    extra = {"initial_temperature": 1e9} if name == "tcsa_mfo" else {}
    if name == "oltc_mfo":
        extra = {"chaos_probability": 1.0, "cauchy_trials": 3}
    seen: list[Progress] = []
    opt = small(name, FeasibilityRanking(), **extra)
    res = opt.minimize(constrained_sphere, LB, UB, np.random.default_rng(2), callback=seen.append)
    pairs = [(p.best_cost, p.best_violation) for p in seen]
    assert all(deb_not_worse(a, b) for a, b in itertools.pairwise(pairs))
    assert np.all(np.diff(res.violation_history) <= 0)
    # the result is what the objective says of it
    cost, viol = constrained_sphere(res.x[None])
    assert res.cost == cost[0] and res.violation == viol[0]


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_nan_solutions_rank_worst_under_the_feasibility_rules(name: str) -> None:
    def half_nan(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cost, viol = constrained_sphere(x)
        return cost, np.where(x[:, 1] > 0.0, np.nan, viol)

    res = small(name, FeasibilityRanking()).minimize(half_nan, LB, UB, np.random.default_rng(0))
    assert res.x[1] <= 0.0 and math.isfinite(res.violation)


def test_tcsa_metropolis_under_the_rules_never_trades_feasibility_for_cost() -> None:
    # objective: feasible only for x0 >= 0.8; the annealing trial of a feasible
    # best flame that leaves the region has delta +inf: never accepted, so
    # the best flame after the step stays feasible whatever the temperature.
    opt = make_optimizer(
        "tcsa_mfo",
        ranking=FeasibilityRanking(),
        population=6,
        iterations=60,
        initial_temperature=1e12,
        perturbation_scale=0.5,
    )
    seen: list[Progress] = []
    opt.minimize(constrained_sphere, LB, UB, np.random.default_rng(4), callback=seen.append)
    first = next(i for i, p in enumerate(seen) if p.best_violation == 0.0)
    assert all(p.best_violation == 0.0 for p in seen[first:])


def test_evaluator_checks_constrained_answers() -> None:
    opt = small("mfo")
    rng = np.random.default_rng(0)
    with pytest.raises(OptimizerError) as exc:
        opt.minimize(lambda x: (sphere(x), sphere(x), sphere(x)), LB, UB, rng)
    assert exc.value.field == "objective"
    with pytest.raises(OptimizerError) as exc:
        opt.minimize(lambda x: (sphere(x), np.zeros(1)), LB, UB, rng)
    assert exc.value.field == "objective" and "violations" in exc.value.reason
    with pytest.raises(OptimizerError) as exc:
        make_optimizer("mfo", ranking="deb")  # type: ignore[arg-type]
    assert exc.value.field == "ranking"


def pinhole(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cost sum(x), feasible only within 0.01 of (0.5, 1.0, 2.0): a tiny feasible island.

    The cheaper routes all around it are slightly infeasible, so under an epsilon level
    the swarm leaves the island and does not come back.
    """
    centre = np.array([0.5, 1.0, 2.0])
    miss = np.abs(x - centre).max(axis=1)
    return x.sum(axis=1), np.maximum(miss - 0.01, 0.0)


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_an_epsilon_run_returns_the_best_route_by_the_plain_rules(name: str) -> None:
    # a feasible seed (the warm start) must survive the relaxed phase: the result is
    # the best of every evaluated row by Deb's plain rules, not the relaxed swarm's
    seed = np.array([[0.5, 1.0, 2.0]])
    level = EpsilonLevel(quantile=0.9, fraction=0.8, exponent=2.0)
    seen: list[Progress] = []
    opt = make_optimizer(name, ranking=FeasibilityRanking(level), population=10, iterations=60)
    res = opt.minimize(
        pinhole, LB, UB, np.random.default_rng(1), initial=seed, callback=seen.append
    )
    assert res.violation == 0.0
    cost, viol = pinhole(res.x[None])
    assert res.cost == cost[0] <= 3.5 and viol[0] == 0.0
    # the record, reported every iteration, never gets worse by the plain rules
    pairs = [(p.best_cost, p.best_violation) for p in seen]
    assert all(deb_not_worse(a, b) for a, b in itertools.pairwise(pairs))
    assert np.all(np.diff(res.violation_history) <= 0) and res.violation_history[-1] == 0.0
