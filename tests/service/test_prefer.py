"""``Prefer: wait=N`` on a mission's status: the header, the waiting loop (no service)."""

from __future__ import annotations

import time

import anyio
import pytest

from service import prefer


@pytest.mark.parametrize(
    ("header", "wanted"),
    [
        (None, {}),
        ("", {}),
        ("wait=5", {"wait": "5"}),
        ("respond-async, wait=3", {"respond-async": "", "wait": "3"}),
        ('Wait="7"; foo=bar', {"wait": "7"}),  # names fold case, quotes and parameters go
        ("wait=1, wait=9", {"wait": "1"}),  # the first counts
    ],
)
def test_preferences_are_read_as_rfc_7240_says(header: str | None, wanted: dict[str, str]) -> None:
    assert prefer.preferences(header) == wanted


@pytest.mark.parametrize(
    ("header", "seconds"),
    [
        (None, 0),
        ("respond-async", 0),
        ("wait=0", 0),
        ("wait=4", 4),
        ("wait=600", prefer.MAX_WAIT_S),
        ("wait=-1", 0),
        ("wait=2.5", 0),
        ("wait=abc", 0),
    ],
)
def test_wait_seconds_are_whole_non_negative_and_capped(header: str | None, seconds: int) -> None:
    assert prefer.wait_seconds(header) == seconds


def _run(values: list[str], first: str, seconds: float) -> tuple[str, int, float]:
    reads = 0

    async def read() -> str:
        nonlocal reads
        reads += 1
        return values[min(reads, len(values)) - 1]

    t0 = time.monotonic()
    got = anyio.run(prefer.wait_for_change, read, first, seconds, lambda v: v == "end")
    return got, reads, time.monotonic() - t0


def test_waiting_ends_at_the_first_change() -> None:
    got, reads, _ = _run(["a", "a", "b", "c"], "a", 5.0)
    assert (got, reads) == ("b", 3)


def test_waiting_ends_when_the_mission_ends_and_never_waits_for_an_ended_one() -> None:
    assert _run(["end"], "a", 5.0)[:2] == ("end", 1)
    assert _run(["x"], "end", 5.0)[:2] == ("end", 0)  # ended already: no read, no sleep


def test_waiting_gives_the_last_read_when_nothing_changes_in_time() -> None:
    got, reads, took = _run(["a"], "a", 0.3)
    assert got == "a" and took >= 0.3
    assert 2 <= reads <= int(0.3 / prefer.STEP_S) + 1  # one read a step
