"""A Redis primary, a replica and three sentinels on loopback ports, and a failover drill.

Used by ``tests/service/test_sentinel_failover.py`` and ``benchmarks/bench_failover.py``:

- :class:`SentinelCluster` starts Debian's ``redis-server`` three ways (primary, replica,
  ``--sentinel``) in a temporary folder, each with a config file that the sentinels may
  rewrite, and can SIGKILL the primary and start it again (as a supervisor would; it
  comes back as a replica of the promoted one);
- :func:`start_service` starts ``uavplan serve`` and ``uavplan worker`` processes on it;
- :func:`drill` submits missions one after another (each with its own Idempotency-Key,
  a 503 retried with the same key), SIGKILLs the primary after ``kill_after`` of them
  were acknowledged, and records every answer with its time, when the sentinels
  promoted the replica and when the new primary had a replica in sync again.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
from redis import Redis
from redis.exceptions import RedisError

from tests.processes import free_port, poll, stop

MASTER = "uavplan"
KEY = "sentinel-test-key-5d2c1a7e9b"


def _redis(port: int) -> Redis:
    return Redis(host="127.0.0.1", port=port, socket_timeout=2, socket_connect_timeout=1)


@dataclass
class Node:
    """One redis-server process: its port, folder and command line."""

    name: str
    port: int
    folder: Path
    args: list[str]
    proc: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        log = (self.folder / f"{self.name}.log").open("ab")
        self.proc = subprocess.Popen(self.args, stdout=log, stderr=subprocess.STDOUT)

    def client(self) -> Redis:
        return _redis(self.port)

    def answers(self) -> bool:
        try:
            return bool(self.client().ping())
        except (RedisError, OSError):
            return False


class SentinelCluster:
    """A primary, a replica and three sentinels (quorum 2) monitoring them as ``uavplan``."""

    def __init__(self, folder: Path, down_after_ms: int = 1000) -> None:
        exe = shutil.which("redis-server")
        if exe is None:
            raise FileNotFoundError("redis-server is not installed (scripts/test installs it)")
        self.folder = folder
        self.nodes: dict[str, Node] = {}
        primary = free_port()
        for name, extra in (("primary", []), ("replica", ["--replicaof", "127.0.0.1", "0"])):
            port = primary if name == "primary" else free_port()
            if extra:
                extra[2] = str(primary)
            self.nodes[name] = self._node(exe, name, port, [
                "--bind", "127.0.0.1", "--save", "", "--appendonly", "yes",
                "--maxmemory-policy", "noeviction", *extra,
            ])  # fmt: skip
        self.sentinels: list[Node] = []
        for i in range(3):
            port = free_port()
            conf = folder / f"sentinel{i}.conf"
            conf.write_text(
                f"port {port}\nbind 127.0.0.1\ndir {folder}\n"
                f"sentinel monitor {MASTER} 127.0.0.1 {primary} 2\n"
                f"sentinel down-after-milliseconds {MASTER} {down_after_ms}\n"
                f"sentinel failover-timeout {MASTER} 10000\n"
                f"sentinel parallel-syncs {MASTER} 1\n"
            )
            self.sentinels.append(
                Node(f"sentinel{i}", port, folder, [exe, str(conf), "--sentinel"])
            )
        self.primary_name = "primary"

    def _node(self, exe: str, name: str, port: int, args: list[str]) -> Node:
        data = self.folder / name
        data.mkdir(parents=True, exist_ok=True)
        conf = data / "redis.conf"
        conf.write_text("")  # the sentinels rewrite it when they reconfigure the node
        return Node(
            name, port, data, [exe, str(conf), "--port", str(port), "--dir", str(data), *args]
        )

    @property
    def sentinel_hosts(self) -> str:
        """``REDIS_SENTINELS`` for the service."""
        return ",".join(f"127.0.0.1:{s.port}" for s in self.sentinels)

    def start(self, timeout: float = 60) -> None:
        for node in [*self.nodes.values(), *self.sentinels]:
            node.start()
        for node in [*self.nodes.values(), *self.sentinels]:
            poll(node.answers, timeout, f"{node.name} to answer")
        poll(lambda: self.in_sync(self.nodes["primary"]), timeout, "the replica to sync")

        def sentinels_ready() -> bool:
            for s in self.sentinels:
                info = s.client().sentinel_master(MASTER)
                if (
                    int(info.get("num-slaves", 0)) < 1
                    or int(info.get("num-other-sentinels", 0)) < 2
                ):
                    return False
            return True

        poll(sentinels_ready, timeout, "the sentinels to see the replica and each other", 0.2)

    def stop(self) -> None:
        for node in [*self.sentinels, *self.nodes.values()]:
            if node.proc is not None:
                stop(node.proc)

    def primary(self) -> Node:
        return self.nodes[self.primary_name]

    def master_port(self) -> int | None:
        """The primary's port as a majority of the sentinels that answer names it."""
        ports = []
        for s in self.sentinels:
            with contextlib.suppress(RedisError, OSError):
                ports.append(int(s.client().sentinel_get_master_addr_by_name(MASTER)[1]))
        if not ports:
            return None
        best = max(set(ports), key=ports.count)
        return best if ports.count(best) >= 2 else None

    @staticmethod
    def in_sync(node: Node) -> bool:
        """Whether ``node`` is a primary with at least one replica online."""
        try:
            info = node.client().info("replication")
        except (RedisError, OSError):
            return False
        return info.get("role") == "master" and any(
            isinstance(v, dict) and v.get("state") == "online"
            for k, v in info.items()
            if k.startswith("slave")
        )

    def kill_primary(self) -> Node:
        """SIGKILL the primary; returns it (dead)."""
        node = self.primary()
        assert node.proc is not None
        node.proc.send_signal(signal.SIGKILL)
        node.proc.wait(timeout=10)
        return node

    def promoted(self, old: Node) -> Node | None:
        """The node the sentinels promoted instead of ``old``, once they agree on it."""
        port = self.master_port()
        if port is None or port == old.port:
            return None
        for name, node in self.nodes.items():
            if node.port == port:
                self.primary_name = name
                return node
        return None


def start_service(
    env: dict[str, str], folder: Path, workers: dict[str, dict[str, str]], api: bool = True
) -> tuple[str | None, dict[str, subprocess.Popen[bytes]]]:
    """``uavplan serve`` (when ``api``) and one ``uavplan worker`` per entry of ``workers``
    (its extra environment); the API's base URL and the processes."""
    cli = [sys.executable, "-m", "planner_core"]
    procs: dict[str, subprocess.Popen[bytes]] = {}
    base = None
    commands: dict[str, tuple[list[str], dict[str, str]]] = {}
    if api:
        port = free_port()
        base = f"http://127.0.0.1:{port}"
        commands["api"] = (
            [*cli, "serve", "--host", "127.0.0.1", "--port", str(port), "--no-access-log"],
            {},
        )
    for name, extra in workers.items():
        commands[name] = ([*cli, "worker", "--name", f"{name}-{uuid.uuid4().hex[:6]}"], extra)
    for name, (cmd, extra) in commands.items():
        with (folder / f"{name}.log").open("ab") as log:
            procs[name] = subprocess.Popen(
                cmd, env={**env, **extra}, cwd=folder, stdout=log, stderr=subprocess.STDOUT
            )
    return base, procs


def stop_all(procs: dict[str, subprocess.Popen[bytes]]) -> None:
    for proc in procs.values():
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
    for proc in procs.values():
        stop(proc)


def service_env(cluster: SentinelCluster, dem_dir: Path, **extra: str) -> dict[str, str]:
    """The environment of a service on the cluster (``REDIS_URL`` points nowhere)."""
    env = {
        **os.environ,
        "REDIS_URL": "redis://127.0.0.1:1/0",  # never used: the sentinels name the primary
        "REDIS_SENTINELS": cluster.sentinel_hosts,
        "REDIS_SENTINEL_MASTER": MASTER,
        "UAVPLAN_API_KEYS": KEY,
        "UAVPLAN_DEM_DIR": str(dem_dir),
        "UAVPLAN_QUEUE_NAME": f"failover-{uuid.uuid4().hex[:8]}",
        "UAVPLAN_REDIS_TIMEOUT_S": "5",
        "UAVPLAN_JOB_RETRIES": "2",
        "UAVPLAN_JOB_TIMEOUT_S": "300",
        **extra,
    }
    env.pop("UAVPLAN_API_KEYS_FILE", None)
    return env


def wait_ready(
    base: str, procs: dict[str, subprocess.Popen[bytes]], workers: int, timeout: float
) -> None:
    def ready() -> bool:
        dead = [n for n, p in procs.items() if p.poll() is not None]
        if dead:
            raise RuntimeError(f"{dead} exited at start")
        try:
            r = httpx.get(f"{base}/readyz", timeout=3)
        except httpx.HTTPError:
            return False
        return r.status_code == 200 and r.json()["workers"] >= workers

    poll(ready, timeout, f"the API and {workers} workers", 0.3)


@dataclass
class Answer:
    """One HTTP answer the drill got: when (monotonic), what, for which mission index."""

    at: float
    index: int
    status: int
    detail: str


@dataclass
class DrillReport:
    """What :func:`drill` saw."""

    accepted: dict[int, str] = field(default_factory=dict)  # mission index -> id (202)
    accepted_at: dict[int, float] = field(default_factory=dict)  # first POST of the mission
    posted_wall: dict[int, float] = field(default_factory=dict)  # the same, as time.time()
    answers: list[Answer] = field(default_factory=list)  # every non-202 answer
    errors: list[str] = field(default_factory=list)  # transport errors (no HTTP answer)
    killed_at: float | None = None
    promoted_at: float | None = None
    writable_at: float | None = None  # the new primary had a replica in sync
    restarted_at: float | None = None
    ended_at: dict[str, float] = field(default_factory=dict)  # mission id -> seen ended
    accepted_times: list[float] = field(default_factory=list)  # when each 202 came

    def first_acceptance_after_kill(self) -> float | None:
        """When the first mission was accepted after the kill (the API's own recovery)."""
        if self.killed_at is None:
            return None
        later = [t for t in self.accepted_times if t >= self.killed_at]
        return min(later) if later else None


def drill(
    base: str,
    docs: list[dict[str, Any]],
    cluster: SentinelCluster | None,
    kill_after: int | None,
    deadline_s: float = 600,
) -> DrillReport:
    """Submit ``docs`` in order (503s retried with the same Idempotency-Key); SIGKILL the
    primary after ``kill_after`` acceptances and start it again once a replica was
    promoted; then wait until every accepted mission ended (or ``deadline_s`` passed)."""
    report = DrillReport()
    end = time.monotonic() + deadline_s
    headers = {"X-API-Key": KEY}
    old: Node | None = None
    with httpx.Client(base_url=base, headers=headers, timeout=30) as client:

        def watch_failover() -> None:
            nonlocal old
            if cluster is None or old is None:
                return
            now = time.monotonic()
            if report.promoted_at is None and cluster.promoted(old):
                report.promoted_at = now
            if report.promoted_at is not None and report.restarted_at is None:
                old.start()  # the supervisor brings the killed one back: it rejoins as a replica
                report.restarted_at = time.monotonic()
            restarted = report.restarted_at is not None
            if restarted and report.writable_at is None and cluster.in_sync(cluster.primary()):
                report.writable_at = time.monotonic()

        for i, doc in enumerate(docs):
            if cluster is not None and kill_after is not None and i == kill_after and old is None:
                report.killed_at = time.monotonic()
                old = cluster.kill_primary()
            key = f"drill-{uuid.uuid4().hex}"
            report.accepted_at[i] = time.monotonic()
            report.posted_wall[i] = time.time()
            while time.monotonic() < end:
                watch_failover()
                try:
                    r = client.post("/v1/missions", json=doc, headers={"Idempotency-Key": key})
                except httpx.HTTPError as exc:
                    report.errors.append(f"{i}: {type(exc).__name__}: {exc}")
                    time.sleep(0.3)
                    continue
                now = time.monotonic()
                if r.status_code == 202:
                    report.accepted[i] = r.json()["id"]
                    report.accepted_times.append(now)
                    break
                detail = r.json().get("detail", "") if r.headers.get("content-type", "").startswith(
                    "application/json") else r.text  # fmt: skip
                report.answers.append(Answer(now, i, r.status_code, str(detail)))
                if r.status_code not in (503, 409):
                    break
                time.sleep(0.3)
        while time.monotonic() < end and (
            (report.writable_at is None and old is not None)
            or len(report.ended_at) < len(report.accepted)
        ):
            watch_failover()
            for mission_id in report.accepted.values():
                if mission_id in report.ended_at:
                    continue
                try:
                    r = client.get(f"/v1/missions/{mission_id}")
                except httpx.HTTPError as exc:
                    report.errors.append(f"status: {type(exc).__name__}: {exc}")
                    continue
                if r.status_code != 200:
                    report.answers.append(Answer(time.monotonic(), -1, r.status_code, r.text[:200]))
                    continue
                if r.json()["status"] in ("successful", "failed", "dismissed"):
                    report.ended_at[mission_id] = time.monotonic()
            time.sleep(0.5)
    return report


@contextlib.contextmanager
def running_cluster(folder: Path, down_after_ms: int = 1000) -> Iterator[SentinelCluster]:
    cluster = SentinelCluster(folder, down_after_ms)
    try:
        cluster.start()
        yield cluster
    finally:
        cluster.stop()
