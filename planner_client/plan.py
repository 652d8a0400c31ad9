"""The coordinated plan as a model: a geojson-pydantic ``FeatureCollection``.

It keeps the plan's foreign members (``coordination``, ``seed``, ``frame``,
``mission``...). Its own module, so that a command that only submits or polls does
not import geojson-pydantic (about 50 ms).
"""

from __future__ import annotations

from typing import Any

from geojson_pydantic import Feature, FeatureCollection
from geojson_pydantic.geometries import Geometry
from pydantic import ConfigDict


class Plan(FeatureCollection[Feature[Geometry, dict[str, Any]]]):
    """The coordinated plan: RFC 7946 features plus the plan's foreign members.

    ``coordination`` and ``seed`` are typed fields; the others (``frame``,
    ``altitude``, ``mission``, ...) are in ``model_extra``.
    """

    model_config = ConfigDict(extra="allow")

    coordination: dict[str, Any] | None = None
    seed: int | None = None

    def routes(self) -> list[Feature[Geometry, dict[str, Any]]]:
        """The route features (``properties.kind == "route"``), in the mission's UAV order."""
        return [f for f in self.features if (f.properties or {}).get("kind") == "route"]
