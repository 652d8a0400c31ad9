"""``/v1/missions``: submit, list, status, dismiss (the plan and its exports: ``plans``).

Every mission belongs to the API key that created it; to any other key it does
not exist (404, the same answer as for an unknown id).
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body, Header, Query, Request, Response
from starlette.concurrency import run_in_threadpool

from jobs.dismissal import dismiss
from jobs.replanning import submit_replan
from jobs.status import FINAL_STATES, read_status
from jobs.submission import submit
from planner_core.model.mission import Mission, ReplanRequest
from service.deps import IdempotencyKeyDep, JobsDep, OwnerDep, SubmitterDep
from service.examples import EXAMPLE_MISSION
from service.prefer import MAX_WAIT_S, wait_for_change, wait_seconds
from service.routers.plans import NOT_READY, plan_or_409
from service.schemas import (
    Link,
    MessageOut,
    MissionListOut,
    MissionStatusOut,
    MissionSummaryOut,
    ValidationErrorOut,
)
from service.views import ERRORS, links, missions_url, owned, status_out

router = APIRouter(prefix="/v1/missions", tags=["missions"])


@router.post(
    "",
    status_code=202,
    response_model=MissionStatusOut,
    summary="Submit a mission",
    responses={
        **ERRORS,
        409: {"model": MessageOut, "description": "the same Idempotency-Key is in flight"},
        413: {"model": MessageOut, "description": "request body too large"},
        422: {"model": ValidationErrorOut, "description": "the mission is not valid"},
        429: {"model": MessageOut, "description": "too many submissions; see Retry-After"},
    },
)
def submit_mission(
    request: Request,
    response: Response,
    mission: Annotated[
        Mission,
        Body(
            openapi_examples={
                "two-uavs": {
                    "summary": "Two UAVs over a small hill (plans in a second)",
                    "value": EXAMPLE_MISSION,
                }
            }
        ),
    ],
    owner: SubmitterDep,
    jobs: JobsDep,
    idempotency_key: IdempotencyKeyDep = None,
) -> MissionStatusOut:
    """Validate the mission, store it and enqueue one job per UAV and the coordination job.

    Answers 202 with the status and a ``Location`` header; poll it until the
    status is ``successful`` (or ``failed``), then fetch the plan. The same
    ``Idempotency-Key`` with the same mission answers with the first request's mission.
    """
    record = submit(mission, owner, jobs, idempotency_key=idempotency_key).record
    response.headers["Location"] = f"{missions_url(request)}/{record.id}"
    return status_out(request, record, read_status(record, jobs))


@router.post(
    "/{mission_id}/replan",
    status_code=202,
    response_model=MissionStatusOut,
    summary="Replan a running mission: a new mission from where its UAVs are at at_s",
    responses={
        **ERRORS,
        **NOT_READY,
        422: {"model": ValidationErrorOut, "description": "the replan is not valid"},
    },
)
def replan_mission(
    request: Request,
    response: Response,
    mission_id: str,
    body: Annotated[
        ReplanRequest,
        Body(
            openapi_examples={
                "pop-up-sam": {
                    "summary": "A SAM pops up 20 minutes into the mission",
                    "value": {
                        "at_s": 1200,
                        "add_threats": [
                            {
                                "kind": "sam",
                                "name": "popup",
                                "center": [300000, 300000, 300],
                                "radius_m": 30000,
                            }
                        ],
                    },
                }
            }
        ),
    ],
    owner: OwnerDep,
    jobs: JobsDep,
    idempotency_key: IdempotencyKeyDep = None,
) -> MissionStatusOut:
    """Plan every UAV again from where the plan has it at ``at_s`` (or ``positions``) to its goal.

    Threats are added (``add_threats``) or removed by name (``remove_threats``).
    The new mission's clock starts at ``at_s``; it keeps the parent's arrival
    times when they are still reachable, otherwise the parent's pattern, and
    its plan says which (``replan.arrivals_kept``, the coordination's notes).
    What is left of a route that meets no new threat is kept; of one that
    does, only the section around the threat is planned again. Answers 202
    like a submission; the new mission links to its parent
    (``predecessor-version``) and the parent to it (``successor-version``).
    """
    parent = owned(jobs.store, mission_id, owner)
    plan = plan_or_409(parent, jobs)
    record = submit_replan(parent, plan, body, owner, jobs, idempotency_key=idempotency_key).record
    response.headers["Location"] = f"{missions_url(request)}/{record.id}"
    return status_out(request, record, read_status(record, jobs))


@router.get("", response_model=MissionListOut, summary="List your missions, newest first")
def list_missions(
    request: Request,
    owner: OwnerDep,
    jobs: JobsDep,
    limit: Annotated[int, Query(ge=1, le=100)] = 20,
    offset: Annotated[int, Query(ge=0, le=1_000_000)] = 0,
) -> MissionListOut:
    ids, total = jobs.store.list_ids(owner, offset, limit)
    records = jobs.store.get_many(ids)
    jobs.store.forget(owner, [i for i, r in zip(ids, records, strict=True) if r is None])
    summaries = []
    for record in records:
        if record is None:
            continue
        st = read_status(record, jobs)
        summaries.append(
            MissionSummaryOut(
                id=record.id,
                name=record.name,
                status=st.status,
                progress=st.progress,
                created=st.created_at,
                links=links(request, record, st)[:1],
            )
        )
    base = missions_url(request)
    page = [Link(href=f"{base}?limit={limit}&offset={offset}", rel="self")]
    if offset + limit < total:
        page.append(Link(href=f"{base}?limit={limit}&offset={offset + limit}", rel="next"))
    if offset > 0:
        page.append(Link(href=f"{base}?limit={limit}&offset={max(offset - limit, 0)}", rel="prev"))
    return MissionListOut(missions=summaries, total=total, limit=limit, offset=offset, links=page)


@router.get("/{mission_id}", response_model=MissionStatusOut, summary="Status", responses=ERRORS)
async def get_mission(
    request: Request,
    response: Response,
    mission_id: str,
    owner: OwnerDep,
    jobs: JobsDep,
    prefer: Annotated[
        str | None,
        Header(
            alias="Prefer",
            description=f"`wait=N` (seconds, at most {MAX_WAIT_S}): answer when the status "
            "changes or the mission ends, at the latest after N seconds "
            "(`Preference-Applied: wait=N`)",
        ),
    ] = None,
) -> MissionStatusOut:
    """Status, progress per UAV and overall, times, the reason of a failure, links.

    With ``Prefer: wait=N`` the answer waits for a change (``service/prefer.py``).
    """
    record = await run_in_threadpool(owned, jobs.store, mission_id, owner)
    status = await run_in_threadpool(read_status, record, jobs)
    seconds = wait_seconds(prefer)
    if seconds:
        status = await wait_for_change(
            lambda: run_in_threadpool(read_status, record, jobs),
            status,
            seconds,
            lambda st: st.status in FINAL_STATES,
        )
        response.headers["Preference-Applied"] = f"wait={seconds}"
    return status_out(request, record, status)


@router.delete(
    "/{mission_id}",
    response_model=MissionStatusOut,
    summary="Dismiss: stop and cancel its jobs, delete its results",
    responses=ERRORS,
)
def dismiss_mission(
    request: Request,
    mission_id: str,
    owner: OwnerDep,
    jobs: JobsDep,
) -> MissionStatusOut:
    """Stop running UAV jobs, cancel queued ones and the coordination job.

    The mission becomes ``dismissed`` (for good) and its results are deleted;
    its status stays readable for a while (``UAVPLAN_DISMISSED_TTL_S``).
    """
    record = owned(jobs.store, mission_id, owner)
    dismiss(record, jobs)
    return status_out(request, record, read_status(record, jobs))
