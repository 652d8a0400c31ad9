"""RFC 7240 ``Prefer`` headers, and the status request that waits for a change.

``GET /v1/missions/{id}`` with ``Prefer: wait=N`` (seconds, at most
:data:`MAX_WAIT_S`) answers as soon as the mission's status differs from what it was
when the request arrived (its state, progress, a UAV's iteration, the time it last
changed), or when it has ended, or after ``N`` seconds, whichever comes first, with
``Preference-Applied: wait=N``. A client that waits for a mission then learns of
its end within :data:`STEP_S` instead of a poll interval, without polling more often.
The waiting request holds no thread: Redis is read on the thread pool every
:data:`STEP_S`, and the request sleeps on the event loop in between.
"""

from __future__ import annotations

import time
from collections.abc import Awaitable, Callable
from typing import TypeVar

import anyio

#: The longest wait a request may ask for (longer asks are cut to it), seconds.
MAX_WAIT_S = 10
#: How often a waiting request reads the status again, seconds.
STEP_S = 0.05

T = TypeVar("T")


def preferences(header: str | None) -> dict[str, str]:
    """Preference (lower case) -> its value ("" when it has none) of a ``Prefer`` header.

    Parameters after ``;`` are dropped; of a preference given twice, the first counts.
    """
    out: dict[str, str] = {}
    for part in (header or "").split(","):
        token = part.split(";", 1)[0].strip()
        if token:
            name, _, value = token.partition("=")
            out.setdefault(name.strip().lower(), value.strip().strip('"'))
    return out


def wait_seconds(header: str | None) -> int:
    """The whole seconds of ``wait=N`` in a ``Prefer`` header, cut to :data:`MAX_WAIT_S`.

    0 when there is none, or when it is not a non-negative integer (RFC 7240 ignores
    a preference it cannot honour).
    """
    value = preferences(header).get("wait", "")
    if not value.isdigit():
        return 0
    return min(int(value), MAX_WAIT_S)


async def wait_for_change(
    read: Callable[[], Awaitable[T]],
    first: T,
    seconds: float,
    ended: Callable[[T], bool],
) -> T:
    """``read()`` every :data:`STEP_S` until it differs from ``first`` or has ended.

    Returns the last value read (``first`` itself when ``first`` has ended already),
    at the latest after ``seconds``.
    """
    deadline = time.monotonic() + seconds
    current = first
    while not ended(current) and current == first:
        left = deadline - time.monotonic()
        if left <= 0:
            break
        await anyio.sleep(min(STEP_S, left))
        current = await read()
    return current
