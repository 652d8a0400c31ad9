"""Helpers for tests and benchmarks that start processes: ports, polling, stopping.

One copy of what the service tests, the fault tests, the Redis-state tests, the
fuzz test, the Sentinel cluster and the service benchmark each wrote out before.
Only the standard library and redis at the top (the benchmarks import it too);
:func:`wait_until` imports pytest when it fails a test.
"""

from __future__ import annotations

import signal
import socket
import subprocess
import time
from collections.abc import Callable
from typing import Any


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listened on a moment ago."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def poll(check: Callable[[], Any], timeout: float, what: str, every: float = 0.1) -> Any:
    """``check()`` until it is truthy; a :class:`TimeoutError` naming ``what`` after ``timeout``."""
    deadline = time.monotonic() + timeout
    while True:
        value = check()
        if value:
            return value
        if time.monotonic() > deadline:
            raise TimeoutError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(every)


def wait_until(check: Callable[[], Any], timeout: float, what: str, every: float = 0.05) -> Any:
    """:func:`poll`, failing the test (not raising) after ``timeout``."""
    try:
        return poll(check, timeout, what, every)
    except TimeoutError as exc:
        import pytest

        pytest.fail(str(exc))


def stop(proc: subprocess.Popen[bytes], grace: float = 8.0) -> None:
    """SIGTERM ``proc``, then SIGKILL it if it has not ended after ``grace`` seconds."""
    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=grace)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5)


def redis_answers(url: str) -> bool:
    """Whether a Redis server answers PING at ``url`` (False for a bad URL too)."""
    from redis import Redis
    from redis.exceptions import RedisError

    try:
        return bool(Redis.from_url(url, socket_connect_timeout=1).ping())
    except (RedisError, OSError, ValueError):
        return False
