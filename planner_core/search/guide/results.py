"""What the guide planner returns: a feasible route, or why there is none."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planner_core.problem.objective import FeasibilityReport


@dataclass(frozen=True)
class GuideRoute:
    """A feasible route: ``waypoints`` (n, 3) frame metres, start first, goal last.

    ``report`` is its feasibility report (``report.feasible`` is True), ``method``
    the construction that won (``"direct"``, ``"lattice"``, ``"discs"``), ``seconds``
    the planning time.
    """

    waypoints: np.ndarray
    report: FeasibilityReport
    method: str
    seconds: float
    details: dict[str, float | str] = field(default_factory=dict)


@dataclass(frozen=True)
class NoGuide:
    """No route at the guide's resolution: the constraint that blocks and why.

    ``constraint`` is ``"range"``, ``"turn"``, ``"pitch"``, ``"ceiling"``,
    ``"terrain"``, ``"agl_band"``, ``"threat:<name>"`` or ``"map"``; ``statement`` one
    sentence with numbers a user can check; ``details`` those numbers by name.
    ``route``: a route that meets every limit but the one named (None when there
    is none): for ``"range"`` the shortest route found, for ``"ceiling"`` the
    shortest way over found without the ceiling. The refinement starts from it:
    it may bring it within the range when the lower bound does not rule that out;
    otherwise it is the plan that fails only that limit, with the statement.
    """

    constraint: str
    statement: str
    details: dict[str, float | str]
    seconds: float = 0.0
    route: np.ndarray | None = None
