"""A typed client of the uav-route-planner service (httpx; sync and asyncio).

    from planner_client import Client

    with Client("http://127.0.0.1:8000", api_key) as c:
        st = c.submit(mission, idempotency_key="auto")   # a planner_core Mission or a dict
        c.wait(st.id, timeout=600, progress=lambda s: print(s.progress))
        plan = c.plan(st.id)                             # GeoJSON dict (model=True: a Plan)

Idempotent requests (GET, DELETE, a POST with an ``Idempotency-Key``) are
retried on connection failures and 503 with a capped exponential backoff; a
POST without a key never is. Errors are typed (:mod:`planner_client.errors`).
The package needs only httpx, pydantic, geojson-pydantic and tqdm (for the
command line); it imports nothing of the service.
"""

from typing import TYPE_CHECKING, Any

from planner_client._core import AUTO, RetryPolicy, new_idempotency_key
from planner_client.client import Client
from planner_client.errors import (
    ApiError,
    ClientError,
    Conflict,
    Dismissed,
    FieldError,
    MissionError,
    MissionFailed,
    NotFound,
    NotReady,
    PayloadTooLarge,
    ServiceUnavailable,
    ServiceUnreachable,
    Unauthorized,
    ValidationError,
    WaitTimeout,
)
from planner_client.models import (
    Dem,
    Link,
    MissionList,
    MissionStatus,
    MissionSummary,
    UavProgress,
)

if TYPE_CHECKING:
    from planner_client.aio import AsyncClient
    from planner_client.plan import Plan


def __getattr__(name: str) -> Any:
    """``AsyncClient`` and ``Plan``, imported on first use (asyncio, geojson-pydantic)."""
    if name == "AsyncClient":
        from planner_client.aio import AsyncClient

        return AsyncClient
    if name == "Plan":
        from planner_client.plan import Plan

        return Plan
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "AUTO",
    "ApiError",
    "AsyncClient",
    "Client",
    "ClientError",
    "Conflict",
    "Dem",
    "Dismissed",
    "FieldError",
    "Link",
    "MissionError",
    "MissionFailed",
    "MissionList",
    "MissionStatus",
    "MissionSummary",
    "NotFound",
    "NotReady",
    "PayloadTooLarge",
    "Plan",
    "RetryPolicy",
    "ServiceUnavailable",
    "ServiceUnreachable",
    "UavProgress",
    "Unauthorized",
    "ValidationError",
    "WaitTimeout",
    "new_idempotency_key",
]
