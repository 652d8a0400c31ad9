"""The real stack for the service tests: Redis, two ``uavplan worker`` processes, ``uavplan serve``.

- Redis: ``UAVPLAN_TEST_REDIS_URL`` if it is set and answers (its database is
  flushed before and after), else a private ``redis-server`` on a free port
  (no RDB, AOF on, in a temporary folder), stopped at the end.
- Workers and API: subprocesses with the environment set, the API on a free
  port over real HTTP; the fixture waits until ``/readyz`` reports both
  workers, and stops everything at the end, also when a test fails.
"""

from __future__ import annotations

import contextlib
import copy
import json
import os
import shutil
import signal
import subprocess
import sys
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import httpx
import pytest
from redis import Redis
from redis.exceptions import RedisError

from planner_core.model.mission import STALL_ITERATIONS
from tests.processes import free_port, redis_answers, stop, wait_until

#: The default stall window: longer runs are stopped early by a guide-seeded refinement.

REPO = Path(__file__).resolve().parents[2]
CHRISTMAS_TIF = REPO / "data" / "dem" / "christmas-island" / "ChrismasTerrain.tif"

KEYS = {
    "alice": "alice-test-key-6c1b0d2e",
    "bob": "bob-test-key-94f7a3c1e5",
    "carol": "carol-test-key-2b8e40d7",
}
#: The limits the test stack runs with (small, so that tests can reach them).
LIMITS = {
    "UAVPLAN_MAX_UAVS": "8",
    "UAVPLAN_MAX_WORK": "400000",
    "UAVPLAN_MAX_BODY_BYTES": "262144",
    "UAVPLAN_MAX_DEM_BYTES": "4500000",
    "UAVPLAN_JOB_RETRIES": "1",
    "UAVPLAN_JOB_TIMEOUT_S": "120",
    # URL DEMs from the tests' own server on 127.0.0.1 (plain http, loopback), quick timeouts.
    "UAVPLAN_DEM_URL_ALLOW_HTTP": "true",
    "UAVPLAN_DEM_URL_ALLOW_LOOPBACK": "true",
    "UAVPLAN_DEM_URL_TIMEOUT_S": "1.5",
}


@pytest.fixture(scope="session")
def redis_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    url = os.environ.get("UAVPLAN_TEST_REDIS_URL", "")
    proc = None
    if not url or not redis_answers(url):
        exe = shutil.which("redis-server")
        if exe is None:
            pytest.skip("redis-server is not installed and UAVPLAN_TEST_REDIS_URL does not answer")
        folder = tmp_path_factory.mktemp("redis")
        port = free_port()
        log = (folder / "redis.log").open("wb")
        proc = subprocess.Popen(
            [exe, "--port", str(port), "--bind", "127.0.0.1", "--save", "", "--appendonly",
             "yes", "--dir", str(folder), "--maxmemory-policy", "noeviction"],
            stdout=log, stderr=subprocess.STDOUT,
        )  # fmt: skip
        url = f"redis://127.0.0.1:{port}/0"
        wait_until(lambda: proc.poll() is not None or redis_answers(url), 10, "redis-server")
        if proc.poll() is not None:
            pytest.fail(f"redis-server exited: {(folder / 'redis.log').read_text()}")
    r = Redis.from_url(url)
    r.flushdb()
    try:
        yield url
    finally:
        with contextlib.suppress(RedisError):
            r.flushdb()
        r.close()
        if proc is not None:
            stop(proc, grace=5.0)


@dataclass
class Stack:
    """The running service and what tests need to talk to it."""

    base_url: str
    redis_url: str
    dem_dir: Path
    queue_name: str
    env: dict[str, str]
    logs: dict[str, Path] = field(default_factory=dict)

    def dems_of(self, who: str = "alice") -> Path:
        """The DEM folder of ``who``'s key (``UAVPLAN_DEM_DIR/keys/<sha256 of the key>``)."""
        from service.auth import owner_of

        return self.dem_dir / "keys" / owner_of(KEYS[who])

    def take_dem(self, who: str, name: str) -> None:
        """Take ``who``'s DEM away at once, behind the API's back: its published name
        (:mod:`jobs.dem_blobs`) and its file (a mission planned after this finds no DEM)."""
        from jobs.dem_blobs import index_key
        from service.auth import owner_of

        with contextlib.closing(self.redis()) as r:
            assert r.hdel(index_key(owner_of(KEYS[who])), name) == 1
        (self.dems_of(who) / name).unlink()

    def client(
        self, who: str | None = "alice", headers: dict[str, str] | None = None
    ) -> httpx.Client:
        """An HTTP client sending the API key of ``who`` (none for None)."""
        sent = {"X-API-Key": KEYS[who]} if who else {}
        return httpx.Client(base_url=self.base_url, headers={**sent, **(headers or {})}, timeout=30)

    def redis(self) -> Redis:
        return Redis.from_url(self.redis_url)

    def wait(
        self, client: httpx.Client, mission_id: str, statuses: set[str], timeout: float = 60
    ) -> dict[str, Any]:
        """Poll the mission until its status is one of ``statuses``; return the status document."""

        def check() -> dict[str, Any] | None:
            r = client.get(f"/v1/missions/{mission_id}")
            assert r.status_code == 200, r.text
            body = r.json()
            return body if body["status"] in statuses else None

        return wait_until(check, timeout, f"mission {mission_id} to be {statuses}", every=0.1)

    def log_tail(self, lines: int = 40) -> str:
        out = []
        for name, path in self.logs.items():
            text = path.read_text(errors="replace").splitlines()[-lines:]
            out.append(f"--- {name} ---\n" + "\n".join(text))
        return "\n".join(out)


@pytest.fixture(scope="session")
def stack(redis_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    folder = tmp_path_factory.mktemp("stack")
    dem_dir = folder / "dems"
    dem_dir.mkdir()
    port = free_port()
    env = {
        **os.environ,
        "REDIS_URL": redis_url,
        "UAVPLAN_API_KEYS": ",".join(KEYS.values()),
        "UAVPLAN_DEM_DIR": str(dem_dir),
        "UAVPLAN_QUEUE_NAME": f"test-{uuid.uuid4().hex[:8]}",
        **LIMITS,
    }
    env.pop("UAVPLAN_API_KEYS_FILE", None)
    st = Stack(f"http://127.0.0.1:{port}", redis_url, dem_dir, env["UAVPLAN_QUEUE_NAME"], env)
    cli = [sys.executable, "-m", "planner_core"]
    commands = {
        "worker1": [*cli, "worker", "--name", f"w1-{port}"],
        "worker2": [*cli, "worker", "--name", f"w2-{port}"],
        "api": [*cli, "serve", "--host", "127.0.0.1", "--port", str(port), "--no-access-log"],
    }
    procs: dict[str, subprocess.Popen[bytes]] = {}
    try:
        for name, cmd in commands.items():
            st.logs[name] = folder / f"{name}.log"
            with st.logs[name].open("wb") as log:
                procs[name] = subprocess.Popen(
                    cmd, env=env, cwd=folder, stdout=log, stderr=subprocess.STDOUT
                )

        def ready() -> bool:
            dead = [n for n, p in procs.items() if p.poll() is not None]
            if dead:
                pytest.fail(f"{dead} exited at start:\n{st.log_tail()}")
            try:
                r = httpx.get(f"{st.base_url}/readyz", timeout=2)
            except httpx.HTTPError:
                return False
            return r.status_code == 200 and r.json()["workers"] >= 2

        wait_until(ready, 60, "the API and two workers to be ready", every=0.2)
        yield st
    finally:
        for proc in procs.values():  # all at once: a warm rq shutdown takes a few seconds
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        for proc in procs.values():
            stop(proc, grace=5.0)


# -- missions ------------------------------------------------------------------------------
def paper_mission(population: int = 10, iterations: int = 30) -> dict[str, Any]:
    """The paper's three-UAV mission (examples/paper-3uav.json) with a small budget."""
    doc = json.loads((REPO / "examples" / "paper-3uav.json").read_text())
    doc["planner"]["population"] = population
    doc["planner"]["iterations"] = iterations
    if iterations > STALL_ITERATIONS:  # jobs that must run every iteration: the paper's
        doc["planner"]["encoding"] = "axis"  # encoding (the guide refinement stops at a stall)
    return doc


def ascii_grid(
    n: int = 21, cell: float = 100.0, x0: float = 400000.0, y0: float = 5800000.0
) -> str:
    """An ESRI ASCII grid: a smooth 80 m hill in the middle of flat ground (UTM 33N metres)."""
    rows = []
    c = (n - 1) / 2
    for i in range(n):
        rows.append(
            " ".join(
                f"{80.0 * 2.718281828 ** (-((i - c) ** 2 + (j - c) ** 2) / 20.0):.2f}"
                for j in range(n)
            )
        )
    header = f"ncols {n}\nnrows {n}\nxllcorner {x0}\nyllcorner {y0}\ncellsize {cell}\n"
    return header + "NODATA_value -9999\n" + "\n".join(rows) + "\n"


def grid_mission(dem_name: str, iterations: int = 30, n_uavs: int = 3) -> dict[str, Any]:
    """A mission over :func:`ascii_grid` (UTM 33N, 2 km x 2 km) naming the DEM file."""

    def uav(i: int, s: tuple[float, float], g: tuple[float, float]) -> dict[str, Any]:
        return {
            "id": f"uav{i}",
            "start": [s[0], s[1], 200.0],
            "goal": [g[0], g[1], 200.0],
            "speed_mps": [20.0, 40.0],
            "max_range_m": 20000.0,
            "min_agl_m": 30.0,
            "max_pitch_deg": 30.0,
            "max_turn_deg": 60.0,
        }

    ends = [
        ((400100.0, 5800100.0), (401900.0, 5801900.0)),
        ((401900.0, 5800100.0), (400100.0, 5801900.0)),
        ((400100.0, 5801000.0), (401900.0, 5801000.0)),
    ]
    return {
        "name": f"over-{dem_name}",
        "crs": "EPSG:32633",
        "dem": {"kind": "file", "path": dem_name},
        "uavs": [uav(i + 1, s, g) for i, (s, g) in enumerate(ends[:n_uavs])],
        "planner": {
            "population": 10,
            "iterations": iterations,
            "waypoints": 10,
            "seed": 3,
            # jobs that must run every iteration: the paper's encoding (the guide
            # refinement stops at a stall)
            **({"encoding": "axis"} if iterations > STALL_ITERATIONS else {}),
        },
        "coordination": {"mode": "simultaneous_arrival"},
    }


@pytest.fixture
def small_doc() -> dict[str, Any]:
    from service.examples import EXAMPLE_MISSION

    return copy.deepcopy(EXAMPLE_MISSION)


@pytest.fixture
def build() -> SimpleNamespace:
    """The helpers above, for test modules (which cannot import this conftest by name)."""
    return SimpleNamespace(
        paper=paper_mission,
        ascii_grid=ascii_grid,
        grid_mission=grid_mission,
        wait_until=wait_until,
        keys=KEYS,
        christmas_tif=CHRISTMAS_TIF,
    )
