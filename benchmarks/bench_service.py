"""Benchmark the service against the offline CLI, and the status endpoint's latency.

    python benchmarks/bench_service.py [--repeats 3] [--rate 200] [--duration 10]

Starts its own stack on this machine: a private ``redis-server`` on a free port
(or ``UAVPLAN_BENCH_REDIS_URL``, flushed), two ``uavplan worker`` processes and
``uavplan serve`` (one uvicorn process, no access log). Then

1. plans ``examples/paper-3uav.json`` (population 30, 1000 iterations, 40
   waypoints, seed 1) with ``uavplan plan`` (2 processes, as many as workers),
   through the service (POST, poll every 20 ms until ``successful``) and with
   ``uavplan submit --wait -o plan.geojson`` (the client command a user runs:
   a process that submits, waits with its default polling and downloads the
   plan), interleaved, ``--repeats`` times; prints the wall times and whether
   the plans' routes are identical (they must be: same seed, same library);
2. sends ``GET /v1/missions/{id}`` at a fixed rate (open loop: request ``i``
   is due at ``t0 + i/rate`` whatever the earlier ones did) for ``--duration``
   seconds, once with the workers idle and once while a mission is being
   planned (both cores busy), and prints p50/p90/p99/max latency
   (``--no-latency`` skips this part). Latency is
   counted from when the request was due, so a server that falls behind shows it.

The load generator runs on the same 2-core machine as the server.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx
from redis import Redis

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from tests.processes import free_port  # noqa: E402

MISSION = REPO / "examples" / "paper-3uav.json"
KEY = "bench-key-0123456789abcdef"


def wait_for(check: Any, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not check():
        if time.monotonic() > deadline:
            raise SystemExit(f"timed out waiting for {what}")
        time.sleep(0.1)


class Stack:
    """Redis (private unless given), N workers and the API, as subprocesses."""

    def __init__(self, folder: Path, n_workers: int) -> None:
        self.folder = folder
        self.procs: list[subprocess.Popen[bytes]] = []
        url = os.environ.get("UAVPLAN_BENCH_REDIS_URL")
        if not url:
            port = free_port()
            exe = shutil.which("redis-server") or "redis-server"
            self._spawn(
                "redis",
                [exe, "--port", str(port), "--bind", "127.0.0.1", "--save", "",
                 "--appendonly", "no", "--dir", str(folder)],
                os.environ.copy(),
            )  # fmt: skip
            url = f"redis://127.0.0.1:{port}/0"
        self.redis_url = url
        wait_for(self._redis_up, 10, "redis")
        Redis.from_url(url).flushdb()
        self.port = free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        env = {
            **os.environ,
            "REDIS_URL": url,
            "UAVPLAN_API_KEYS": KEY,
            "UAVPLAN_DEM_DIR": str(folder / "dems"),
            "UAVPLAN_QUEUE_NAME": "bench",
        }
        cli = [sys.executable, "-m", "planner_core"]
        for i in range(n_workers):
            self._spawn(f"worker{i}", [*cli, "worker", "--log-level", "WARNING"], env)
        self._spawn(
            "api", [*cli, "serve", "--port", str(self.port), "--no-access-log",
                    "--log-level", "warning"], env,
        )  # fmt: skip

        def ready() -> bool:
            try:
                r = httpx.get(f"{self.base}/readyz", timeout=1)
            except httpx.HTTPError:
                return False
            return r.status_code == 200 and r.json()["workers"] >= n_workers

        wait_for(ready, 180, "the API and workers")  # warm-up: seconds under load

    def _redis_up(self) -> bool:
        try:
            return bool(Redis.from_url(self.redis_url, socket_connect_timeout=1).ping())
        except Exception:
            return False

    def _spawn(self, name: str, cmd: list[str], env: dict[str, str]) -> None:
        log = (self.folder / f"{name}.log").open("wb")
        self.procs.append(subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT))

    def close(self) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in reversed(self.procs):
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()


def routes_of(doc: dict[str, Any]) -> list[Any]:
    return [f["geometry"] for f in doc["features"] if f["properties"]["kind"] == "route"]


def run_cli(folder: Path) -> tuple[float, float, dict[str, Any]]:
    """Wall time of ``uavplan plan`` (process start included), its own planning time, plan."""
    out = folder / "cli-plan.geojson"
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "planner_core", "plan", str(MISSION), "-o", str(out),
         "--workers", "2", "--no-progress"],
        check=False, capture_output=True, text=True,
    )  # fmt: skip
    wall = time.perf_counter() - t0
    planned = float("nan")
    for line in done.stdout.splitlines():
        if "planned in" in line:
            planned = float(line.rsplit("planned in", 1)[1].split()[0])
    return wall, planned, json.loads(out.read_text())


def run_submit(folder: Path, stack: Stack) -> tuple[float, dict[str, Any]]:
    """Wall time of ``uavplan submit --wait -o`` (process start included) and its plan."""
    out = folder / "submit-plan.geojson"
    env = {**os.environ, "UAVPLAN_URL": stack.base, "UAVPLAN_API_KEY": KEY}
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "planner_core", "submit", str(MISSION), "--wait", "-o", str(out),
         "--no-progress"],
        check=True, capture_output=True, text=True, env=env,
    )  # fmt: skip
    return time.perf_counter() - t0, json.loads(out.read_text())


def run_service(c: httpx.Client, doc: dict[str, Any]) -> tuple[float, dict[str, Any], str]:
    t0 = time.perf_counter()
    mid = c.post("/v1/missions", json=doc).raise_for_status().json()["id"]
    while True:
        status = c.get(f"/v1/missions/{mid}").json()["status"]
        if status in ("successful", "failed", "dismissed"):
            break
        time.sleep(0.02)
    seconds = time.perf_counter() - t0
    if status != "successful":
        raise SystemExit(f"mission {mid} ended {status}")
    plan = c.get(f"/v1/missions/{mid}/plan").json()
    return seconds, plan, mid


async def _connection(host: str, port: int, request: bytes, queue: Any, out: list[Any]) -> None:
    """One keep-alive HTTP/1.1 connection: send the request for each due time taken off
    the queue, read the whole response, record (latency from due time, status)."""
    reader, writer = await asyncio.open_connection(host, port)
    try:
        while True:
            due = await queue.get()
            if due is None:
                return
            writer.write(request)
            head = await reader.readuntil(b"\r\n\r\n")
            length = 0
            for line in head.split(b"\r\n"):
                if line.lower().startswith(b"content-length:"):
                    length = int(line.split(b":", 1)[1])
            await reader.readexactly(length)
            out.append((time.perf_counter() - due, int(head[9:12])))
    finally:
        writer.close()


async def load(port: int, path: str, rate: float, duration: float) -> dict[str, float]:
    """Open-loop load: request ``i`` is due at ``t0 + i/rate``, taken by a free connection.

    A raw asyncio client (a few microseconds a request) rather than httpx, so that
    on a 2-core machine the client takes as little CPU from the server as possible.
    """
    n = int(rate * duration)
    request = (
        f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nX-API-Key: {KEY}\r\n\r\n"
    ).encode()
    queue: asyncio.Queue[float | None] = asyncio.Queue()
    out: list[tuple[float, int]] = []
    conns = [
        asyncio.create_task(_connection("127.0.0.1", port, request, queue, out)) for _ in range(32)
    ]
    t0 = time.perf_counter() + 0.2
    for i in range(n):
        due = t0 + i / rate
        delay = due - time.perf_counter()
        if delay > 0:
            await asyncio.sleep(delay)
        queue.put_nowait(due)
    for _ in conns:
        queue.put_nowait(None)
    await asyncio.gather(*conns)
    elapsed = time.perf_counter() - t0
    latencies = [lat for lat, _ in out]
    q = statistics.quantiles(latencies, n=100, method="inclusive")
    return {
        "requests": len(out),
        "errors": sum(1 for _, code in out if code != 200),
        "achieved_rps": len(out) / elapsed,
        "p50_ms": 1000 * q[49],
        "p90_ms": 1000 * q[89],
        "p99_ms": 1000 * q[98],
        "max_ms": 1000 * max(latencies),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--rate", type=float, default=200.0)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-latency", action="store_true", help="skip the status latency part")
    args = ap.parse_args()
    doc = json.loads(MISSION.read_text())
    p = doc["planner"]
    print(
        f"mission {MISSION.name}: {len(doc['uavs'])} UAVs, population {p['population']}, "
        f"{p['iterations']} iterations, {p['waypoints']} waypoints, seed {p['seed']}; "
        f"{os.cpu_count()} CPUs"
    )
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        stack = Stack(folder, args.workers)
        try:
            cli_times, cli_planned, svc_times, sub_times = [], [], [], []
            same = True
            print(f"load average before: {os.getloadavg()}")
            with httpx.Client(base_url=stack.base, headers={"X-API-Key": KEY}, timeout=30) as c:
                for i in range(args.repeats):
                    t_cli, t_planned, cli_plan = run_cli(folder)
                    t_svc, svc_plan, mid = run_service(c, doc)
                    t_sub, sub_plan = run_submit(folder, stack)
                    same &= routes_of(cli_plan) == routes_of(svc_plan) == routes_of(sub_plan)
                    cli_times.append(t_cli)
                    cli_planned.append(t_planned)
                    svc_times.append(t_svc)
                    sub_times.append(t_sub)
                    print(
                        f"  run {i + 1}: uavplan plan {t_cli:.2f} s "
                        f"(of which planning {t_planned:.2f} s), service {t_svc:.2f} s, "
                        f"uavplan submit --wait {t_sub:.2f} s"
                    )
                print(
                    f"wall time, median of {args.repeats}: uavplan plan (2 processes) "
                    f"{statistics.median(cli_times):.2f} s (planning "
                    f"{statistics.median(cli_planned):.2f} s); service with {args.workers} "
                    f"workers {statistics.median(svc_times):.2f} s; uavplan submit --wait "
                    f"{statistics.median(sub_times):.2f} s (submit / plan "
                    f"{statistics.median(sub_times) / statistics.median(cli_times):.2f}); "
                    f"identical routes: {same}; load average after: {os.getloadavg()}"
                )
                if args.no_latency:
                    return 0
                path = f"/v1/missions/{mid}"
                idle = asyncio.run(load(stack.port, path, args.rate, args.duration))
                busy_doc = json.loads(json.dumps(doc))
                busy_doc["planner"]["iterations"] = 6000
                busy = c.post("/v1/missions", json=busy_doc).raise_for_status().json()["id"]
                time.sleep(0.5)
                during = asyncio.run(load(stack.port, path, args.rate, args.duration))
                still = c.get(f"/v1/missions/{busy}").json()["status"]
                c.delete(f"/v1/missions/{busy}")
            for label, r in (("workers idle", idle), (f"workers busy ({still})", during)):
                print(
                    f"GET /v1/missions/{{id}} at {args.rate:g}/s for {args.duration:g} s, "
                    f"{label}: p50 {r['p50_ms']:.1f} ms, p90 {r['p90_ms']:.1f} ms, "
                    f"p99 {r['p99_ms']:.1f} ms, max {r['max_ms']:.1f} ms, "
                    f"{r['achieved_rps']:.0f} req/s achieved, {r['errors']:.0f} errors"
                )
        finally:
            stack.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
