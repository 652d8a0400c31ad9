"""Execute ``plan-mission``, list jobs, read a job, its results, dismiss it (``X-API-Key``).

Jobs are missions: a job of another key does not exist (``no-such-job``).
"""

from __future__ import annotations

import json
from typing import Annotated, Any

from fastapi import APIRouter, Body, Header, Query, Request, Response

from jobs.dismissal import dismiss
from service.deps import IdempotencyKeyDep, JobsDep, OwnerDep, SubmitterDep
from service.ogc import process
from service.ogc.exceptions import (
    JOB_DISMISSED,
    JOB_FAILED,
    PROBLEM_JSON,
    RESULT_NOT_READY,
    OgcError,
    no_such_process,
)
from service.ogc.execute import mission_value, options_of, parse_mission
from service.ogc.job_list import JobFinder, matches_process, page_links, status_filter
from service.ogc.jobs import load_options, owned_job, read_view
from service.ogc.schemas import ExecuteRequest, JobList, OgcExceptionOut, StatusInfo
from service.ogc.status_info import ogc_status, status_info
from service.ogc.submit import create_job
from service.ogc.urls import base_url, ogc_url
from service.prefer import preferences

router = APIRouter(tags=["OGC API - Processes"])


def _problem(description: str) -> dict[str, Any]:
    schema = {"$ref": "#/components/schemas/OgcExceptionOut"}
    return {
        "model": OgcExceptionOut,
        "content": {PROBLEM_JSON: {"schema": schema}},
        "description": description,
    }


ERRORS: dict[int | str, dict[str, Any]] = {
    401: _problem("missing or unknown API key"),
    404: _problem("no such job (for this API key)"),
    503: _problem("Redis is unreachable"),
}


@router.post(
    "/processes/{processID}/execution",
    status_code=201,
    response_model=StatusInfo,
    response_model_exclude_none=True,
    summary="Execute plan-mission (asynchronously): creates a job",
    responses={
        **ERRORS,
        400: _problem("the execute request is not valid"),
        404: _problem("no such process"),
        409: _problem("the first request with this Idempotency-Key is still in flight"),
        422: _problem("the mission document is not valid, or the Idempotency-Key was used"),
        429: _problem("the key's submission rate limit; see Retry-After"),
    },
)
def execute(
    request: Request,
    response: Response,
    processID: str,
    body: Annotated[ExecuteRequest, Body()],
    owner: SubmitterDep,
    jobs: JobsDep,
    idempotency_key: IdempotencyKeyDep = None,
    prefer: Annotated[str | None, Header(alias="Prefer")] = None,
) -> StatusInfo:
    """Always asynchronous (the process is ``async-execute`` only): 201, ``Location`` of the job.

    ``Prefer: respond-async`` is acknowledged with ``Preference-Applied``; a
    request preferring ``respond-sync`` is executed asynchronously too. The same
    ``Idempotency-Key`` with the same request answers with the first request's job.
    """
    if processID != process.PROCESS_ID:
        raise no_such_process(processID)
    options = options_of(body)
    mission = parse_mission(mission_value(body.inputs))
    record = create_job(mission, options, owner, jobs, idempotency_key).record
    view = read_view(record, jobs)
    response.headers["Location"] = ogc_url(request, f"/jobs/{record.id}")
    if "respond-async" in preferences(prefer):
        response.headers["Preference-Applied"] = "respond-async"
    return status_info(base_url(request), view, options.results_type)


@router.get(
    "/jobs",
    response_model=JobList,
    response_model_exclude_none=True,
    summary="Your jobs, newest first",
    responses={**ERRORS, 400: _problem("a parameter is not valid")},
)
def list_jobs(
    request: Request,
    owner: OwnerDep,
    jobs: JobsDep,
    limit: Annotated[int, Query(ge=1, le=1000)] = 10,
    offset: Annotated[int, Query(ge=0, le=1_000_000)] = 0,
    processID: Annotated[list[str] | None, Query()] = None,
    type: Annotated[list[str] | None, Query()] = None,
    status: Annotated[list[str] | None, Query()] = None,
) -> JobList:
    """Every job of the caller's key (also those submitted to ``/v1/missions``).

    ``status``, ``processID`` and ``type`` filter (repeated or comma-separated);
    a ``status`` filter looks through the newest 1000 jobs.
    """
    wanted = status_filter(status)
    finder = JobFinder(owner, jobs)
    views, more = (
        finder.page(limit, offset, wanted) if matches_process(processID, type) else ([], False)
    )
    return JobList(
        jobs=finder.status_infos(base_url(request), views),
        links=page_links(request, limit, offset, more),
    )


@router.get(
    "/jobs/{jobID}",
    response_model=StatusInfo,
    response_model_exclude_none=True,
    summary="A job's status",
    responses=ERRORS,
)
def get_job(
    request: Request,
    jobID: str,
    owner: OwnerDep,
    jobs: JobsDep,
) -> StatusInfo:
    record = owned_job(jobs.store, jobID, owner)
    view = read_view(record, jobs)
    return status_info(base_url(request), view, load_options(jobs.store, jobID).results_type)


@router.get(
    "/jobs/{jobID}/results",
    summary="A job's results: the GeoJSON plan (raw) or a results document",
    response_class=Response,
    responses={
        200: {
            "content": {process.GEOJSON: {}, "application/json": {}},
            "description": 'raw: the FeatureCollection; document: {"plan": {"value": ...}}',
        },
        **ERRORS,
        404: _problem("no such job, or result-not-ready while it is accepted or running"),
        410: _problem("the job was dismissed"),
        500: _problem("the job failed"),
    },
)
def get_results(
    request: Request,
    jobID: str,
    owner: OwnerDep,
    jobs: JobsDep,
) -> Response:
    """As the execute request asked: ``response: raw`` (the default) or ``document``."""
    record = owned_job(jobs.store, jobID, owner)
    plan = jobs.store.plan(record.id)
    _, dismissed_at = jobs.store.ending(record.id)
    if plan is not None and dismissed_at is None:
        options = load_options(jobs.store, record.id)
        if options.response == "raw":
            return Response(content=plan, media_type=options.media_type)
        head = b'{"plan":{"mediaType":' + json.dumps(options.media_type).encode() + b',"value":'
        return Response(content=head + plan + b"}}", media_type="application/json")
    view = read_view(record, jobs)
    status, message = ogc_status(view.status)
    if status == "failed":
        raise OgcError(500, JOB_FAILED, f"the job failed: {message}", title="Job failed")
    if status == "dismissed":
        raise OgcError(410, JOB_DISMISSED, "the job was dismissed", title="Job dismissed")
    raise OgcError(
        404,
        RESULT_NOT_READY,
        f"the job is {status} ({view.status.progress} %): {message}",
        title="Result not ready",
    )


@router.delete(
    "/jobs/{jobID}",
    response_model=StatusInfo,
    response_model_exclude_none=True,
    summary="Dismiss a job: stop and cancel its work, delete its results",
    responses=ERRORS,
)
def dismiss_job(
    request: Request,
    jobID: str,
    owner: OwnerDep,
    jobs: JobsDep,
) -> StatusInfo:
    record = owned_job(jobs.store, jobID, owner)
    options = load_options(jobs.store, record.id)
    dismiss(record, jobs)
    view = read_view(record, jobs)
    return status_info(base_url(request), view, options.results_type)
