"""Faults on the real stack: a worker killed mid-job, Redis restarted twice, a running mission
cancelled, rq's job records expired; and no API key in any log after all that.

Everything here runs on a PRIVATE stack this module starts and breaks on
purpose: its own ``redis-server`` (AOF on, ``appendfsync always``) on a free
port, which the tests kill and restart on the same port and folder, its own
``uavplan serve`` and its own ``uavplan worker`` processes, which the tests
SIGKILL. The shared session stack of ``conftest.py`` is never touched.

The recovery settings are the service's own environment variables, set to
what a deployment that wants fast recovery would set:

- ``UAVPLAN_JOB_MONITORING_INTERVAL_S=1``: a running job's heartbeat every second;
- ``UAVPLAN_JOB_HEARTBEAT_GRACE_S=6``: a job whose heartbeat is 6 s late is abandoned
  (rq's own grace is 60 s: it made recovery take a minute and a half);
- ``UAVPLAN_MAINTENANCE_INTERVAL_S=2`` with ``UAVPLAN_WORKER_TTL_S=20`` (the
  lowest accepted; an idle worker wakes every ``20 - 15 = 5`` s to clean rq's
  registries, which is when it finds the abandoned job);
- ``UAVPLAN_HEARTBEAT_STALE_S=3``: the status calls a job silent this long ``stalled``.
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
import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from redis import Redis
from redis.exceptions import RedisError
from rq.job import Job
from rq.serializers import JSONSerializer

from planner_core.model.mission import STALL_ITERATIONS
from tests.processes import free_port, redis_answers, wait_until
from tests.processes import stop as stop_process

#: The default stall window: longer runs are stopped early by a guide-seeded refinement.

pytestmark = [pytest.mark.service, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
KEY = "faults-test-key-5d2c9e1f7a"
#: The recovery settings this module's stack runs with (see the module docstring).
RECOVERY = {
    "UAVPLAN_JOB_MONITORING_INTERVAL_S": "1",
    "UAVPLAN_JOB_HEARTBEAT_GRACE_S": "6",
    "UAVPLAN_MAINTENANCE_INTERVAL_S": "2",
    "UAVPLAN_WORKER_TTL_S": "20",
    "UAVPLAN_HEARTBEAT_STALE_S": "3",
    "UAVPLAN_JOB_RETRIES": "2",
    "UAVPLAN_JOB_TIMEOUT_S": "120",
}
#: Recovery bound for a killed worker with these settings, in seconds from the kill:
#: last heartbeat <= 1 s before it, + 1 s interval + 6 s grace = abandoned, found by
#: the next registry cleanup <= 5 s later, then the job runs again (a few seconds),
#: then coordination. 40 s leaves a wide margin for a loaded 2-core machine.
RECOVERY_BOUND_S = 40.0


def children(pid: int) -> list[int]:
    """The child processes of ``pid`` (Linux ``/proc``)."""
    out: list[int] = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        with contextlib.suppress(OSError):
            out += [int(c) for c in (task / "children").read_text().split()]
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


class RestartableRedis:
    """A private ``redis-server`` on a fixed port and folder that tests can kill and restart."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.port = free_port()
        self.url = f"redis://127.0.0.1:{self.port}/0"
        self.proc: subprocess.Popen[bytes] | None = None
        self.starts = 0

    def start(self) -> None:
        exe = shutil.which("redis-server")
        assert exe is not None
        self.starts += 1
        with (self.folder / f"redis-{self.starts}.log").open("wb") as log:
            self.proc = subprocess.Popen(
                [exe, "--port", str(self.port), "--bind", "127.0.0.1", "--save", "",
                 "--appendonly", "yes", "--appendfsync", "always", "--dir", str(self.folder),
                 "--maxmemory-policy", "noeviction"],
                stdout=log, stderr=subprocess.STDOUT,
            )  # fmt: skip
        proc = self.proc
        wait_until(lambda: proc.poll() is not None or redis_answers(self.url), 15, "redis-server")
        if proc.poll() is not None:
            pytest.fail(f"redis-server exited: {self.log()}")

    def kill(self, sig: signal.Signals = signal.SIGKILL) -> None:
        assert self.proc is not None
        self.proc.send_signal(sig)
        self.proc.wait(timeout=15)

    def stop(self) -> None:
        if self.proc is not None:
            stop_process(self.proc)

    def log(self) -> str:
        return "\n".join(p.read_text(errors="replace") for p in sorted(self.folder.glob("*.log")))


class FaultStack:
    """A private API and workers on a :class:`RestartableRedis`; workers can be added and killed."""

    def __init__(self, folder: Path, redis: RestartableRedis, extra: dict[str, str]) -> None:
        self.folder = folder
        self.redis_server = redis
        self.port = free_port()
        self.base_url = f"http://127.0.0.1:{self.port}"
        self.dem_dir = folder / "dems"
        self.dem_dir.mkdir(exist_ok=True)
        self.env = {
            **os.environ,
            "REDIS_URL": redis.url,
            "UAVPLAN_API_KEYS": KEY,
            "UAVPLAN_DEM_DIR": str(self.dem_dir),
            "UAVPLAN_QUEUE_NAME": f"faults-{uuid.uuid4().hex[:8]}",
            **RECOVERY,
            **extra,
        }
        self.env.pop("UAVPLAN_API_KEYS_FILE", None)
        self.procs: dict[str, subprocess.Popen[bytes]] = {}
        self.logs: dict[str, Path] = {}
        self.killed: set[str] = set()  # processes a test killed on purpose

    def workers_alive(self) -> bool:
        """Whether every worker no test killed on purpose still runs."""
        return all(
            p.poll() is None for n, p in self.procs.items() if n != "api" and n not in self.killed
        )

    def _spawn(self, name: str, args: list[str]) -> subprocess.Popen[bytes]:
        self.logs[name] = self.folder / f"{name}.log"
        with self.logs[name].open("ab") as log:
            proc = subprocess.Popen(
                [sys.executable, "-m", "planner_core", *args],
                env=self.env, cwd=self.folder, stdout=log, stderr=subprocess.STDOUT,
            )  # fmt: skip
        self.procs[name] = proc
        return proc

    def start(self, *workers: str) -> None:
        """Start the API and ``uavplan worker --name NAME`` for each name; wait until all are up."""
        self._spawn(
            "api", ["serve", "--host", "127.0.0.1", "--port", str(self.port), "--no-access-log"]
        )
        for name in workers:
            self._spawn(name, ["worker", "--name", f"{name}-{self.port}"])
        redis = self.redis()

        def up() -> bool:
            dead = [n for n in ("api", *workers) if self.procs[n].poll() is not None]
            if dead:
                pytest.fail(f"{dead} exited at start:\n{self.log_tail()}")
            try:
                if httpx.get(f"{self.base_url}/healthz", timeout=2).status_code != 200:
                    return False
                return all(redis.exists(f"rq:worker:{n}-{self.port}") for n in workers)
            except (httpx.HTTPError, RedisError):
                return False

        wait_until(up, 60, f"the API and workers {workers} to be up", every=0.2)

    def start_worker(self, name: str, wait: bool = True) -> None:
        """Start one more worker; with ``wait``, return once it is registered."""
        self._spawn(name, ["worker", "--name", f"{name}-{self.port}"])
        if not wait:
            return
        redis = self.redis()

        def registered() -> bool:
            if self.procs[name].poll() is not None:
                pytest.fail(f"worker {name} exited:\n{self.log_tail()}")
            with contextlib.suppress(RedisError):
                return bool(redis.exists(f"rq:worker:{name}-{self.port}"))
            return False

        wait_until(registered, 60, f"worker {name} to register", every=0.2)

    def client(self, key: str = KEY) -> httpx.Client:
        return httpx.Client(base_url=self.base_url, headers={"X-API-Key": key}, timeout=30)

    def redis(self) -> Redis:
        return Redis.from_url(self.redis_server.url, socket_connect_timeout=2, socket_timeout=5)

    def wait(
        self, client: httpx.Client, mission_id: str, statuses: set[str], timeout: float
    ) -> dict[str, Any]:
        def check() -> dict[str, Any] | None:
            r = client.get(f"/v1/missions/{mission_id}")
            assert r.status_code == 200, r.text
            body = r.json()
            return body if body["status"] in statuses else None

        return wait_until(check, timeout, f"mission {mission_id} to be {statuses}", every=0.2)

    def log_tail(self, lines: int = 30) -> str:
        out = []
        for name, path in self.logs.items():
            text = path.read_text(errors="replace").splitlines()[-lines:]
            out.append(f"--- {name} ---\n" + "\n".join(text))
        return "\n".join(out)

    def all_logs(self) -> str:
        return "\n".join(p.read_text(errors="replace") for p in self.logs.values())

    def stop(self) -> None:
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        for proc in self.procs.values():
            stop_process(proc)


@pytest.fixture(scope="module")
def redis_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[RestartableRedis]:
    if shutil.which("redis-server") is None:
        pytest.skip("redis-server is not installed")
    server = RestartableRedis(tmp_path_factory.mktemp("faults-redis"))
    server.start()
    try:
        yield server
    finally:
        server.stop()


@pytest.fixture(scope="module")
def fault_stack(
    redis_server: RestartableRedis, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[FaultStack]:
    st = FaultStack(tmp_path_factory.mktemp("faults"), redis_server, {})
    try:
        st.start("w1", "w2")
        yield st
    finally:
        st.stop()


def test_the_shipped_settings_bound_recovery_and_the_worker_applies_them(
    redis_server: RestartableRedis,
) -> None:
    """Hand-computed: with the shipped defaults a killed worker's job is found abandoned at
    most ``interval + grace + cleanup period`` = 5 + 15 + max(10, 20 - 15) = 30 s after
    its last heartbeat (before: 5 + 60 + max(30, 35 - 15) = 95 s, the ~90 s measured by
    hand; rq's defaults: 30 + 60 + 600 s), and the status says ``stalled`` (15 s) first."""
    from jobs.settings import Settings
    from worker.planning_worker import build_worker

    d = {name: f.default for name, f in Settings.model_fields.items()}
    wake = d["worker_ttl_s"] - 15  # an idle worker's dequeue timeout: when it can clean
    found = d["job_monitoring_interval_s"] + d["job_heartbeat_grace_s"]
    assert found + max(d["maintenance_interval_s"], wake) == 30
    assert d["heartbeat_stale_s"] == 15 < found
    worker = build_worker(
        Settings(redis_url=redis_server.url, job_heartbeat_grace_s=7, job_monitoring_interval_s=2)
    )
    job = Job.create(
        "worker.jobs.coordinate_job",
        args=["x"],
        timeout=900,
        connection=Redis.from_url(redis_server.url),
        serializer=JSONSerializer,
    )
    # the started-job registry's expiry, renewed at each heartbeat (rq's own: 2 + 60)
    assert worker.get_heartbeat_ttl(job) == 2 + 7
    assert worker.get_heartbeat_ttl(job, working_time=899.5) == 0 + 7  # 0.5 s of time left


def paper_doc(n_uavs: int, iterations: int, population: int = 20) -> dict[str, Any]:
    """The paper's mission with its first ``n_uavs`` UAVs (about 1 s per 1000 iterations each)."""
    doc = json.loads((REPO / "examples" / "paper-3uav.json").read_text())
    doc["uavs"] = doc["uavs"][:n_uavs]
    doc["planner"].update(population=population, iterations=iterations)
    if iterations > STALL_ITERATIONS:  # jobs that must run every iteration: the paper's
        doc["planner"]["encoding"] = "axis"  # encoding (the guide refinement stops at a stall)
    return doc


def small_doc(name: str) -> dict[str, Any]:
    from service.examples import EXAMPLE_MISSION

    return dict(copy.deepcopy(EXAMPLE_MISSION), name=name)


def rq_job(st: FaultStack, job_id: str) -> Job:
    return Job.fetch(job_id, connection=st.redis(), serializer=JSONSerializer)


def horse_of(st: FaultStack, job_id: str) -> tuple[str, int, int]:
    """(process name, worker pid, work-horse pid) of the worker running ``job_id``."""

    def found() -> tuple[str, int, int] | None:
        worker = rq_job(st, job_id).worker_name
        for name, proc in st.procs.items():
            if worker == f"{name}-{st.port}" and proc.poll() is None:
                horses = children(proc.pid)
                if horses:
                    return name, proc.pid, horses[0]
        return None

    return wait_until(found, 20, f"the work-horse of {job_id}")


def print_figure(text: str) -> None:
    """Measured figures go to the terminal (``pytest -s``) and the test report."""
    print(f"\n[faults] {text}")


def test_a_killed_worker_s_job_is_retried_and_the_mission_succeeds(fault_stack: FaultStack) -> None:
    """SIGKILL the worker and its horse mid-job; start another; the mission still succeeds.

    Bound: ``successful`` within RECOVERY_BOUND_S of the kill. While the dead
    execution is not yet found abandoned, the status must not say it makes
    progress: later than ``HEARTBEAT_STALE_S`` (+ 1.5 s for polling) after the
    kill it is ``stalled``, its iteration frozen, the mission not ``running``.
    """
    st = fault_stack
    stale = float(RECOVERY["UAVPLAN_HEARTBEAT_STALE_S"])
    doc = paper_doc(n_uavs=1, iterations=4000)
    with st.client() as c:
        r = c.post("/v1/missions", json=doc)
        assert r.status_code == 202, r.text
        mid = r.json()["id"]
        job_id = f"uavplan-{mid}-plan-0"

        def busy() -> dict[str, Any] | None:
            body = c.get(f"/v1/missions/{mid}").json()
            return body if body["uavs"][0]["iteration"] >= 500 else None

        before = wait_until(busy, 30, "the UAV job to make progress")
        name, worker_pid, horse_pid = horse_of(st, job_id)
        st.killed.add(name)
        os.kill(worker_pid, signal.SIGKILL)  # the worker first: it must not see its horse die
        os.kill(horse_pid, signal.SIGKILL)
        t_kill = time.monotonic()
        st.procs[name].wait(timeout=10)
        wait_until(lambda: not alive(horse_pid), 10, "the horse to die")
        started_dead = before["uavs"][0]["started"]
        # "start another worker", without waiting for it: on a loaded machine a worker takes
        # longer to start than rq takes to find the dead job, and the polls must see that
        st.start_worker(f"{name}b", wait=False)

        timeline: list[tuple[float, dict[str, Any]]] = []

        def done() -> dict[str, Any] | None:
            body = c.get(f"/v1/missions/{mid}").json()
            timeline.append((time.monotonic() - t_kill, body))
            return body if body["status"] in ("successful", "failed") else None

        final = wait_until(done, RECOVERY_BOUND_S, "the mission to recover", every=0.2)
    t_done = timeline[-1][0]
    assert final["status"] == "successful", (final, st.log_tail())
    uav = final["uavs"][0]
    assert (uav["status"], uav["iteration"], uav["iterations"]) == ("successful", 4000, 4000)

    # The dead execution is what the status shows until rq requeues the job (the UAV
    # is "accepted" again) or another worker starts it (a new start time).
    def retried(b: dict[str, Any]) -> bool:
        u = b["uavs"][0]
        return u["started"] != started_dead or u["status"] in ("accepted", "successful")

    t_retry = next(t for t, b in timeline if retried(b))
    dead = [(t, b) for t, b in timeline if t < t_retry]
    late = [(t, b) for t, b in dead if t > stale + 1.5]
    assert late, f"retried before it could be seen stalled: {[(t, b['uavs']) for t, b in dead]}"
    frozen = {b["uavs"][0]["iteration"] for _, b in late}
    assert len(frozen) == 1, f"a dead job's iteration moved: {sorted(frozen)}"
    for _, b in late:
        assert b["uavs"][0]["status"] == "stalled", b
        assert "no heartbeat" in b["uavs"][0]["message"]
        assert b["status"] == "accepted", b  # not "running": nothing runs
        assert b["message"].startswith("uav1: no heartbeat"), b
    t_stalled = next(t for t, b in timeline if b["uavs"][0]["status"] == "stalled")
    job = rq_job(st, job_id)
    assert job.retries_left == int(RECOVERY["UAVPLAN_JOB_RETRIES"]) - 1  # one retry spent
    assert job.worker_name != f"{name}-{st.port}"
    print_figure(
        f"killed worker: stalled after {t_stalled:.1f} s, retried after {t_retry:.1f} s, "
        f"mission successful after {t_done:.1f} s (bound {RECOVERY_BOUND_S:.0f} s)"
    )
    with st.client() as c:
        r = c.get(f"/v1/missions/{mid}/plan")
        assert r.status_code == 200
        plan = r.json()
        routes = [f for f in plan["features"] if f["properties"]["kind"] == "route"]
        assert [f["properties"]["uav_id"] for f in routes] == ["uav1"]
        assert len(routes[0]["geometry"]["coordinates"]) == doc["planner"]["waypoints"] + 2


def _check_redis_down_answers(c: httpx.Client, mission_id: str) -> float:
    """While Redis is down every route that needs it answers 503 with a clear message, fast.

    Returns the slowest answer's time (the bound is 5 s: no hang).
    """
    other = uuid.uuid4().hex
    calls = [
        ("GET", f"/v1/missions/{mission_id}", None),
        ("GET", "/v1/missions", None),
        ("GET", f"/v1/missions/{mission_id}/plan", None),
        ("GET", f"/v1/missions/{mission_id}/qgc/uav1.plan", None),
        ("GET", f"/v1/missions/{mission_id}/plan.png", None),
        ("DELETE", f"/v1/missions/{other}", None),
        ("POST", "/v1/missions", small_doc("while-redis-is-down")),
    ]
    slowest = 0.0
    for method, url, body in calls:
        t0 = time.monotonic()
        r = c.request(method, url, json=body, timeout=10)
        took = time.monotonic() - t0
        slowest = max(slowest, took)
        assert r.status_code == 503, (method, url, r.status_code, r.text)
        assert r.json() == {"detail": "the job store (Redis) is unreachable; try again shortly"}
        assert r.headers["retry-after"] == "5"
        assert took < 5.0, (method, url, took)
    r = c.get("/readyz")
    assert r.status_code == 503 and r.json()["redis"] == "unreachable"
    assert "Redis is unreachable" in r.json()["reasons"][0]
    assert c.get("/healthz").status_code == 200  # the process itself is fine
    return slowest


def _final(st: FaultStack, c: httpx.Client, ids: list[str], timeout: float) -> list[dict[str, Any]]:
    out = []
    for mid in ids:
        body = st.wait(c, mid, {"successful", "failed"}, timeout=timeout)
        assert body["status"] == "successful" or body["message"], body  # failed: with a reason
        out.append(body)
    return out


def test_redis_killed_between_submit_and_completion(fault_stack: FaultStack) -> None:
    """SIGKILL Redis right after four missions were accepted; restart it (same port and folder).

    With AOF and ``appendfsync always`` nothing acknowledged is lost: every
    mission is still listed and finishes; both workers outlive the outage.
    Bound: all four final within 60 s of the restart.
    """
    st = fault_stack
    with st.client() as c:
        ids = []
        for i in range(4):
            doc = small_doc(f"before-restart-{i}")
            doc["planner"]["iterations"] = 2000  # about half a second a UAV
            r = c.post("/v1/missions", json=doc)
            assert r.status_code == 202, r.text
            ids.append(r.json()["id"])
        pending = [c.get(f"/v1/missions/{m}").json()["status"] for m in ids]
        st.redis_server.kill(signal.SIGKILL)
        assert {"accepted", "running"} & set(pending), pending  # killed before completion
        t_down = time.monotonic()
        slowest = _check_redis_down_answers(c, ids[0])
        time.sleep(max(0.0, 3.0 - (time.monotonic() - t_down)))
        st.redis_server.start()
        t_up = time.monotonic()
        finals = _final(st, c, ids, timeout=60)
        t_done = time.monotonic() - t_up
        listed = {m["id"] for m in c.get("/v1/missions", params={"limit": 100}).json()["missions"]}
    assert set(ids) <= listed
    assert [f["status"] for f in finals] == ["successful"] * 4, finals
    assert st.workers_alive(), st.log_tail()
    print_figure(
        f"Redis SIGKILLed after submit: slowest 503 {slowest:.2f} s, 4/4 missions successful "
        f"{t_done:.1f} s after the restart, 0 lost"
    )


def test_redis_stopped_while_jobs_run(fault_stack: FaultStack) -> None:
    """SIGTERM Redis while two UAV jobs run; restart it; the mission finishes within 60 s.

    The horses plan on (progress that cannot be saved is skipped), the workers
    keep their heartbeats trying, and everything resumes when Redis is back.
    """
    st = fault_stack
    with st.client() as c:
        r = c.post("/v1/missions", json=paper_doc(n_uavs=2, iterations=3000))
        assert r.status_code == 202, r.text
        mid = r.json()["id"]

        def both_running() -> bool:
            uavs = c.get(f"/v1/missions/{mid}").json()["uavs"]
            return all(u["status"] == "running" and u["iteration"] > 0 for u in uavs)

        wait_until(both_running, 30, "both UAV jobs to run")
        st.redis_server.kill(signal.SIGTERM)
        slowest = _check_redis_down_answers(c, mid)
        time.sleep(2.0)
        st.redis_server.start()
        t_up = time.monotonic()
        (final,) = _final(st, c, [mid], timeout=60)
        t_done = time.monotonic() - t_up
        assert final["status"] == "successful", (final, st.log_tail())
        assert c.get(f"/v1/missions/{mid}/plan").status_code == 200
    assert st.workers_alive(), st.log_tail()
    assert "found an unhandled exception" not in st.all_logs()
    print_figure(
        f"Redis SIGTERMed mid-job: slowest 503 {slowest:.2f} s, mission successful "
        f"{t_done:.1f} s after the restart"
    )


def test_delete_stops_the_horse_and_frees_the_worker(fault_stack: FaultStack) -> None:
    """DELETE a running mission: its work-horse is gone and its worker idle within 5 s."""
    st = fault_stack
    with st.client() as c:
        mid = c.post("/v1/missions", json=paper_doc(n_uavs=1, iterations=15000)).json()["id"]
        job_id = f"uavplan-{mid}-plan-0"
        wait_until(
            lambda: c.get(f"/v1/missions/{mid}").json()["uavs"][0]["iteration"] > 0,
            30,
            "the UAV job to run",
        )
        name, _, horse_pid = horse_of(st, job_id)
        t0 = time.monotonic()
        r = c.delete(f"/v1/missions/{mid}")
        assert r.status_code == 200 and r.json()["status"] == "dismissed"
        wait_until(lambda: not alive(horse_pid), 5, "the work-horse to stop", every=0.05)
        t_horse = time.monotonic() - t0
        worker_key = f"rq:worker:{name}-{st.port}"
        redis = st.redis()
        wait_until(lambda: redis.hget(worker_key, "state") == b"idle", 5, "the worker to be idle")
        t_idle = time.monotonic() - t0
        job = rq_job(st, job_id)  # killed by rq's stop command, or gave up at its own check
        assert job.get_status() == "stopped" or job.meta.get("stopped") is True, job.meta
        # The freed worker takes new work at once.
        other = c.post("/v1/missions", json=small_doc("after-cancel")).json()["id"]
        assert st.wait(c, other, {"successful", "failed"}, timeout=30)["status"] == "successful"
    print_figure(f"DELETE: horse gone after {t_horse:.2f} s, worker idle after {t_idle:.2f} s")


def test_plans_outlive_rq_s_result_ttl(
    fault_stack: FaultStack, tmp_path_factory: pytest.TempPathFactory
) -> None:
    """With ``UAVPLAN_RESULT_TTL_S=2`` rq drops the job records; status and plan stay."""
    folder = tmp_path_factory.mktemp("retention")
    st = FaultStack(folder, fault_stack.redis_server, {"UAVPLAN_RESULT_TTL_S": "2"})
    try:
        st.start("wr")
        with st.client() as c:
            mid = c.post("/v1/missions", json=small_doc("kept")).json()["id"]
            first = st.wait(c, mid, {"successful"}, timeout=30)
            plan = c.get(f"/v1/missions/{mid}/plan").content
            redis = st.redis()
            jobs = [f"rq:job:uavplan-{mid}-plan-0", f"rq:job:uavplan-{mid}-coordinate"]
            wait_until(lambda: not redis.exists(*jobs), 15, "rq to drop the job records")
            assert not redis.keys(f"rq:results:uavplan-{mid}-*")
            later = c.get(f"/v1/missions/{mid}").json()
            assert later["status"] == "successful" and later["progress"] == 100
            assert [u["status"] for u in later["uavs"]] == ["successful", "successful"]
            assert later["finished"] == first["finished"]
            r = c.get(f"/v1/missions/{mid}/plan")
            assert r.status_code == 200 and r.content == plan
            assert c.get(f"/v1/missions/{mid}/qgc/uav2.plan").status_code == 200
            assert c.get(f"/v1/missions/{mid}/plan.png").status_code == 200
    finally:
        st.stop()


def test_the_key_is_in_no_log_even_after_the_faults(fault_stack: FaultStack) -> None:
    """The API's and every worker's output, Redis outages and tracebacks included."""
    with fault_stack.client(key="wrong-key-93a1c7e2b5d40f") as c:
        assert c.get("/v1/missions").status_code == 401
    text = fault_stack.all_logs() + fault_stack.redis_server.log()
    assert "Application startup complete" in text and "Listening on" in text
    assert KEY not in text and "wrong-key-93a1c7e2b5d40f" not in text
