"""planner_client without a service (httpx.MockTransport): retries, backoff, errors, waiting."""

from __future__ import annotations

import asyncio
import json
import random
import re
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import httpx
import pytest

from planner_client import (
    ApiError,
    AsyncClient,
    Client,
    Dismissed,
    MissionFailed,
    NotFound,
    NotReady,
    PayloadTooLarge,
    Plan,
    RetryPolicy,
    ServiceUnavailable,
    ServiceUnreachable,
    Unauthorized,
    ValidationError,
    WaitTimeout,
    _core,
)
from planner_client import cli as client_cli
from planner_core.cli.main import main as uavplan
from planner_core.model.mission import parse_mission

REPO = Path(__file__).resolve().parents[1]
MID = "0123456789abcdef0123456789abcdef"
KEY = "unit-test-key-0123456789"
NO_JITTER = RetryPolicy(attempts=4, backoff_s=0.5, max_backoff_s=8.0, jitter=0.0)

Reply = httpx.Response | Exception


def status_doc(status: str = "running", progress: int = 0, message: str | None = None) -> dict:
    return {
        "id": MID,
        "name": "m",
        "status": status,
        "message": message,
        "progress": progress,
        "uavs": [
            {"uav_id": "uav1", "status": status, "iteration": progress, "iterations": 100,
             "best_cost": None},
        ],
        "created": "2025-01-01T12:00:00Z",
        "seed": 1,
        "links": [{"href": f"/v1/missions/{MID}", "rel": "self"}],
    }  # fmt: skip


class Script:
    """A MockTransport handler that answers with ``replies`` in turn and records the requests."""

    def __init__(self, *replies: Reply | Callable[[httpx.Request], Reply]) -> None:
        self.replies = list(replies)
        self.requests: list[httpx.Request] = []

    def __call__(self, request: httpx.Request) -> httpx.Response:
        request.read()
        self.requests.append(request)
        reply = self.replies.pop(0) if len(self.replies) > 1 else self.replies[0]
        if callable(reply) and not isinstance(reply, httpx.Response | Exception):
            reply = reply(request)
        if isinstance(reply, Exception):
            raise reply
        return reply


def ok(doc: Any, code: int = 200, **kw: Any) -> httpx.Response:
    return httpx.Response(code, json=doc, **kw)


def error(code: int, detail: Any, **kw: Any) -> httpx.Response:
    return httpx.Response(code, json={"detail": detail}, **kw)


def make(script: Script, retry: RetryPolicy = NO_JITTER, **kw: Any) -> tuple[Client, list[float]]:
    sleeps: list[float] = []
    client = Client(
        "http://planner.test",
        KEY,
        retry=retry,
        transport=httpx.MockTransport(script),
        sleep=sleeps.append,
        **kw,
    )
    return client, sleeps


def paper_doc() -> dict[str, Any]:
    return json.loads((REPO / "examples" / "paper-3uav.json").read_text())


# -- retries ------------------------------------------------------------------------------------
def test_a_get_is_retried_on_503_with_doubling_capped_delays() -> None:
    script = Script(*[error(503, "down")] * 4, ok(status_doc()))
    retry = RetryPolicy(attempts=5, backoff_s=0.5, max_backoff_s=1.5, jitter=0.0)
    client, sleeps = make(script, retry)
    assert client.status(MID).status == "running"
    assert len(script.requests) == 5
    assert sleeps == [0.5, 1.0, 1.5, 1.5]


def test_retry_after_is_honoured_up_to_the_cap() -> None:
    script = Script(
        error(503, "down", headers={"Retry-After": "3"}),
        error(503, "down", headers={"Retry-After": "100"}),
        ok(status_doc()),
    )
    client, sleeps = make(script)
    client.status(MID)
    assert sleeps == [3.0, 8.0]  # the server's 3 s (more than 0.5 s), then the 8 s cap


def test_attempts_are_bounded_and_the_last_503_is_raised() -> None:
    script = Script(error(503, "the job store (Redis) is unreachable; try again shortly"))
    client, sleeps = make(script, RetryPolicy(attempts=3, backoff_s=0.1, jitter=0.0))
    with pytest.raises(ServiceUnavailable) as info:
        client.status(MID)
    assert len(script.requests) == 3 and sleeps == [0.1, 0.2]
    assert info.value.status_code == 503
    assert info.value.message == "the job store (Redis) is unreachable; try again shortly"


def test_connection_errors_are_retried_for_gets_and_deletes_then_raise_unreachable() -> None:
    for call in ("status", "cancel"):
        script = Script(httpx.ConnectError("connection refused"))
        client, sleeps = make(script)
        with pytest.raises(ServiceUnreachable, match="connection refused") as info:
            getattr(client, call)(MID)
        assert len(script.requests) == 4 and sleeps == [0.5, 1.0, 2.0]
        assert isinstance(info.value.__cause__, httpx.ConnectError)
        assert info.value.status_code is None


def test_a_dropped_answer_is_retried_then_succeeds() -> None:
    script = Script(httpx.RemoteProtocolError("server disconnected"), ok(status_doc("accepted")))
    client, sleeps = make(script)
    assert client.status(MID).status == "accepted"
    assert len(script.requests) == 2 and sleeps == [0.5]


@pytest.mark.parametrize(
    ("reply", "raised"),
    [
        (httpx.ReadTimeout("timed out"), ServiceUnreachable),
        (httpx.ConnectError("refused"), ServiceUnreachable),
        (error(503, "down"), ServiceUnavailable),
    ],
)
def test_a_post_without_a_key_is_never_retried(reply: Reply, raised: type[Exception]) -> None:
    script = Script(reply)
    client, sleeps = make(script)
    with pytest.raises(raised):
        client.submit(paper_doc())
    assert len(script.requests) == 1 and sleeps == []
    assert "idempotency-key" not in script.requests[0].headers


def test_a_post_with_a_key_is_retried_with_the_same_key_and_body() -> None:
    script = Script(httpx.ReadTimeout("timed out"), error(503, "down"), ok(status_doc(), 202))
    client, sleeps = make(script)
    assert client.submit(paper_doc(), idempotency_key="order-4711").id == MID
    assert [r.headers["idempotency-key"] for r in script.requests] == ["order-4711"] * 3
    assert len({r.content for r in script.requests}) == 1
    assert sleeps == [0.5, 1.0]


def test_auto_makes_one_fresh_key_per_call_kept_across_its_retries() -> None:
    script = Script(httpx.ReadTimeout("t"), ok(status_doc(), 202), httpx.ReadTimeout("t"),
                    ok(status_doc(), 202))  # fmt: skip
    client, _ = make(script)
    client.submit(paper_doc(), idempotency_key="auto")
    client.submit(paper_doc(), idempotency_key="auto")
    keys = [r.headers["idempotency-key"] for r in script.requests]
    assert keys[0] == keys[1] != keys[2] == keys[3]
    assert all(re.fullmatch(r"[0-9a-f]{32}", k) for k in keys)


def test_a_keyed_post_still_in_flight_409_is_retried() -> None:
    busy = error(409, "a request with this Idempotency-Key is still being processed")
    script = Script(busy, ok(status_doc(), 202))
    client, sleeps = make(script)
    assert client.submit(paper_doc(), idempotency_key="k1").id == MID
    assert len(script.requests) == 2 and sleeps == [0.5]


def test_errors_that_would_recur_are_not_retried() -> None:
    script = Script(httpx.UnsupportedProtocol("no ftp"))
    client, sleeps = make(script)
    with pytest.raises(ServiceUnreachable):
        client.status(MID)
    script404 = Script(error(404, f"no mission {MID!r}"))
    client404, sleeps404 = make(script404)
    with pytest.raises(NotFound):
        client404.status(MID)
    assert len(script.requests) == len(script404.requests) == 1 and sleeps == sleeps404 == []


def test_jitter_shortens_delays_by_at_most_its_fraction() -> None:
    policy = RetryPolicy(backoff_s=2.0, max_backoff_s=8.0, jitter=0.25)
    rng = random.Random(5)
    delays = [policy.delay(2, None, rng) for _ in range(200)]
    assert all(3.0 <= d <= 4.0 for d in delays)  # 4 s, less up to 25 %
    assert max(delays) - min(delays) > 0.5


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"attempts": 0}, "attempts"),
        ({"backoff_s": -1.0}, "backoff_s"),
        ({"backoff_s": 2.0, "max_backoff_s": 1.0}, "max_backoff_s"),
        ({"jitter": 1.5}, "jitter"),
        ({"statuses": frozenset({200})}, "statuses"),
    ],
)
def test_retry_policy_names_the_bad_field(kwargs: dict[str, Any], field: str) -> None:
    with pytest.raises(ValueError, match=f"^{field}:"):
        RetryPolicy(**kwargs)


# -- error mapping ------------------------------------------------------------------------------
def test_422_becomes_a_validation_error_with_every_field_and_reason() -> None:
    detail = [
        {"field": "uavs[0].start", "reason": "(-5000, 100) is outside the map"},
        {"field": "planner.iterations", "reason": "over the limit of 400,000"},
    ]
    client, _ = make(Script(error(422, detail)))
    with pytest.raises(ValidationError) as info:
        client.submit(paper_doc())
    err = info.value
    assert err.status_code == 422
    assert (err.field, err.reason) == ("uavs[0].start", "(-5000, 100) is outside the map")
    assert [(e.field, e.reason) for e in err.errors] == [(d["field"], d["reason"]) for d in detail]
    assert err.message == (
        "uavs[0].start: (-5000, 100) is outside the map; "
        "planner.iterations: over the limit of 400,000"
    )
    assert err.method == "POST" and err.url == "http://planner.test/v1/missions"


@pytest.mark.parametrize(
    ("code", "kind"),
    [(401, Unauthorized), (404, NotFound), (413, PayloadTooLarge), (418, ApiError)],
)
def test_status_codes_map_to_typed_errors_with_the_servers_message(
    code: int, kind: type[ApiError]
) -> None:
    client, _ = make(Script(error(code, f"the server says {code}")))
    with pytest.raises(kind) as info:
        client.status(MID)
    assert type(info.value) is kind
    assert (info.value.status_code, info.value.message) == (code, f"the server says {code}")
    assert str(info.value) == f"{code}: the server says {code}"


def test_a_non_json_error_keeps_the_text() -> None:
    client, _ = make(Script(httpx.Response(502, text="<h1>Bad Gateway</h1>")))
    with pytest.raises(ApiError) as info:
        client.status(MID)
    assert (info.value.status_code, info.value.message) == (502, "<h1>Bad Gateway</h1>")


def test_no_plan_yet_is_not_ready_with_the_missions_status_and_reason() -> None:
    body = {"detail": "no plan: the mission failed", "status": "failed", "message": "uav2: boom"}
    client, _ = make(Script(httpx.Response(409, json=body)))
    with pytest.raises(NotReady) as info:
        client.plan(MID)
    assert info.value.mission_status == "failed" and info.value.reason == "uav2: boom"
    assert info.value.status_code == 409 and info.value.message == "no plan: the mission failed"


# -- requests -----------------------------------------------------------------------------------
def test_a_mission_model_is_sent_as_its_json_document() -> None:
    doc = paper_doc()
    mission = parse_mission(doc)
    script = Script(ok(status_doc(), 202))
    client, _ = make(script)
    client.submit(mission)
    client.submit(doc)
    sent = [json.loads(r.content) for r in script.requests]
    assert sent[0] == mission.model_dump(mode="json")
    assert sent[1] == doc
    assert script.requests[0].headers["content-type"] == "application/json"
    with pytest.raises(TypeError, match=r"^mission:"):
        client.submit(["not", "a", "mission"])


def test_ids_are_one_path_segment_and_the_base_path_is_kept() -> None:
    script = Script(ok(status_doc()))
    client, _ = make(script)
    client.status("../dems")
    with Client("http://planner.test/uavplan/", KEY, transport=httpx.MockTransport(script)) as c2:
        c2.export_qgc(MID, "uav 1/x")
    assert script.requests[0].url.raw_path == b"/v1/missions/..%2Fdems"
    assert (
        script.requests[1].url.raw_path
        == f"/uavplan/v1/missions/{MID}/qgc/uav%201%2Fx.plan".encode()
    )
    assert all(r.headers["x-api-key"] == KEY for r in script.requests)
    with pytest.raises(ValueError, match=r"^api_key:"):
        Client("http://planner.test", "")
    with pytest.raises(ValueError, match=r"^id:"):
        client.status("")


def test_plan_as_a_dict_or_as_a_model_keeping_the_foreign_members() -> None:
    plan = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "geometry": {"type": "LineString",
             "coordinates": [[13.4, 52.5, 200.0], [13.41, 52.51, 210.0]]},
             "properties": {"kind": "route", "uav_id": "uav1"}},
            {"type": "Feature", "geometry": {"type": "Point", "coordinates": [13.4, 52.5, 200.0]},
             "properties": {"kind": "start", "uav_id": "uav1"}},
        ],
        "coordination": {"feasible": True, "arrival_s": 120.5},
        "seed": 7,
        "frame": {"crs": "EPSG:32633"},
    }  # fmt: skip
    client, _ = make(
        Script(httpx.Response(200, json=plan, headers={"content-type": "application/geo+json"}))
    )
    assert client.plan(MID) == plan
    model = client.plan(MID, model=True)
    assert isinstance(model, Plan)
    assert model.seed == 7 and model.coordination == {"feasible": True, "arrival_s": 120.5}
    assert model.model_extra == {"frame": {"crs": "EPSG:32633"}}
    assert [f.properties["uav_id"] for f in model.routes()] == ["uav1"]
    assert model.routes()[0].geometry.coordinates[1] == (13.41, 52.51, 210.0)


def test_iter_missions_follows_the_pages() -> None:
    ids = [f"{i:032x}" for i in range(5)]

    def page(request: httpx.Request) -> httpx.Response:
        limit, offset = int(request.url.params["limit"]), int(request.url.params["offset"])
        chunk = [
            {"id": i, "name": "m", "status": "successful", "progress": 100,
             "created": "2025-01-01T12:00:00Z", "links": []}
            for i in ids[offset : offset + limit]
        ]  # fmt: skip
        return ok({"missions": chunk, "total": 5, "limit": limit, "offset": offset, "links": []})

    script = Script(page)
    client, _ = make(script)
    assert [m.id for m in client.iter_missions(page_size=2)] == ids
    assert [r.url.params["offset"] for r in script.requests] == ["0", "2", "4"]
    assert client.missions(limit=3).total == 5


def test_upload_dem_sends_the_file_and_its_name(tmp_path: Path) -> None:
    dem = tmp_path / "hill.asc"
    dem.write_text("ncols 2\nnrows 2\n...")
    answer = {"name": "terrain.asc", "format": "AAIGrid", "size_bytes": 19, "width": 2,
              "height": 2, "crs": None, "bounds": [0, 0, 2, 2], "resolution_m": [1, 1],
              "modified": "2025-01-01T12:00:00Z"}  # fmt: skip
    script = Script(ok(answer, 201))
    client, _ = make(script)
    assert client.upload_dem(dem, name="terrain.asc").name == "terrain.asc"
    body = script.requests[0].content
    assert b'name="file"; filename="hill.asc"' in body and b"ncols 2\nnrows 2\n..." in body
    assert b'name="name"\r\n\r\nterrain.asc' in body
    with pytest.raises(FileNotFoundError, match=r"^path:"):
        client.upload_dem(tmp_path / "absent.tif")


# -- waiting ------------------------------------------------------------------------------------
class FakeTime:
    def __init__(self) -> None:
        self.now = 0.0
        self.sleeps: list[float] = []

    def clock(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        self.sleeps.append(s)
        self.now += s


def waiting_client(*docs: dict[str, Any]) -> tuple[Client, FakeTime, Script]:
    t = FakeTime()
    script = Script(*[ok(d) for d in docs])
    client = Client(
        "http://planner.test", KEY, transport=httpx.MockTransport(script),
        sleep=t.sleep, clock=t.clock,
    )  # fmt: skip
    return client, t, script


def test_wait_backs_off_while_nothing_changes_and_reports_every_poll() -> None:
    docs = [status_doc("accepted", 0), *[status_doc("running", 10)] * 3, status_doc("running", 50),
            status_doc("successful", 100)]  # fmt: skip
    client, t, _ = waiting_client(*docs)
    seen: list[tuple[str, int]] = []
    final = client.wait(
        MID, timeout=60, poll_interval=1.0, max_interval=3.0, backoff=2.0,
        progress=lambda s: seen.append((s.status, s.progress)),
    )  # fmt: skip
    assert final.status == "successful" and final.done
    assert seen == [(d["status"], d["progress"]) for d in docs]
    assert t.sleeps == [1.0, 1.0, 2.0, 3.0, 1.0]  # grows 1, 2, capped at 3; a change resets it


def test_wait_asks_the_service_to_hold_each_poll_and_sleeps_only_when_it_did_not() -> None:
    held = {"Preference-Applied": "wait=10"}
    t = FakeTime()
    script = Script(
        ok(status_doc("running", 10), headers=held),
        ok(status_doc("running", 10), headers=held),  # its wait ran out: no change
        ok(status_doc("running", 40)),  # a service that ignores the preference
        ok(status_doc("successful", 100), headers=held),
    )
    client = Client(
        "http://planner.test", KEY, transport=httpx.MockTransport(script),
        sleep=t.sleep, clock=t.clock, timeout=6.0,
    )  # fmt: skip
    final = client.wait(MID, timeout=60, poll_interval=0.25)
    assert final.status == "successful"
    # every poll asks for a wait below the client's own read timeout (6 s), ...
    assert [r.headers.get("Prefer") for r in script.requests] == ["wait=5"] * 4
    # ... and only the answer the service did not hold is followed by a sleep
    assert t.sleeps == [0.0, 0.0, 0.25]


def test_a_poll_never_asks_for_a_wait_past_the_deadline() -> None:
    waiter = _core.Waiter(timeout=60.0, poll_interval=1.0, max_interval=5.0, backoff=1.5)
    assert waiter.ask(remaining=100.0, read_timeout=30.0) == _core.LONG_POLL_S
    assert waiter.ask(remaining=3.7, read_timeout=30.0) == 3
    assert waiter.ask(remaining=100.0, read_timeout=1.5) == 0  # no room under the timeout
    assert waiter.ask(remaining=100.0, read_timeout=None) == _core.LONG_POLL_S
    assert waiter.ask(remaining=0.5, read_timeout=None) == 0
    assert _core.wait_call(MID, 0).headers is None
    assert _core.preferences("wait=10 , respond-async;x=1") == {"wait", "respond-async"}


def test_wait_raises_mission_failed_with_the_reason() -> None:
    reason = "uav2: dem.path: no DEM named 'fragile.asc'"
    client, _, _ = waiting_client(status_doc("running", 5), status_doc("failed", 40, reason))
    with pytest.raises(MissionFailed) as info:
        client.wait(MID, poll_interval=0.1)
    assert info.value.reason == reason and info.value.mission_id == MID
    assert info.value.status is not None and info.value.status.progress == 40


def test_wait_raises_dismissed() -> None:
    client, _, _ = waiting_client(status_doc("dismissed", 0))
    with pytest.raises(Dismissed) as info:
        client.wait(MID)
    assert info.value.mission_id == MID


def test_wait_gives_up_at_the_deadline_without_sleeping_past_it() -> None:
    client, t, script = waiting_client(*[status_doc("running", i) for i in range(1, 10)])
    with pytest.raises(WaitTimeout) as info:
        client.wait(MID, timeout=5.0, poll_interval=2.0)
    assert t.sleeps == [2.0, 2.0, 1.0] and len(script.requests) == 4
    assert isinstance(info.value, TimeoutError)
    assert info.value.status is not None and info.value.status.progress == 4
    assert str(info.value) == "the mission did not end within 5 s (still running, 4%)"


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"timeout": -1.0}, "timeout"),
        ({"poll_interval": 0.0}, "poll_interval"),
        ({"poll_interval": 5.0, "max_interval": 1.0}, "max_interval"),
        ({"backoff": 0.5}, "backoff"),
    ],
)
def test_wait_names_a_bad_parameter(kwargs: dict[str, Any], field: str) -> None:
    client, _, script = waiting_client(status_doc())
    with pytest.raises(ValueError, match=f"^{field}:"):
        client.wait(MID, **kwargs)
    assert script.requests == []


# -- asyncio ------------------------------------------------------------------------------------
def test_the_async_client_retries_and_waits_the_same_way() -> None:
    script = Script(
        httpx.ReadTimeout("t"), ok(status_doc("accepted"), 202),  # submit, keyed
        error(503, "down"), ok(status_doc("running", 20)), ok(status_doc("successful", 100)),
    )  # fmt: skip
    sleeps: list[float] = []
    seen: list[int] = []

    async def asleep(s: float) -> None:
        sleeps.append(s)

    async def progress(st: Any) -> None:
        seen.append(st.progress)

    async def go() -> tuple[str, str]:
        async with AsyncClient(
            "http://planner.test", KEY, retry=NO_JITTER,
            transport=httpx.MockTransport(script), sleep=asleep,
        ) as c:  # fmt: skip
            st = await c.submit(paper_doc(), idempotency_key="k-async")
            final = await c.wait(st.id, poll_interval=0.25, progress=progress)
            return st.status, final.status

    assert asyncio.run(go()) == ("accepted", "successful")
    assert [r.method for r in script.requests] == ["POST", "POST", "GET", "GET", "GET"]
    assert script.requests[0].headers["idempotency-key"] == "k-async"
    assert script.requests[1].headers["idempotency-key"] == "k-async"
    assert sleeps == [0.5, 0.5, 0.25]  # submit retry, status retry, one poll interval
    assert seen == [20, 100]


def test_the_async_client_never_retries_an_unkeyed_post() -> None:
    script = Script(httpx.ReadTimeout("t"))

    async def go() -> None:
        async with AsyncClient(
            "http://planner.test", KEY, transport=httpx.MockTransport(script)
        ) as c:
            await c.submit(paper_doc())

    with pytest.raises(ServiceUnreachable):
        asyncio.run(go())
    assert len(script.requests) == 1


# -- the commands -------------------------------------------------------------------------------
@pytest.fixture
def fake_service(monkeypatch: pytest.MonkeyPatch) -> Callable[..., Script]:
    """Make the commands' clients talk to a Script; set UAVPLAN_URL and UAVPLAN_API_KEY."""
    monkeypatch.setenv("UAVPLAN_URL", "http://planner.test")
    monkeypatch.setenv("UAVPLAN_API_KEY", KEY)

    def install(*replies: Reply) -> Script:
        script = Script(*replies)
        factory = partial(Client, transport=httpx.MockTransport(script), retry=NO_JITTER)
        monkeypatch.setattr(client_cli, "Client", factory)
        return script

    return install


def test_submit_wait_and_write_the_plan(
    fake_service: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mission = tmp_path / "m.json"
    mission.write_text(json.dumps(paper_doc()))
    plan = {"type": "FeatureCollection", "features": []}
    script = fake_service(ok(status_doc("accepted"), 202), ok(status_doc("successful", 100)),
                          ok(plan))  # fmt: skip
    out = tmp_path / "plan.geojson"
    code = uavplan(["submit", str(mission), "-o", str(out), "--no-progress"])
    assert code == 0
    assert capsys.readouterr().out == f"{MID}\n"
    assert json.loads(out.read_text()) == plan
    assert [(r.method, r.url.path) for r in script.requests] == [
        ("POST", "/v1/missions"),
        ("GET", f"/v1/missions/{MID}"),
        ("GET", f"/v1/missions/{MID}/plan"),
    ]
    assert script.requests[0].headers["x-api-key"] == KEY
    assert "idempotency-key" in script.requests[0].headers  # the command always sends one


def test_the_commands_exit_codes(
    fake_service: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: Any
) -> None:
    fake_service(error(404, f"no mission {MID!r}"))
    assert uavplan(["status", MID]) == 2
    assert capsys.readouterr().err == f"uavplan status: error: no mission {MID!r} (HTTP 404)\n"

    fake_service(ok(status_doc("failed", 30, "uav1: boom")))
    assert uavplan(["fetch", MID, "--wait", "--no-progress"]) == 1
    assert capsys.readouterr().err == "uavplan fetch: the mission failed: uav1: boom\n"

    bad = tmp_path / "bad.json"
    bad.write_text("{nope")
    assert uavplan(["submit", str(bad)]) == 2
    assert "is not JSON (line 1, column 2" in capsys.readouterr().err

    monkeypatch.delenv("UAVPLAN_API_KEY")
    assert uavplan(["cancel", MID]) == 2
    assert "no API key: pass --api-key or set UAVPLAN_API_KEY" in capsys.readouterr().err


def test_status_prints_one_line_per_uav(
    fake_service: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = status_doc("running", 42)
    doc["uavs"][0]["best_cost"] = 1523004.2
    script = fake_service(ok(doc))
    assert uavplan(["status", MID, "--url", "http://other.test", "--api-key", "k" * 20]) == 0
    assert script.requests[0].url.host == "other.test"  # the flags win over the environment
    assert script.requests[0].headers["x-api-key"] == "k" * 20
    assert capsys.readouterr().out.splitlines() == [
        f"{MID}  m  running  42%",
        "  uav1         running    42/100  best 1.523e+06",
    ]


def test_replan_posts_the_request_to_the_missions_replan() -> None:
    from planner_core.model.mission import SphereThreat

    sam = SphereThreat(kind="sam", name="popup", center=(1.0, 2.0, 3.0), radius_m=500.0)
    script = Script(ok(status_doc("accepted"), 202))
    client, _ = make(script)
    st = client.replan(
        MID,
        1200.0,
        add_threats=[sam, {"kind": "radar", "name": "r9", "center": [0, 0, 0], "radius_m": 9}],
        remove_threats=["sam1"],
        positions={"uav1": (10.0, 20.0, 300.0)},
        idempotency_key="k-1",
    )
    assert st.status == "accepted"
    (req,) = script.requests
    assert (req.method, req.url.path) == ("POST", f"/v1/missions/{MID}/replan")
    assert req.headers["idempotency-key"] == "k-1"
    assert json.loads(req.content) == {
        "at_s": 1200.0,
        "add_threats": [
            {"kind": "sam", "name": "popup", "center": [1.0, 2.0, 3.0], "radius_m": 500.0},
            {"kind": "radar", "name": "r9", "center": [0, 0, 0], "radius_m": 9},
        ],
        "remove_threats": ["sam1"],
        "positions": {"uav1": [10.0, 20.0, 300.0]},
    }
    body = {"detail": "no plan: the mission is still being planned", "status": "running"}
    client, _ = make(Script(httpx.Response(409, json=body)))
    with pytest.raises(NotReady):
        client.replan(MID, 5.0)
