"""The blocking client: :class:`Client` (:mod:`planner_client.aio` has the same for asyncio).

with Client("http://127.0.0.1:8000", api_key) as c:
    st = c.submit(mission, idempotency_key="auto")
    c.wait(st.id, timeout=600)
    plan = c.plan(st.id)
"""

from __future__ import annotations

import contextlib
import random
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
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

ProgressCallback = Callable[[MissionStatus], None]


class Client:
    """A client of the planning service, over one pooled HTTP connection.

    Parameters
    ----------
    base_url
        Where the service answers, e.g. ``http://127.0.0.1:8000`` (a path
        prefix behind a proxy is kept: ``https://host/uavplan``).
    api_key
        One of the service's keys (sent as ``X-API-Key``); missions belong to it.
    timeout
        Seconds for each HTTP request (connect, read, write, pool), or an
        ``httpx.Timeout``. ``wait`` has its own overall timeout.
    retry
        How idempotent requests are retried (:class:`RetryPolicy`; the default
        makes 4 tries, 0.5, 1 and 2 s apart, at most 8 s). ``RetryPolicy(attempts=1)``
        never retries.
    transport
        An httpx transport to send through (tests, proxies, custom TLS).
    headers
        More headers to send with every request.
    sleep, clock, rng
        Time and randomness of the retry and polling delays (for tests).
    """

    def __init__(
        self,
        base_url: str,
        api_key: str,
        timeout: float | httpx.Timeout = 30.0,
        *,
        retry: RetryPolicy | None = None,
        transport: httpx.BaseTransport | None = None,
        headers: Mapping[str, str] | None = None,
        sleep: Callable[[float], None] = time.sleep,
        clock: Callable[[], float] = time.monotonic,
        rng: random.Random | None = None,
    ) -> None:
        self.base_url = base_url
        self.retry = retry if retry is not None else RetryPolicy()
        self._sleep = sleep
        self._clock = clock
        self._rng = rng if rng is not None else random.Random()
        self._http = httpx.Client(
            base_url=base_url,
            headers={**_core.base_headers(api_key), **(headers or {})},
            timeout=timeout,
            transport=transport,
        )

    # -- lifetime ------------------------------------------------------------------------------
    def close(self) -> None:
        """Close the connection pool."""
        self._http.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # -- the API -------------------------------------------------------------------------------
    def submit(self, mission: Any, idempotency_key: str | None = None) -> MissionStatus:
        """Submit a mission; its status (``accepted``) with the new mission's ``id``.

        Parameters
        ----------
        mission
            A :class:`planner_core.model.mission.Mission` or the mission document as a dict.
        idempotency_key
            None: sent without a key and never retried (a retry could plan it
            twice). A string: sent as ``Idempotency-Key`` and retried, and the
            service gives the same key and document the same mission.
            ``"auto"``: a fresh random key for this call (safe retries within
            the call; keep your own key to resubmit safely after a crash).

        Raises
        ------
        ValidationError
            The document is not valid (``field`` and ``reason`` say where and why).
        """
        return self._send(_core.submit_call(mission, idempotency_key))

    def replan(
        self,
        id: str,
        at_s: float,
        *,
        add_threats: Sequence[Any] = (),
        remove_threats: Sequence[str] = (),
        positions: Mapping[str, Sequence[float]] | None = None,
        idempotency_key: str | None = None,
    ) -> MissionStatus:
        """Replan a planned mission from ``at_s`` on; the new mission's status (``accepted``).

        Every UAV is planned again from where the plan has it at ``at_s`` (or
        its entry in ``positions``: ``[x, y, z]`` frame metres) to its goal,
        with the threats of ``add_threats`` (dicts or planner_core threat
        models, named) added and those named in ``remove_threats`` removed.
        The new mission keeps the parent's arrival times when they are still
        reachable (its plan's ``replan.arrivals_kept`` says whether); its
        status links to the parent (``predecessor-version``), the parent's to
        it (``successor-version``). ``idempotency_key`` as for :meth:`submit`.

        Raises
        ------
        ValidationError
            The replan is not valid (e.g. ``remove_threats[0]``: no such threat).
        NotReady
            The mission has no plan yet.
        """
        call = _core.replan_call(
            id, at_s, add_threats, remove_threats, positions or {}, idempotency_key
        )
        return self._send(call)

    def status(self, id: str) -> MissionStatus:
        """The mission's status (``accepted``, ``running``, ``successful``, ``failed``...)."""
        return self._send(_core.status_call(id))

    def wait(
        self,
        id: str,
        timeout: float = 600.0,
        poll_interval: float = 1.0,
        *,
        progress: ProgressCallback | None = None,
        max_interval: float = 10.0,
        backoff: float = 1.5,
    ) -> MissionStatus:
        """Poll until the mission ends; its final status if it succeeded.

        The poll interval starts at ``poll_interval`` seconds and grows by
        ``backoff`` after every poll that shows no change, up to
        ``max_interval``; a change (status or progress) resets it.
        ``progress(status)`` is called after every poll, the last one included.

        Raises
        ------
        MissionFailed
            The mission failed (``reason`` says why).
        Dismissed
            The mission was dismissed.
        WaitTimeout
            It had not ended after ``timeout`` seconds (it goes on running).
        """
        waiter = Waiter(timeout, poll_interval, max_interval, backoff)
        deadline = self._clock() + timeout
        while True:
            ask = waiter.ask(deadline - self._clock(), self._http.timeout.read)
            st, waited = self._send(_core.wait_call(id, ask))
            if progress is not None:
                progress(st)
            if (done := _core.outcome(st)) is not None:
                return done
            remaining = deadline - self._clock()
            if remaining <= 0:
                raise WaitTimeout(timeout, st)
            self._sleep(waiter.next_sleep(st, remaining, waited))

    @overload
    def plan(self, id: str, *, model: Literal[False] = False) -> dict[str, Any]: ...
    @overload
    def plan(self, id: str, *, model: Literal[True]) -> Plan: ...
    def plan(self, id: str, *, model: bool = False) -> dict[str, Any] | Plan:
        """The coordinated plan: the GeoJSON FeatureCollection as a dict, or as a :class:`Plan`.

        Raises
        ------
        NotReady
            There is no plan: ``mission_status`` is ``accepted``/``running``
            (not yet), ``failed`` (``reason``) or ``dismissed``.
        """
        doc = self._send(_core.plan_call(id))
        return _core.plan_model().model_validate(doc) if model else doc

    def export_qgc(self, id: str, uav_id: str) -> dict[str, Any]:
        """One UAV's route as a QGroundControl ``.plan`` document (write it with ``json.dump``)."""
        return self._send(_core.qgc_call(id, uav_id))

    def plan_png(self, id: str) -> bytes:
        """A map of the plan, as PNG bytes."""
        return self._send(_core.png_call(id))

    def cancel(self, id: str) -> MissionStatus:
        """Dismiss the mission: stop its jobs, delete its results; its status (``dismissed``).

        Cancelling a mission again is harmless (and so is retried).
        """
        return self._send(_core.cancel_call(id))

    def missions(self, limit: int = 20, offset: int = 0) -> MissionList:
        """One page of your missions, newest first (``total`` counts them all)."""
        return self._send(_core.missions_call(limit, offset))

    def iter_missions(self, page_size: int = 100) -> Iterator[MissionSummary]:
        """All your missions, newest first, page by page."""
        seen: set[str] = set()
        offset = 0
        while True:
            page = self.missions(limit=page_size, offset=offset)
            for m in page.missions:
                if m.id not in seen:  # a mission submitted meanwhile shifts the pages
                    seen.add(m.id)
                    yield m
            offset += page.limit
            if not page.missions or offset >= page.total:
                return

    def upload_dem(self, path: str | Path, name: str | None = None) -> Dem:
        """Upload a GeoTIFF (``.tif``) or ESRI ASCII grid (``.asc``); missions name it ``name``.

        ``name`` defaults to the file's name. Not retried (the service never
        overwrites a name: a second try would answer 409).
        """
        return self._send(_core.upload_dem_call(path, name))

    def dems(self) -> list[Dem]:
        """The DEMs missions can name."""
        return self._send(_core.dems_call())

    # -- sending -------------------------------------------------------------------------------
    def _send(self, call: Call[T]) -> T:
        failures = 0
        while True:
            with contextlib.ExitStack() as files:
                request = _core.build_request(self._http, call, files)
                retryable = _core.is_idempotent(request) and failures < self.retry.attempts - 1
                try:
                    response = self._http.send(request)
                except RETRYABLE_ERRORS as exc:
                    if not retryable:
                        raise _core.unreachable(request, exc) from exc
                    failures += 1
                    self._sleep(self.retry.delay(failures, None, self._rng))
                    continue
                except httpx.HTTPError as exc:
                    raise _core.unreachable(request, exc) from exc
            if response.is_success:
                return call.read(response)
            if retryable and _core.should_retry_status(request, response.status_code, self.retry):
                failures += 1
                self._sleep(self.retry.delay(failures, response, self._rng))
                continue
            raise _core.error_from(response)
