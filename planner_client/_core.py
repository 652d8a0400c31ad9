"""What the sync and the async client share: the requests, the retry rule, the error mapping.

Each client method is a :class:`Call` (method, path, body, how to read the
answer) built here; :mod:`planner_client.client` and :mod:`planner_client.aio`
only send it, with the same retry loop written once for blocking and once for
``await``-ing I/O.

The retry rule: a request is retried only if it is idempotent (GET, HEAD,
OPTIONS, PUT, DELETE, or a POST that carries an ``Idempotency-Key``), and only
on a transport failure (no answer: connection refused or reset, timeouts) or a
503 (and, for a keyed POST, a 409: the same key still in flight). The delays
grow exponentially and are capped; a ``Retry-After`` of the service is
honoured up to the same cap.
"""

from __future__ import annotations

import contextlib
import json
import math
import random
import uuid
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from email.utils import parsedate_to_datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, Generic, TypeVar
from urllib.parse import quote

import httpx
from pydantic import BaseModel

from planner_client.errors import (
    ApiError,
    Conflict,
    Dismissed,
    FieldError,
    MissionFailed,
    NotFound,
    NotReady,
    PayloadTooLarge,
    ServiceUnavailable,
    ServiceUnreachable,
    Unauthorized,
    ValidationError,
)
from planner_client.models import Dem, MissionList, MissionStatus

if TYPE_CHECKING:
    from planner_client.plan import Plan

T = TypeVar("T")

#: Pass as ``idempotency_key`` to have the client make a key (uuid4), which makes
#: ``submit`` safe to retry.
AUTO = "auto"

IDEMPOTENT_METHODS: frozenset[str] = frozenset({"GET", "HEAD", "OPTIONS", "PUT", "DELETE"})
#: Transport failures worth another try; others (a bad URL scheme, a proxy
#: refusing us, a request httpx cannot even write) would fail the same way again.
RETRYABLE_ERRORS: tuple[type[Exception], ...] = (
    httpx.TimeoutException,
    httpx.NetworkError,
    httpx.RemoteProtocolError,
)
USER_AGENT = "planner-client/0.1"


def new_idempotency_key() -> str:
    """A fresh key for :meth:`Client.submit` (keep it to resubmit safely after a crash)."""
    return uuid.uuid4().hex


@dataclass(frozen=True)
class RetryPolicy:
    """How idempotent requests are retried.

    Parameters
    ----------
    attempts
        Tries in all, the first included (1: never retry).
    backoff_s
        Delay before the second try; each further delay doubles, up to
        ``max_backoff_s``.
    max_backoff_s
        Cap of every delay, also of a ``Retry-After`` the service sends.
    jitter
        Each delay is multiplied by a factor drawn uniformly from
        ``[1 - jitter, 1]``, so that many clients do not retry in step.
    statuses
        HTTP statuses retried (the service answers 503 while Redis is down).
    """

    attempts: int = 4
    backoff_s: float = 0.5
    max_backoff_s: float = 8.0
    jitter: float = 0.1
    statuses: frozenset[int] = field(default_factory=lambda: frozenset({503}))

    def __post_init__(self) -> None:
        if not isinstance(self.attempts, int) or self.attempts < 1:
            raise ValueError(f"attempts: must be an integer >= 1, got {self.attempts!r}")
        if not math.isfinite(self.backoff_s) or self.backoff_s < 0:
            raise ValueError(f"backoff_s: must be finite and >= 0, got {self.backoff_s!r}")
        if not math.isfinite(self.max_backoff_s) or self.max_backoff_s < self.backoff_s:
            raise ValueError(
                f"max_backoff_s: must be finite and >= backoff_s ({self.backoff_s}), "
                f"got {self.max_backoff_s!r}"
            )
        if not 0.0 <= self.jitter <= 1.0:
            raise ValueError(f"jitter: must be in [0, 1], got {self.jitter!r}")
        if any(not 400 <= s <= 599 for s in self.statuses):
            raise ValueError(f"statuses: must be HTTP error statuses, got {sorted(self.statuses)}")

    def delay(self, failures: int, response: httpx.Response | None, rng: random.Random) -> float:
        """Seconds to wait after the ``failures``-th failed try (1 for the first)."""
        base = min(self.max_backoff_s, self.backoff_s * 2.0 ** (failures - 1))
        if self.jitter:
            base *= 1.0 - self.jitter * rng.random()
        after = retry_after_s(response) if response is not None else None
        if after is not None:
            base = max(base, min(after, self.max_backoff_s))
        return base


def retry_after_s(response: httpx.Response) -> float | None:
    """The ``Retry-After`` header in seconds (delta-seconds or an HTTP date), if any."""
    value = response.headers.get("retry-after")
    if not value:
        return None
    try:
        return max(0.0, float(value))
    except ValueError:
        pass
    try:
        when = parsedate_to_datetime(value)
        date = (
            parsedate_to_datetime(response.headers["date"]) if "date" in response.headers else None
        )
    except (TypeError, ValueError, IndexError):
        return None
    if date is None:
        return None
    return max(0.0, (when - date).total_seconds())


def is_idempotent(request: httpx.Request) -> bool:
    """Whether sending ``request`` twice does what sending it once does."""
    return request.method in IDEMPOTENT_METHODS or (
        request.method == "POST" and "idempotency-key" in request.headers
    )


def should_retry_status(request: httpx.Request, status: int, policy: RetryPolicy) -> bool:
    """Whether an (idempotent) request answered ``status`` is worth another try."""
    if status in policy.statuses:
        return True
    # A keyed POST whose first try the service is still processing.
    return status == 409 and request.method == "POST" and "idempotency-key" in request.headers


# -- answers -----------------------------------------------------------------------------------
def _json_or_none(response: httpx.Response) -> Any:
    try:
        return response.json()
    except (ValueError, UnicodeDecodeError):
        return None


def error_from(response: httpx.Response) -> ApiError:
    """The typed error of an error answer (4xx/5xx)."""
    body = _json_or_none(response)
    detail = body.get("detail") if isinstance(body, dict) else None
    where = {"body": body, "method": response.request.method, "url": str(response.request.url)}
    code = response.status_code
    if code == 422 and isinstance(detail, list):
        errors = [
            FieldError(str(d.get("field", "")), str(d.get("reason", d.get("msg", ""))))
            if isinstance(d, dict)
            else FieldError("", str(d))
            for d in detail
        ]
        return ValidationError(errors, code, **where)
    if isinstance(detail, str):
        message = detail
    elif detail is not None:
        message = json.dumps(detail)
    else:
        message = response.text.strip()[:500] or (response.reason_phrase or f"HTTP {code}")
    if code == 422:
        return ValidationError([FieldError("", message)], code, **where)
    if code == 409 and isinstance(body, dict) and isinstance(body.get("status"), str):
        return NotReady(
            message, code, mission_status=body["status"], reason=body.get("message"), **where
        )
    kinds: dict[int, type[ApiError]] = {
        401: Unauthorized,
        403: Unauthorized,
        404: NotFound,
        409: Conflict,
        413: PayloadTooLarge,
        503: ServiceUnavailable,
    }
    return kinds.get(code, ApiError)(message, code, **where)


def read_json(response: httpx.Response) -> Any:
    return response.json()


def read_status(response: httpx.Response) -> MissionStatus:
    return MissionStatus.model_validate(response.json())


def read_list(response: httpx.Response) -> MissionList:
    return MissionList.model_validate(response.json())


def read_dem(response: httpx.Response) -> Dem:
    return Dem.model_validate(response.json())


def read_dems(response: httpx.Response) -> list[Dem]:
    return [Dem.model_validate(d) for d in response.json()["dems"]]


def read_bytes(response: httpx.Response) -> bytes:
    return response.content


# -- requests ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Call(Generic[T]):
    """One API request and how to read its successful answer."""

    method: str
    path: str
    read: Callable[[httpx.Response], T]
    json: Any = None
    params: Mapping[str, Any] | None = None
    headers: Mapping[str, str] | None = None
    upload: Path | None = None  # a file sent as multipart ``file`` (with ``form``)
    form: Mapping[str, str] | None = None


def _seg(value: str, what: str) -> str:
    """A path segment, percent-encoded so that an id cannot walk to another route."""
    if not isinstance(value, str) or not value:
        raise ValueError(f"{what}: must be a non-empty string, got {value!r}")
    return quote(value, safe="")


def mission_document(mission: Any) -> dict[str, Any]:
    """A mission as the JSON document the service takes.

    ``mission`` is a :class:`planner_core.model.mission.Mission` (any pydantic
    model), or a mapping (the parsed mission file).
    """
    if isinstance(mission, BaseModel):
        return mission.model_dump(mode="json")
    if isinstance(mission, Mapping):
        return dict(mission)
    raise TypeError(
        f"mission: expected a planner_core Mission or a dict, got {type(mission).__name__}"
    )


def _key_headers(idempotency_key: str | None) -> dict[str, str]:
    if idempotency_key is None:
        return {}
    if idempotency_key == AUTO:
        idempotency_key = new_idempotency_key()
    return {"Idempotency-Key": idempotency_key}


def submit_call(mission: Any, idempotency_key: str | None) -> Call[MissionStatus]:
    return Call(
        "POST",
        "/v1/missions",
        read_status,
        json=mission_document(mission),
        headers=_key_headers(idempotency_key),
    )


def replan_call(
    mission_id: str,
    at_s: float,
    add_threats: Sequence[Any],
    remove_threats: Sequence[str],
    positions: Mapping[str, Sequence[float]],
    idempotency_key: str | None,
) -> Call[MissionStatus]:
    body = {
        "at_s": at_s,
        "add_threats": [
            # without its defaults: the fields a threat's kind has grown (line of sight,
            # zones' limits) stay out of requests to a service that may predate them
            t.model_dump(mode="json", exclude_defaults=True)
            if isinstance(t, BaseModel)
            else dict(t)
            for t in add_threats
        ],
        "remove_threats": list(remove_threats),
        "positions": {k: list(v) for k, v in positions.items()},
    }
    path = f"/v1/missions/{_seg(mission_id, 'id')}/replan"
    return Call("POST", path, read_status, json=body, headers=_key_headers(idempotency_key))


def status_call(mission_id: str) -> Call[MissionStatus]:
    return Call("GET", f"/v1/missions/{_seg(mission_id, 'id')}", read_status)


def read_waited(response: httpx.Response) -> tuple[MissionStatus, bool]:
    """The status, and whether the service held the request for a change (``wait``)."""
    applied = preferences(response.headers.get("Preference-Applied"))
    return read_status(response), "wait" in applied


def wait_call(mission_id: str, seconds: int) -> Call[tuple[MissionStatus, bool]]:
    """The status, asking the service to answer at a change within ``seconds`` (0: at once).

    ``Prefer: wait=N`` (RFC 7240): a service that honours it answers when the
    mission's status changes or it ends, at the latest after ``N`` seconds, and says
    so in ``Preference-Applied``; one that does not answers at once.
    """
    headers = {"Prefer": f"wait={seconds}"} if seconds > 0 else None
    return Call("GET", f"/v1/missions/{_seg(mission_id, 'id')}", read_waited, headers=headers)


def preferences(header: str | None) -> set[str]:
    """The preference names (lower case) of a ``Prefer`` or ``Preference-Applied`` header."""
    names = (part.split(";", 1)[0].split("=", 1)[0] for part in (header or "").split(","))
    return {name.strip().lower() for name in names if name.strip()}


def plan_call(mission_id: str) -> Call[Any]:
    return Call("GET", f"/v1/missions/{_seg(mission_id, 'id')}/plan", read_json)


def qgc_call(mission_id: str, uav_id: str) -> Call[Any]:
    path = f"/v1/missions/{_seg(mission_id, 'id')}/qgc/{_seg(uav_id, 'uav_id')}.plan"
    return Call("GET", path, read_json)


def png_call(mission_id: str) -> Call[bytes]:
    return Call("GET", f"/v1/missions/{_seg(mission_id, 'id')}/plan.png", read_bytes)


def cancel_call(mission_id: str) -> Call[MissionStatus]:
    return Call("DELETE", f"/v1/missions/{_seg(mission_id, 'id')}", read_status)


def missions_call(limit: int, offset: int) -> Call[MissionList]:
    return Call("GET", "/v1/missions", read_list, params={"limit": limit, "offset": offset})


def upload_dem_call(path: str | Path, name: str | None) -> Call[Dem]:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"path: no file {str(path)!r}")
    return Call("POST", "/v1/dems", read_dem, upload=path, form={"name": name or path.name})


def dems_call() -> Call[list[Dem]]:
    return Call("GET", "/v1/dems", read_dems)


def build_request(
    http: httpx.Client | httpx.AsyncClient, call: Call[Any], files: contextlib.ExitStack
) -> httpx.Request:
    """The request of ``call``; an upload's file is opened in ``files`` (closed after sending)."""
    if call.upload is not None:
        handle = files.enter_context(call.upload.open("rb"))
        return http.build_request(
            call.method,
            call.path,
            headers=call.headers,
            files={"file": (call.upload.name, handle, "application/octet-stream")},
            data=dict(call.form or {}),
        )
    return http.build_request(
        call.method, call.path, json=call.json, params=call.params, headers=call.headers
    )


def unreachable(request: httpx.Request, exc: Exception) -> ServiceUnreachable:
    why = str(exc) or type(exc).__name__
    return ServiceUnreachable(f"{request.method} {request.url}: {why}")


def base_headers(api_key: str) -> dict[str, str]:
    if not api_key:
        raise ValueError("api_key: required (one of the service's UAVPLAN_API_KEYS)")
    return {"X-API-Key": api_key, "User-Agent": USER_AGENT, "Accept": "application/json"}


# -- waiting -----------------------------------------------------------------------------------
#: The longest a poll asks the service to wait for a change (``Prefer: wait``), seconds.
LONG_POLL_S = 10


@dataclass
class Waiter:
    """The polling schedule and the outcome of ``wait``.

    The interval starts at ``poll_interval`` and grows by ``backoff`` after
    every poll that shows no change (status and progress), up to
    ``max_interval``; any change brings it back to ``poll_interval``. Each poll
    asks the service to hold it until a change (:func:`wait_call`, up to
    :data:`LONG_POLL_S`); after an answer the service held, the next poll follows at
    once (the service paced it), so a client learns of the end as it happens.
    """

    timeout: float
    poll_interval: float
    max_interval: float
    backoff: float
    interval: float = 0.0
    last: tuple[str, int] | None = None

    def __post_init__(self) -> None:
        if not self.timeout >= 0:
            raise ValueError(f"timeout: must be >= 0 seconds, got {self.timeout!r}")
        if not self.poll_interval > 0:
            raise ValueError(f"poll_interval: must be > 0 seconds, got {self.poll_interval!r}")
        if not self.max_interval >= self.poll_interval:
            raise ValueError(
                f"max_interval: must be >= poll_interval ({self.poll_interval}), "
                f"got {self.max_interval!r}"
            )
        if not self.backoff >= 1.0:
            raise ValueError(f"backoff: must be >= 1, got {self.backoff!r}")
        self.interval = self.poll_interval

    def ask(self, remaining: float, read_timeout: float | None) -> int:
        """Whole seconds the next poll asks the service to wait (within both limits)."""
        limit = min(float(LONG_POLL_S), remaining)
        if read_timeout is not None:
            limit = min(limit, read_timeout - 1.0)  # the answer comes before the timeout
        return max(0, int(limit))

    def next_sleep(self, status: MissionStatus, remaining: float, waited: bool = False) -> float:
        """Seconds to sleep before the next poll (never past the deadline).

        ``waited``: the service held the poll until a change or its wait ended.
        """
        seen = (status.status, status.progress)
        if waited:
            self.interval = self.poll_interval
            self.last = seen
            return 0.0
        if self.last is not None and seen == self.last:
            self.interval = min(self.max_interval, self.interval * self.backoff)
        else:
            self.interval = self.poll_interval
        self.last = seen
        return max(0.0, min(self.interval, remaining))


def plan_model() -> type[Plan]:
    """:class:`planner_client.plan.Plan`, imported on first use (geojson-pydantic)."""
    from planner_client.plan import Plan

    return Plan


def outcome(status: MissionStatus) -> MissionStatus | None:
    """``status`` if the mission succeeded, None while it runs; raises if it failed or ended."""
    if status.status == "successful":
        return status
    if status.status == "failed":
        raise MissionFailed(status.message or "no reason given", status)
    if status.status == "dismissed":
        raise Dismissed(status)
    return None
