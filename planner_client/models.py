"""What the service answers, as pydantic models (the client's own copy of the API's schemas).

They ignore members they do not know, so a newer service does not break an
older client. The plan comes as a dict, or as :class:`planner_client.plan.Plan`
(imported on first use: geojson-pydantic is a fifth of a command's start).
"""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict

MissionStatusCode = Literal["accepted", "running", "successful", "failed", "dismissed"]
UavStatusCode = Literal["accepted", "running", "stalled", "successful", "failed", "dismissed"]

#: The statuses a mission never leaves.
FINAL_STATUSES: frozenset[str] = frozenset({"successful", "failed", "dismissed"})


class _Answer(BaseModel):
    model_config = ConfigDict(extra="ignore", frozen=True)


class Link(_Answer):
    href: str
    rel: str
    type: str | None = None
    title: str | None = None


class UavProgress(_Answer):
    """One UAV's job: its state, iterations done of planned, best cost so far."""

    uav_id: str
    status: UavStatusCode
    iteration: int
    iterations: int
    best_cost: float | None = None
    evaluations: int | None = None
    started: datetime | None = None
    finished: datetime | None = None
    message: str | None = None


class MissionStatus(_Answer):
    """A mission's status document (``GET /v1/missions/{id}``)."""

    id: str
    name: str
    status: MissionStatusCode
    message: str | None = None
    progress: int
    uavs: list[UavProgress]
    created: datetime
    started: datetime | None = None
    finished: datetime | None = None
    seed: int
    links: list[Link] = []

    @property
    def done(self) -> bool:
        """Whether the mission has ended (successful, failed or dismissed)."""
        return self.status in FINAL_STATUSES

    def link(self, rel: str) -> str | None:
        """The ``href`` of the first link with relation ``rel`` (``results``: the plan)."""
        return next((link.href for link in self.links if link.rel == rel), None)


class MissionSummary(_Answer):
    id: str
    name: str
    status: MissionStatusCode
    progress: int
    created: datetime
    links: list[Link] = []


class MissionList(_Answer):
    """One page of ``GET /v1/missions``: newest first, ``total`` over all pages."""

    missions: list[MissionSummary]
    total: int
    limit: int
    offset: int
    links: list[Link] = []


class Dem(_Answer):
    """A DEM the service holds (``GET /v1/dems``); missions name it as ``{"kind": "file"}``."""

    name: str
    format: str
    size_bytes: int
    width: int
    height: int
    crs: str | None = None
    bounds: tuple[float, float, float, float]
    resolution_m: tuple[float, float]
    modified: datetime


def __getattr__(name: str) -> Any:
    """``Plan`` from :mod:`planner_client.plan` (geojson-pydantic, imported on first use)."""
    if name == "Plan":
        from planner_client.plan import Plan

        return Plan
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
