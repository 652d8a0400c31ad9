"""Benchmark functions of the paper's Table 4, vectorized, plain and shifted.

Standard definitions (Yao, Liu & Lin 1999, "Evolutionary programming made
faster"), not the paper's typeset ones: Rastrigin without the stray factor 100,
Griewank with ``1/4000`` (Table 4 prints ``1/1000``) and Penalized 2 with
``sin^2(3*pi*x_{i+1})`` inside its sum. All take ``x`` of shape ``(pop, n)`` and
return ``(pop,)``; D = 30 by default.

Shifted variants evaluate ``f(x - o)``, so their optimum is ``o`` plus the plain
optimum (0 or the all-ones point) and sits away from both the origin and the
all-ones point; the bounds are the plain ones. They show whether an operator
that is biased towards the origin (multiplicative mutation, opposition about the
centre of symmetric bounds) helps for the right reason. The shift ``o`` is a
fixed deterministic vector (:func:`shift_vector`): coordinate i has magnitude
``bound*(0.2 + 0.4*frac((i+1)*g))`` with ``g`` the golden ratio conjugate, so
between 20 % and 60 % of the half-range, and sign ``+`` when
``frac((i+1)*sqrt(2)) < 0.5``, else ``-``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from planner_core.errors import InputError
from planner_core.evaluation import function_kernels

VectorFunction = Callable[[np.ndarray], np.ndarray]

_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


# --------------------------------------------------------------------------- plain functions


# Written with in-place operations and ``np.add.reduce``: for a (30, 30) population
# the numpy call overhead is comparable to the arithmetic, and these functions are
# called once or twice per optimizer iteration.


def schwefel_2_21(x: np.ndarray) -> np.ndarray:
    """Schwefel 2.21: ``max_i |x_i|``; x shape (pop, n) -> (pop,); minimum 0 at 0."""
    return np.maximum.reduce(np.abs(x), axis=1)


def rosenbrock(x: np.ndarray) -> np.ndarray:
    """Rosenbrock: ``sum_{i<n} 100 (x_{i+1} - x_i^2)^2 + (x_i - 1)^2``; minimum 0 at 1."""
    head = x[:, :-1]
    d = head * head
    np.subtract(x[:, 1:], d, out=d)
    d *= d
    d *= 100.0
    e = head - 1.0
    e *= e
    d += e
    return np.add.reduce(d, axis=1)


def rastrigin(x: np.ndarray) -> np.ndarray:
    """Rastrigin: ``sum_i x_i^2 - 10 cos(2 pi x_i) + 10``; minimum 0 at 0."""
    c = np.multiply(x, 2.0 * np.pi)
    np.cos(c, out=c)
    c *= -10.0
    c += x * x
    return np.add.reduce(c, axis=1) + 10.0 * x.shape[1]


@lru_cache(maxsize=32)
def _inverse_sqrt_index(n: int) -> np.ndarray:
    out = 1.0 / np.sqrt(np.arange(1.0, n + 1.0))
    out.flags.writeable = False
    return out


def griewank(x: np.ndarray) -> np.ndarray:
    """Griewank: ``sum x_i^2 / 4000 - prod cos(x_i / sqrt(i)) + 1``; minimum 0 at 0."""
    c = np.multiply(x, _inverse_sqrt_index(x.shape[1]))
    np.cos(c, out=c)
    out = np.add.reduce(x * x, axis=1)
    out /= 4000.0
    out -= np.multiply.reduce(c, axis=1)
    out += 1.0
    return out


def penalty_u(x: np.ndarray, a: float, k: float, m: float) -> np.ndarray:
    """Penalty ``u(x, a, k, m)``: ``k (x-a)^m`` above a, ``k (-x-a)^m`` below -a, else 0.

    Elementwise; same shape as ``x``.
    """
    excess = np.abs(x)
    excess -= a
    np.maximum(excess, 0.0, out=excess)
    if m == 4:
        excess *= excess
        excess *= excess
    else:
        np.power(excess, m, out=excess)
    excess *= k
    return excess


def penalized_2(x: np.ndarray) -> np.ndarray:
    """Penalized 2 (Yao et al.'s f13); minimum 0 at the all-ones point.

    ``0.1 {sin^2(3 pi x_1) + sum_{i<n} (x_i - 1)^2 [1 + sin^2(3 pi x_{i+1})]
    + (x_n - 1)^2 [1 + sin^2(2 pi x_n)]} + sum_i u(x_i, 5, 100, 4)``.
    """
    s3 = np.multiply(x, 3.0 * np.pi)
    np.sin(s3, out=s3)
    s3 *= s3
    e = x - 1.0
    e *= e
    last = x[:, -1]
    s2 = np.sin(2.0 * np.pi * last)
    s2 *= s2
    s2 += 1.0
    s2 *= e[:, -1]
    s2 += s3[:, 0]
    inner = s3[:, 1:]
    inner += 1.0
    inner *= e[:, :-1]
    s2 += np.add.reduce(inner, axis=1)
    s2 *= 0.1
    s2 += np.add.reduce(penalty_u(x, 5.0, 100.0, 4.0), axis=1)
    return s2


# --------------------------------------------------------------------------- catalogue


def shift_vector(bound: float, dimension: int) -> np.ndarray:
    """The fixed shift of the shifted variants, shape (dimension,) (see the module doc)."""
    i = np.arange(1, dimension + 1, dtype=float)
    magnitude = bound * (0.2 + 0.4 * np.mod(i * _GOLDEN, 1.0))
    sign = np.where(np.mod(i * math.sqrt(2.0), 1.0) < 0.5, 1.0, -1.0)
    return sign * magnitude


@dataclass(frozen=True, eq=False)
class BenchmarkFunction:
    """A test function on the box ``[-bound, bound]^dimension``.

    Attributes
    ----------
    name : str
        Registry name (``rastrigin``, ``shifted_rastrigin``...).
    title : str
        Human name as in Table 4.
    plain : callable
        The unshifted vectorized function, (pop, n) -> (pop,).
    bound : float
        Half-width of the (symmetric) search box.
    plain_optimum : float
        Coordinate value of the unshifted optimum (0.0 or 1.0).
    unimodal : bool
        Table 4's "Features".
    dimension : int
        Number of variables.
    shift : numpy.ndarray, shape (dimension,), or None
        ``o`` of ``f(x - o)``; None for the plain function.
    """

    name: str
    title: str
    plain: VectorFunction
    bound: float
    plain_optimum: float
    unimodal: bool
    dimension: int = 30
    shift: np.ndarray | None = field(default=None, repr=False)

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds, shape (dimension,)."""
        return np.full(self.dimension, -self.bound)

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds, shape (dimension,)."""
        return np.full(self.dimension, self.bound)

    @property
    def optimum_x(self) -> np.ndarray:
        """The global minimizer, shape (dimension,); the minimum value is 0."""
        x = np.full(self.dimension, self.plain_optimum)
        return x if self.shift is None else x + self.shift

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Evaluate rows of ``x`` (shape (pop, dimension)); returns shape (pop,).

        A C-contiguous 2-D float64 ``x`` (what the optimizers pass) goes through the
        compiled kernel of the function (:mod:`planner_core.evaluation.function_kernels`,
        bit for bit the numpy function); anything else through :meth:`reference`
        (numpy's sums follow the memory layout: over a Fortran-ordered array it
        adds the terms one by one, not pairwise).
        """
        kernel = _KERNELS.get(self.plain)
        if (
            kernel is None
            or not isinstance(x, np.ndarray)
            or x.dtype != np.float64
            or x.ndim != 2
            or x.shape[1] != self.dimension
            or not x.flags.c_contiguous
        ):
            return self.reference(x)
        out = np.empty(x.shape[0])
        shift = _zeros(self.dimension) if self.shift is None else self.shift
        if self.plain is griewank:
            kernel(x, shift, _inverse_sqrt_index(self.dimension), out)
        else:
            kernel(x, shift, out)
        return out

    def reference(self, x: np.ndarray) -> np.ndarray:
        """The numpy definition: ``plain(x)``, or ``plain(x - shift)`` for a shifted variant."""
        if self.shift is None:
            return self.plain(x)
        return self.plain(x - self.shift)


@lru_cache(maxsize=32)
def _zeros(n: int) -> np.ndarray:
    out = np.zeros(n)
    out.flags.writeable = False
    return out


#: Compiled form of each plain function (``kernel(x, shift, [1/sqrt(i),] out)``).
_KERNELS: dict[VectorFunction, Callable[..., None]] = {
    schwefel_2_21: function_kernels.schwefel_2_21,
    rosenbrock: function_kernels.rosenbrock,
    rastrigin: function_kernels.rastrigin,
    griewank: function_kernels.griewank,
    penalized_2: function_kernels.penalized_2,
}


_PLAIN: dict[str, tuple[str, VectorFunction, float, float, bool]] = {
    # name: (title, function, bound, plain optimum coordinate, unimodal)
    "schwefel_2_21": ("Schwefel 2.21", schwefel_2_21, 100.0, 0.0, True),
    "rosenbrock": ("Rosenbrock", rosenbrock, 30.0, 1.0, True),
    "rastrigin": ("Rastrigin", rastrigin, 5.12, 0.0, False),
    "griewank": ("Griewank", griewank, 600.0, 0.0, False),
    "penalized_2": ("Penalized 2", penalized_2, 50.0, 1.0, False),
}

#: Names of the plain functions (Table 4's order).
PLAIN_NAMES: tuple[str, ...] = tuple(_PLAIN)
#: Names of the shifted variants.
SHIFTED_NAMES: tuple[str, ...] = tuple(f"shifted_{n}" for n in _PLAIN)
#: Every function name.
FUNCTION_NAMES: tuple[str, ...] = PLAIN_NAMES + SHIFTED_NAMES


def get_function(name: str, dimension: int = 30) -> BenchmarkFunction:
    """The benchmark function ``name`` in ``dimension`` variables.

    Raises
    ------
    InputError
        Naming ``function`` (unknown name) or ``dimension`` (below 2).
    """
    if isinstance(dimension, bool) or not isinstance(dimension, int) or dimension < 2:
        raise InputError("dimension", f"must be an integer >= 2, got {dimension!r}")
    shifted = name.startswith("shifted_")
    base = name.removeprefix("shifted_")
    if base not in _PLAIN:
        raise InputError(
            "function", f"unknown function {name!r}; choose one of {', '.join(FUNCTION_NAMES)}"
        )
    title, fn, bound, optimum, unimodal = _PLAIN[base]
    shift = None
    if shifted:
        title = f"Shifted {title}"
        shift = shift_vector(bound, dimension)
        shift.flags.writeable = False
    return BenchmarkFunction(name, title, fn, bound, optimum, unimodal, dimension, shift)
