"""A mission's status, derived from its record, its ending and its rq jobs.

:func:`derive_status` is pure; :func:`read_status` reads what it needs from
Redis and calls it (every API's status read goes through it).

There is no state machine to keep in step: the status is computed on every
read from what Redis holds,

- the *dismissed* marker (written by DELETE; sticky: nothing overrides it),
- the *outcome* (written once by the job that ended the mission),
- the rq jobs: one per UAV and the coordination job (status, heartbeat, meta).

The vocabulary is OGC API - Processes' ``statusCode``: ``accepted``,
``running``, ``successful``, ``failed``, ``dismissed``. A job that rq still
calls *started* counts as running only while its heartbeat is fresh; otherwise
its worker is presumed dead (the UAV is ``stalled``) until rq's registry
cleanup retries or fails it.

What the worker writes into ``job.meta``: ``iteration``, ``iterations``
(the total), ``best_cost``, ``evaluations``, ``updated_at`` (ISO 8601),
``error`` (why it failed, for a client) and ``stopped`` (it gave up because the
mission ended or was dismissed).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any, Literal

from jobs.store import MissionRecord, Outcome

if TYPE_CHECKING:  # the queue builds JobSnapshots: it imports this module
    from jobs.context import JobContext

MissionState = Literal["accepted", "running", "successful", "failed", "dismissed"]
UavState = Literal["accepted", "running", "stalled", "successful", "failed", "dismissed"]
#: The states a mission never leaves.
FINAL_STATES: frozenset[str] = frozenset({"successful", "failed", "dismissed"})

#: Share of the overall progress that the UAV jobs make up; coordination is the rest.
UAV_SHARE = 95

_WAITING = {"created", "queued", "deferred", "scheduled", "ready_to_enqueue", "rate_limited"}
_HALTED = {"stopped", "canceled"}


@dataclass(frozen=True)
class JobSnapshot:
    """What the status needs of one rq job; ``status`` is None when the job is gone."""

    id: str
    status: str | None
    started_at: datetime | None = None
    ended_at: datetime | None = None
    last_heartbeat: datetime | None = None
    meta: Mapping[str, Any] = field(default_factory=dict)
    error: str | None = None


@dataclass(frozen=True)
class UavStatus:
    uav_id: str
    state: UavState
    iteration: int
    iterations: int
    best_cost: float | None
    evaluations: int | None
    started_at: datetime | None
    finished_at: datetime | None
    message: str | None = None


@dataclass(frozen=True)
class MissionStatus:
    status: MissionState
    message: str | None
    progress: int  # 0-100
    uavs: tuple[UavStatus, ...]
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None
    updated_at: datetime  # when anything about the mission last changed (OGC's ``updated``)
    replans: tuple[str, ...] = ()  # the missions that replan this one, oldest first


def parse_time(value: str | datetime | None) -> datetime | None:
    """ISO 8601 text (``Z`` or offset) or a datetime, as an aware UTC datetime."""
    if value is None:
        return None
    if isinstance(value, str):
        try:
            value = datetime.fromisoformat(value.replace("Z", "+00:00"))
        except ValueError:
            return None
    return value.replace(tzinfo=UTC) if value.tzinfo is None else value.astimezone(UTC)


def _finite(value: Any) -> float | None:
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def is_fresh(job: JobSnapshot, now: datetime, stale_after_s: float) -> bool:
    """Whether a started job has shown life (heartbeat, progress, start) recently."""
    stamps = [
        t
        for t in (
            parse_time(job.last_heartbeat),
            parse_time(job.meta.get("updated_at")),
            parse_time(job.started_at),
        )
        if t is not None
    ]
    return bool(stamps) and (now - max(stamps)).total_seconds() <= stale_after_s


def job_state(job: JobSnapshot, now: datetime, stale_after_s: float) -> tuple[UavState, str | None]:
    """The state of one job in the mission's vocabulary, and a message when there is one."""
    if job.status is None:
        return "failed", "the job's record is gone from Redis"
    if job.status == "finished":
        return ("dismissed", None) if job.meta.get("stopped") else ("successful", None)
    if job.status == "failed":
        return "failed", job.error or "the job failed"
    if job.status == "started":
        if is_fresh(job, now, stale_after_s):
            return "running", None
        return "stalled", f"no heartbeat for over {stale_after_s:g} s: its worker may be gone"
    if job.status in _HALTED:
        return "dismissed", f"the job was {job.status}"
    return "accepted", None


def _uav_status(
    uav_id: str,
    job: JobSnapshot,
    total: int,
    outcome: Outcome | None,
    dismissed: bool,
    now: datetime,
    stale_after_s: float,
) -> UavStatus:
    state, message = job_state(job, now, stale_after_s)
    if outcome is not None and outcome.status == "successful":
        state, message = "successful", None
    elif outcome is not None and outcome.status == "failed" and outcome.uav_id == uav_id:
        # the job that failed the mission: rq marks it failed only after the outcome is written
        state, message = "failed", str(job.meta.get("error") or outcome.reason)
    elif dismissed and state != "successful":
        state, message = "dismissed", None
    elif outcome is not None and state in ("accepted", "running", "stalled"):
        state, message = "dismissed", "the mission ended before this UAV was planned"
    meta = job.meta
    iteration = int(meta.get("iteration", 0) or 0)
    if state == "successful" and not iteration:
        iteration = total
    evaluations = meta.get("evaluations")
    return UavStatus(
        uav_id=uav_id,
        state=state,
        iteration=iteration,
        iterations=int(meta.get("iterations", total) or total),
        best_cost=_finite(meta.get("best_cost")),
        evaluations=int(evaluations) if evaluations is not None else None,
        started_at=parse_time(job.started_at),
        finished_at=parse_time(job.ended_at) if state in ("successful", "failed") else None,
        message=message,
    )


def _progress(uavs: Sequence[UavStatus], status: MissionState) -> int:
    if status == "successful":
        return 100
    if not uavs:
        return 0
    fractions = [
        1.0 if u.state == "successful" else min(u.iteration / max(u.iterations, 1), 1.0)
        for u in uavs
    ]
    return round(UAV_SHARE * sum(fractions) / len(fractions))


def derive_status(
    record: MissionRecord,
    uav_jobs: Sequence[JobSnapshot],
    coord_job: JobSnapshot,
    outcome: Outcome | None,
    dismissed_at: str | None,
    *,
    now: datetime,
    stale_after_s: float,
) -> MissionStatus:
    """The mission's status; see the module docstring for the rules."""
    uavs = tuple(
        _uav_status(
            uid, job, record.iterations, outcome, dismissed_at is not None, now, stale_after_s
        )
        for uid, job in zip(record.uav_ids, uav_jobs, strict=True)
    )
    coord_state, coord_message = job_state(coord_job, now, stale_after_s)
    stalled = [(u.uav_id, u.message) for u in uavs if u.state == "stalled"]
    if coord_state == "stalled":
        stalled.append(("coordination", coord_message))
    status: MissionState
    message: str | None = None
    finished = None
    if dismissed_at is not None:
        status, finished = "dismissed", parse_time(dismissed_at)
    elif outcome is not None:
        status, message, finished = outcome.status, outcome.reason, parse_time(outcome.finished_at)
    else:
        failed = [u for u in uavs if u.state == "failed"]
        halted = [u for u in uavs if u.state == "dismissed"]
        if failed:
            status, message = "failed", f"{failed[0].uav_id}: {failed[0].message}"
            finished = failed[0].finished_at
        elif coord_state == "failed":
            status, message = "failed", f"coordination: {coord_message}"
            finished = parse_time(coord_job.ended_at)
        elif halted or coord_state == "dismissed":
            what = halted[0].uav_id if halted else "coordination"
            status, message = "failed", f"{what}: stopped outside the service"
        elif coord_state == "running" or any(u.state == "running" for u in uavs):
            status = "running"
        elif any(u.state == "successful" for u in uavs) and not stalled:
            status = "running"  # between jobs: the rest are queued for a worker
        else:
            status = "accepted"
        if stalled and status != "failed":  # a dead worker's job: say so until rq retries it
            message = f"{stalled[0][0]}: {stalled[0][1]}; waiting for rq to retry or fail it"
    starts = [u.started_at for u in uavs if u.started_at is not None]
    created = parse_time(record.created_at) or now
    started = min(starts) if starts else None
    return MissionStatus(
        status=status,
        message=message,
        progress=_progress(uavs, status),
        uavs=uavs,
        created_at=created,
        started_at=started,
        finished_at=finished,
        updated_at=_last_change([created, started, finished], [*uav_jobs, coord_job]),
    )


def _last_change(stamps: list[datetime | None], jobs: Sequence[JobSnapshot]) -> datetime:
    """The latest of ``stamps`` and of every job's start, end and last progress report."""
    stamps = list(stamps)
    for job in jobs:
        stamps += [
            parse_time(job.started_at),
            parse_time(job.ended_at),
            parse_time(job.meta.get("updated_at")),
        ]
    return max(t for t in stamps if t is not None)


def read_status(record: MissionRecord, ctx: JobContext) -> MissionStatus:
    """The mission's status from what Redis holds now: its ending and its rq jobs."""
    snaps = ctx.queue.snapshots([*record.job_ids, record.coord_job_id])
    outcome, dismissed_at = ctx.store.ending(record.id)
    status = derive_status(
        record,
        snaps[:-1],
        snaps[-1],
        outcome,
        dismissed_at,
        now=datetime.now(UTC),
        stale_after_s=ctx.settings.heartbeat_stale_s,
    )
    return dataclasses.replace(status, replans=ctx.store.replans(record.id))
