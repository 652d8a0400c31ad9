"""The asyncio client: :class:`AsyncClient`, the methods of :class:`planner_client.Client` awaited.

async with AsyncClient("http://127.0.0.1:8000", api_key) as c:
    st = await c.submit(mission, idempotency_key="auto")
    await c.wait(st.id, timeout=600)
    plan = await c.plan(st.id)
"""

from __future__ import annotations

import asyncio
import contextlib
import inspect
import random
import time
from collections.abc import AsyncIterator, Awaitable, Callable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Literal, TypeVar, overload

import httpx

from planner_client import _core
from planner_client._core import RETRYABLE_ERRORS, Call, RetryPolicy, Waiter
from planner_client.errors import WaitTimeout
from planner_client.models import Dem, MissionList, MissionStatus, MissionSummary

if TYPE_CHECKING:
    from planner_client.plan import Plan

T = TypeVar("T")

#: Called with each polled status; may be a plain function or a coroutine function.
AsyncProgressCallback = Callable[[MissionStatus], Awaitable[None] | None]


class AsyncClient:
    """The asyncio twin of :class:`planner_client.Client`: same parameters, same methods.

    ``sleep`` is a coroutine function (``asyncio.sleep``); see ``Client`` for the rest.
    """

    def __init__(
        self,
        base_url: str,
        api_key: str,
        timeout: float | httpx.Timeout = 30.0,
        *,
        retry: RetryPolicy | None = None,
        transport: httpx.AsyncBaseTransport | None = None,
        headers: Mapping[str, str] | None = None,
        sleep: Callable[[float], Awaitable[None]] = asyncio.sleep,
        clock: Callable[[], float] = time.monotonic,
        rng: random.Random | None = None,
    ) -> None:
        self.base_url = base_url
        self.retry = retry if retry is not None else RetryPolicy()
        self._sleep = sleep
        self._clock = clock
        self._rng = rng if rng is not None else random.Random()
        self._http = httpx.AsyncClient(
            base_url=base_url,
            headers={**_core.base_headers(api_key), **(headers or {})},
            timeout=timeout,
            transport=transport,
        )

    # -- lifetime ------------------------------------------------------------------------------
    async def aclose(self) -> None:
        """Close the connection pool."""
        await self._http.aclose()

    async def __aenter__(self) -> AsyncClient:
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self.aclose()

    # -- the API (documented on planner_client.Client) -----------------------------------------
    async def submit(self, mission: Any, idempotency_key: str | None = None) -> MissionStatus:
        """Submit a mission (see :meth:`planner_client.Client.submit`)."""
        return await self._send(_core.submit_call(mission, idempotency_key))

    async def replan(
        self,
        id: str,
        at_s: float,
        *,
        add_threats: Sequence[Any] = (),
        remove_threats: Sequence[str] = (),
        positions: Mapping[str, Sequence[float]] | None = None,
        idempotency_key: str | None = None,
    ) -> MissionStatus:
        """Replan a planned mission from ``at_s`` on (see :meth:`planner_client.Client.replan`)."""
        call = _core.replan_call(
            id, at_s, add_threats, remove_threats, positions or {}, idempotency_key
        )
        return await self._send(call)

    async def status(self, id: str) -> MissionStatus:
        """The mission's status."""
        return await self._send(_core.status_call(id))

    async def wait(
        self,
        id: str,
        timeout: float = 600.0,
        poll_interval: float = 1.0,
        *,
        progress: AsyncProgressCallback | None = None,
        max_interval: float = 10.0,
        backoff: float = 1.5,
    ) -> MissionStatus:
        """Poll until the mission ends (see :meth:`planner_client.Client.wait`)."""
        waiter = Waiter(timeout, poll_interval, max_interval, backoff)
        deadline = self._clock() + timeout
        while True:
            ask = waiter.ask(deadline - self._clock(), self._http.timeout.read)
            st, waited = await self._send(_core.wait_call(id, ask))
            if progress is not None:
                result = progress(st)
                if inspect.isawaitable(result):
                    await result
            if (done := _core.outcome(st)) is not None:
                return done
            remaining = deadline - self._clock()
            if remaining <= 0:
                raise WaitTimeout(timeout, st)
            await self._sleep(waiter.next_sleep(st, remaining, waited))

    @overload
    async def plan(self, id: str, *, model: Literal[False] = False) -> dict[str, Any]: ...
    @overload
    async def plan(self, id: str, *, model: Literal[True]) -> Plan: ...
    async def plan(self, id: str, *, model: bool = False) -> dict[str, Any] | Plan:
        """The coordinated plan as a GeoJSON dict, or as a :class:`Plan`."""
        doc = await self._send(_core.plan_call(id))
        return _core.plan_model().model_validate(doc) if model else doc

    async def export_qgc(self, id: str, uav_id: str) -> dict[str, Any]:
        """One UAV's route as a QGroundControl ``.plan`` document."""
        return await self._send(_core.qgc_call(id, uav_id))

    async def plan_png(self, id: str) -> bytes:
        """A map of the plan, as PNG bytes."""
        return await self._send(_core.png_call(id))

    async def cancel(self, id: str) -> MissionStatus:
        """Dismiss the mission; its status (``dismissed``)."""
        return await self._send(_core.cancel_call(id))

    async def missions(self, limit: int = 20, offset: int = 0) -> MissionList:
        """One page of your missions, newest first."""
        return await self._send(_core.missions_call(limit, offset))

    async def iter_missions(self, page_size: int = 100) -> AsyncIterator[MissionSummary]:
        """All your missions, newest first, page by page."""
        seen: set[str] = set()
        offset = 0
        while True:
            page = await self.missions(limit=page_size, offset=offset)
            for m in page.missions:
                if m.id not in seen:
                    seen.add(m.id)
                    yield m
            offset += page.limit
            if not page.missions or offset >= page.total:
                return

    async def upload_dem(self, path: str | Path, name: str | None = None) -> Dem:
        """Upload a GeoTIFF or ESRI ASCII grid (never retried)."""
        return await self._send(_core.upload_dem_call(path, name))

    async def dems(self) -> list[Dem]:
        """The DEMs missions can name."""
        return await self._send(_core.dems_call())

    # -- sending -------------------------------------------------------------------------------
    async def _send(self, call: Call[T]) -> T:
        failures = 0
        while True:
            with contextlib.ExitStack() as files:
                request = _core.build_request(self._http, call, files)
                retryable = _core.is_idempotent(request) and failures < self.retry.attempts - 1
                try:
                    response = await self._http.send(request)
                except RETRYABLE_ERRORS as exc:
                    if not retryable:
                        raise _core.unreachable(request, exc) from exc
                    failures += 1
                    await self._sleep(self.retry.delay(failures, None, self._rng))
                    continue
                except httpx.HTTPError as exc:
                    raise _core.unreachable(request, exc) from exc
            if response.is_success:
                return call.read(response)
            if retryable and _core.should_retry_status(request, response.status_code, self.retry):
                failures += 1
                await self._sleep(self.retry.delay(failures, response, self._rng))
                continue
            raise _core.error_from(response)
