"""Every state of Redis the API can meet gives a 503 with a message, never a 500.

Each test starts its own ``redis-server`` (a free port, a temporary folder), drives it
into one state for real, and calls the app (``create_app`` over that Redis, through
Starlette's test client, server errors answered rather than raised):

- unreachable: the server is stopped;
- timeout: ``CLIENT PAUSE`` holds every command longer than ``UAVPLAN_REDIS_TIMEOUT_S``;
- ``OOM``: ``CONFIG SET maxmemory 1`` under ``noeviction``;
- ``MISCONF``: a ``BGSAVE`` into a folder that was deleted, with
  ``stop-writes-on-bgsave-error yes`` (the state of the issue's 500);
- ``READONLY``: ``REPLICAOF`` a port where no master listens;
- ``LOADING``: a restart over an RDB file of 10,000 keys loaded with ``key-load-delay``;
- ``NOAUTH``: a Redis with a password the service does not send.

Each state's 503 names it (``detail``) and carries ``Retry-After``; the OGC route
answers the same as problem JSON.
"""

from __future__ import annotations

import shutil
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient
from redis import Redis
from redis.exceptions import BusyLoadingError, RedisError

from jobs.settings import Settings
from service.app import create_app
from service.examples import EXAMPLE_MISSION
from tests.processes import free_port

pytestmark = pytest.mark.service

KEY = "redis-states-test-key-0c41"
HEADERS = {"X-API-Key": KEY}


class RedisServer:
    """A private ``redis-server`` this test drives into one state."""

    def __init__(self, folder: Path, *extra: str, password: str | None = None) -> None:
        exe = shutil.which("redis-server")
        if exe is None:
            pytest.skip("redis-server is not installed")
        self.exe = exe
        self.folder = folder
        self.port = free_port()
        self.extra = (*extra, "--requirepass", password) if password else extra
        self.password = password
        self.proc: subprocess.Popen[bytes] | None = None

    @property
    def url(self) -> str:
        return f"redis://127.0.0.1:{self.port}/0"

    def start(self, *more: str, wait_ready: bool = True) -> None:
        args = [self.exe, "--port", str(self.port), "--bind", "127.0.0.1", "--dir",
                str(self.folder), "--appendonly", "no", "--maxmemory-policy", "noeviction",
                *self.extra, *more]  # fmt: skip
        with (self.folder / "redis.log").open("ab") as log:
            self.proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 10
        while True:
            try:
                with Redis.from_url(self.url, socket_timeout=1, password=self.password) as r:
                    r.ping()
                return
            except BusyLoadingError:
                if not wait_ready:
                    return
            except RedisError:
                pass
            if self.proc.poll() is not None:
                pytest.fail(f"redis-server exited: {(self.folder / 'redis.log').read_text()}")
            if time.monotonic() > deadline:
                pytest.fail("redis-server did not answer within 10 s")
            time.sleep(0.02)

    def client(self, **kw: Any) -> Redis:
        return Redis.from_url(self.url, socket_timeout=5, **kw)

    def kill(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGKILL)
            self.proc.wait(timeout=10)


@pytest.fixture
def server(tmp_path: Path) -> Iterator[RedisServer]:
    s = RedisServer(tmp_path, "--save", "3600 1", "--enable-protected-configs", "yes")
    s.start()
    try:
        yield s
    finally:
        s.kill()


def app_client(url: str, tmp_path: Path, **settings: Any) -> TestClient:
    app = create_app(
        Settings(
            redis_url=url,
            api_keys=KEY,
            dem_dir=tmp_path / "dems",
            redis_timeout_s=0.5,
            **settings,
        )
    )
    return TestClient(app, raise_server_exceptions=False)


def submit(c: TestClient) -> Any:
    return c.post("/v1/missions", json=EXAMPLE_MISSION, headers=HEADERS)


def execute(c: TestClient) -> Any:
    return c.post(
        "/ogcapi/processes/plan-mission/execution",
        json={"inputs": {"mission": EXAMPLE_MISSION}},
        headers=HEADERS,
    )


def assert_503(r: Any, words: str, retry_after: int) -> None:
    assert r.status_code == 503, (r.status_code, r.text)
    assert words in r.json()["detail"], r.json()
    assert r.headers["retry-after"] == str(retry_after)


def test_a_healthy_redis_takes_the_submission(server: RedisServer, tmp_path: Path) -> None:
    """The baseline of every state below: the same request on the same setup succeeds."""
    with app_client(server.url, tmp_path) as c:
        r = submit(c)
        assert r.status_code == 202, r.text
        assert execute(c).status_code == 201


def test_unreachable(server: RedisServer, tmp_path: Path) -> None:
    server.kill()
    with app_client(server.url, tmp_path) as c:
        assert_503(submit(c), "is unreachable", 5)
        assert_503(c.get("/v1/missions", headers=HEADERS), "is unreachable", 5)
        r = execute(c)
        assert r.status_code == 503 and r.headers["content-type"] == "application/problem+json"
        assert "is unreachable" in r.json()["detail"]


def test_timeout(server: RedisServer, tmp_path: Path) -> None:
    with app_client(server.url, tmp_path) as c:
        assert c.get("/v1/missions", headers=HEADERS).status_code == 200
        with server.client() as admin:
            admin.execute_command("CLIENT", "PAUSE", 30000, "ALL")
        assert_503(c.get("/v1/missions", headers=HEADERS), "does not answer in time", 5)


def test_out_of_memory(server: RedisServer, tmp_path: Path) -> None:
    with server.client() as admin:
        admin.config_set("maxmemory", 1)
    with app_client(server.url, tmp_path) as c:
        assert_503(submit(c), "is full (maxmemory reached)", 30)
        assert c.get("/v1/missions", headers=HEADERS).status_code == 200  # reads still work


def test_misconf_cannot_persist(server: RedisServer, tmp_path: Path) -> None:
    gone = tmp_path / "gone"
    gone.mkdir()
    with server.client() as admin:
        admin.set("something", "to save")
        admin.config_set("dir", str(gone))
        gone.rmdir()
        admin.bgsave()
        deadline = time.monotonic() + 10
        while admin.info("persistence")["rdb_last_bgsave_status"] != "err":
            assert time.monotonic() < deadline, "BGSAVE did not fail"
            time.sleep(0.05)
        with pytest.raises(RedisError, match="MISCONF"):
            admin.set("x", "1")
    with app_client(server.url, tmp_path) as c:
        assert_503(submit(c), "cannot save its data to disk", 30)
        r = execute(c)
        assert r.status_code == 503, r.text
        assert "MISCONF" in r.json()["detail"] and r.headers["retry-after"] == "30"


def test_read_only_replica(server: RedisServer, tmp_path: Path) -> None:
    with server.client() as admin:
        admin.execute_command("REPLICAOF", "127.0.0.1", free_port())
    with app_client(server.url, tmp_path) as c:
        assert_503(submit(c), "is a read-only replica", 10)
        assert c.get("/v1/missions", headers=HEADERS).status_code == 200


def test_loading_after_a_restart(server: RedisServer, tmp_path: Path) -> None:
    with server.client() as admin:
        pipe = admin.pipeline(transaction=False)
        for i in range(10_000):
            pipe.set(f"filler:{i}", i)
        pipe.execute()
        admin.save()
    server.kill()
    # 10,000 keys at 1 ms each: about ten seconds of LOADING, answered every 1 KiB read
    server.start(
        "--key-load-delay", "1000", "--loading-process-events-interval-bytes", "1024",
        wait_ready=False,
    )  # fmt: skip
    with server.client() as probe, pytest.raises(BusyLoadingError):
        probe.ping()
    with app_client(server.url, tmp_path) as c:
        assert_503(c.get("/v1/missions", headers=HEADERS), "is loading its data", 5)
        assert_503(submit(c), "is loading its data", 5)


def test_wrong_credentials(tmp_path: Path) -> None:
    s = RedisServer(tmp_path, password="the-right-password")
    s.start()
    try:
        with app_client(s.url, tmp_path) as c:
            assert_503(submit(c), "refuses this service's credentials", 30)
        wrong = s.url.replace("redis://", "redis://:not-the-password@")
        with app_client(wrong, tmp_path) as c:
            assert_503(c.get("/v1/missions", headers=HEADERS), "refuses this service's", 30)
    finally:
        s.kill()
