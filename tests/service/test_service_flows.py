"""End to end over real HTTP, real workers and a real Redis: submit, poll, fetch, fail, cancel."""

from __future__ import annotations

import itertools
import json
import time
import zlib
from typing import Any

import numpy as np
import pytest
from geojson_pydantic import FeatureCollection
from rq.job import Job
from rq.serializers import JSONSerializer

from planner_core.model.mission import parse_mission
from planner_core.outputs.geojson import plan_to_geojson
from planner_core.outputs.qgc import read_qgc_plan
from planner_core.pipeline.mission import coordinate_plan
from planner_core.pipeline.uav import plan_uav
from planner_core.problem.scenario import build_scenario

pytestmark = pytest.mark.service


def _offline_geojson(doc: dict[str, Any]) -> dict[str, Any]:
    """What the service must produce: the same library calls with the mission's seed."""
    scenario = build_scenario(parse_mission(doc))
    seed = doc["planner"]["seed"]
    routes = [plan_uav(scenario, u.uav.id, seed) for u in scenario.uavs]
    return plan_to_geojson(coordinate_plan(scenario, routes, seed))


def test_paper_mission_through_the_service(stack: Any, build: Any) -> None:
    doc = build.paper(population=10, iterations=30)
    with stack.client() as c:
        r = c.post("/v1/missions", json=doc)
        assert r.status_code == 202, r.text
        first = r.json()
        mid = first["id"]
        assert r.headers["location"] == f"/v1/missions/{mid}"
        assert first["status"] in ("accepted", "running")
        assert [u["uav_id"] for u in first["uavs"]] == ["uav1", "uav2", "uav3"]

        final = stack.wait(c, mid, {"successful", "failed"})
        assert final["status"] == "successful", final
        assert final["progress"] == 100
        assert final["seed"] == 1
        assert [(u["status"], u["iteration"], u["iterations"]) for u in final["uavs"]] == [
            ("successful", 30, 30)
        ] * 3
        assert all(u["best_cost"] > 0 and u["evaluations"] > 0 for u in final["uavs"])
        assert final["created"] <= final["started"] <= final["finished"]
        rels = {link["rel"]: link["href"] for link in final["links"]}
        assert rels["results"] == f"/v1/missions/{mid}/plan"

        r = c.get(rels["results"])
        assert r.status_code == 200
        assert r.headers["content-type"] == "application/geo+json"
        plan = r.json()
        FeatureCollection.model_validate(plan)  # RFC 7946 structure
        expected = _offline_geojson(doc)
        routes = [f for f in plan["features"] if f["properties"]["kind"] == "route"]
        assert [f["properties"]["uav_id"] for f in routes] == ["uav1", "uav2", "uav3"]
        assert [f["geometry"] for f in plan["features"]] == [
            f["geometry"] for f in expected["features"]
        ]
        assert plan["coordination"] == expected["coordination"]
        assert plan["seed"] == 1

        r = c.get(f"/v1/missions/{mid}/qgc/uav2.plan")
        assert r.status_code == 200
        assert 'filename="paper-3uav-uav2.plan"' in r.headers["content-disposition"]
        qgc = read_qgc_plan(r.text)
        coords = routes[1]["geometry"]["coordinates"]
        assert qgc.shape == (len(coords), 3)
        np.testing.assert_allclose(qgc[:, :2], np.asarray(coords)[:, :2], atol=1e-7)
        assert c.get(f"/v1/missions/{mid}/qgc/uav9.plan").status_code == 404

        r = c.get(f"/v1/missions/{mid}/plan.png")
        assert r.status_code == 200, r.text
        assert r.headers["content-type"] == "image/png"
        assert r.content.startswith(b"\x89PNG\r\n\x1a\n")

        from fastkml import KML  # an independent KML reader

        r = c.get(f"/v1/missions/{mid}/plan.kml")
        assert r.status_code == 200, r.text
        assert r.headers["content-type"].startswith("application/vnd.google-earth.kml+xml")
        marks = {p.name: p for p in KML.from_string(r.content).features[0].features}
        line = np.asarray(marks["route uav2"].geometry.coords)
        np.testing.assert_allclose(line[:, :2], np.asarray(coords)[:, :2], atol=1e-7)
        np.testing.assert_allclose(
            line[:, 2], routes[1]["properties"]["altitudes_msl_m"], atol=0.01
        )


def test_jobs_are_json_with_ids_only_and_a_dependent_fan_in(stack: Any, small_doc: Any) -> None:
    with stack.client() as c:
        mid = c.post("/v1/missions", json=small_doc).json()["id"]
        stack.wait(c, mid, {"successful"})
    redis = stack.redis()
    ids = [f"uavplan-{mid}-plan-0", f"uavplan-{mid}-plan-1", f"uavplan-{mid}-coordinate"]
    for job_id in ids:
        raw = redis.hget(f"rq:job:{job_id}", "data")
        _func, _instance, args, kwargs = json.loads(zlib.decompress(raw))  # JSON, not pickle
        assert kwargs == {}
        assert args[0] == mid and all(isinstance(a, str) for a in args)
    uav0, _, coord = Job.fetch_many(ids, connection=redis, serializer=JSONSerializer)
    assert uav0.func_name == "worker.jobs.plan_uav_job" and uav0.args == [mid, "uav1"]
    assert uav0.timeout == 120 and uav0.result_ttl == 7 * 86400 and uav0.retries_left == 1
    assert coord.func_name == "worker.jobs.coordinate_job"
    assert sorted(coord.dependency_ids) == sorted(ids[:2])
    assert coord.allow_dependency_failures is True
    # The plan and the routes live under the mission's own keys, without a TTL.
    for key in (f"uavplan:mission:{mid}:plan", f"uavplan:mission:{mid}:route:uav1"):
        assert redis.ttl(key) == -1


def test_a_failing_uav_fails_the_mission_with_its_reason(stack: Any, build: Any) -> None:
    # The DEM is valid at submit time and gone when the jobs load it. With three
    # UAVs taking about a second each and two workers, the third job cannot start
    # before the file is deleted, so at least one UAV job fails.
    with stack.client() as c:
        r = c.post(
            "/v1/dems",
            files={"file": ("fragile.asc", build.ascii_grid().encode(), "text/plain")},
        )
        assert r.status_code == 201, r.text
        r = c.post("/v1/missions", json=build.grid_mission("fragile.asc", iterations=8000))
        assert r.status_code == 202, r.text
        stack.take_dem("alice", "fragile.asc")
        mid = r.json()["id"]
        final = stack.wait(c, mid, {"successful", "failed"})
        assert final["status"] == "failed"
        assert "dem.path" in final["message"] and "fragile.asc" in final["message"]
        assert "no DEM named 'fragile.asc'" in final["message"]
        assert str(stack.dem_dir) not in final["message"]  # no server path leaks out
        failed = [u for u in final["uavs"] if u["status"] == "failed"]
        assert failed and all("fragile.asc" in u["message"] for u in failed)
        assert final["message"].split(": ")[0] in [u["uav_id"] for u in failed]
        r = c.get(f"/v1/missions/{mid}/plan")
        assert r.status_code == 409
        assert r.json()["status"] == "failed" and "dem.path" in r.json()["message"]
        # Bad input is final: the failed job was not retried.
        job = Job.fetch(
            f"uavplan-{mid}-plan-{final['uavs'].index(failed[0])}",
            connection=stack.redis(),
            serializer=JSONSerializer,
        )
        assert job.get_status() == "failed"
        assert len([res for res in job.results() if res.type.name == "RETRIED"]) == 0


def test_cancel_stops_running_jobs_and_cancels_the_rest(stack: Any, build: Any) -> None:
    from rq import Worker

    doc = build.paper(population=20, iterations=15000)  # ~10 s a UAV: far from done
    with stack.client() as c:
        mid = c.post("/v1/missions", json=doc).json()["id"]

        def running() -> dict[str, Any] | None:
            body = c.get(f"/v1/missions/{mid}").json()
            busy = [u for u in body["uavs"] if u["status"] == "running" and u["iteration"] > 0]
            return body if body["status"] == "running" and busy else None

        before = build.wait_until(running, 30, "the mission to run")
        assert before["progress"] < 50
        r = c.delete(f"/v1/missions/{mid}")
        assert r.status_code == 200
        assert r.json()["status"] == "dismissed"
        assert {u["status"] for u in r.json()["uavs"]} == {"dismissed"}

        redis = stack.redis()
        ids = [f"uavplan-{mid}-plan-{i}" for i in range(3)] + [f"uavplan-{mid}-coordinate"]

        def halted() -> list[str] | None:
            jobs = Job.fetch_many(ids, connection=redis, serializer=JSONSerializer)
            states = [j.get_status() for j in jobs]
            return states if all(s in ("stopped", "canceled") for s in states) else None

        states = build.wait_until(halted, 10, "the jobs to stop")
        assert states[:2].count("stopped") >= 1 and states[3] == "canceled"
        workers = Worker.all(connection=redis)
        build.wait_until(
            lambda: all(w.get_state() == "idle" for w in Worker.all(connection=redis)),
            10,
            "both workers to be idle again",
        )
        assert len(workers) == 2
        assert c.get(f"/v1/missions/{mid}").json()["status"] == "dismissed"  # sticky
        r = c.get(f"/v1/missions/{mid}/plan")
        assert r.status_code == 409 and r.json()["status"] == "dismissed"
        assert not redis.keys(f"uavplan:mission:{mid}:route:*")
        assert c.delete(f"/v1/missions/{mid}").json()["status"] == "dismissed"  # idempotent


def test_a_time_limit_stop_is_a_result_not_a_dismissal(stack: Any, build: Any) -> None:
    # ~10 s a UAV without the limit; planner.time_limit_s stops each after 1 s. The
    # service must keep those routes (it dropped them as "dismissed" before).
    doc = build.paper(population=20, iterations=15000)
    doc["planner"]["time_limit_s"] = 1.0
    with stack.client() as c:
        mid = c.post("/v1/missions", json=doc).json()["id"]
        final = stack.wait(c, mid, {"successful", "failed", "dismissed"})
        assert final["status"] == "successful", final
        assert {u["status"] for u in final["uavs"]} == {"successful"}
        assert all(0 < u["iteration"] < 15000 for u in final["uavs"]), final["uavs"]
        r = c.get(f"/v1/missions/{mid}/plan")
        assert r.status_code == 200, r.text
        routes = [f for f in r.json()["features"] if f["properties"]["kind"] == "route"]
        assert [f["properties"]["uav_id"] for f in routes] == ["uav1", "uav2", "uav3"]
        for f in routes:
            props = f["properties"]
            assert props["stopped_early"] is True
            assert props["stopped_by"] == "time_limit"
            assert 0 < props["iterations"] < 15000
            assert len(f["geometry"]["coordinates"]) >= 2


def test_idempotency_key(stack: Any, small_doc: Any) -> None:
    headers = {"Idempotency-Key": "order-4711"}
    redis = stack.redis()
    with stack.client("carol") as carol, stack.client("bob") as bob:
        total = carol.get("/v1/missions").json()["total"]
        a = carol.post("/v1/missions", json=small_doc, headers=headers)
        b = carol.post("/v1/missions", json=small_doc, headers=headers)
        assert a.status_code == b.status_code == 202
        assert a.json()["id"] == b.json()["id"]
        assert a.headers["location"] == b.headers["location"]
        assert carol.get("/v1/missions").json()["total"] == total + 1
        mid = a.json()["id"]
        assert len(redis.keys(f"rq:job:uavplan-{mid}-*[0-9e]")) == 3  # 2 UAVs + coordination

        other = dict(small_doc, name="another-name")
        r = carol.post("/v1/missions", json=other, headers=headers)
        assert r.status_code == 422
        assert r.json()["detail"][0]["field"] == "header:Idempotency-Key"

        c = bob.post("/v1/missions", json=small_doc, headers=headers)  # keys are per caller
        assert c.status_code == 202 and c.json()["id"] != mid
        stack.wait(carol, mid, {"successful"})
        stack.wait(bob, c.json()["id"], {"successful"})
        again = carol.post("/v1/missions", json=small_doc, headers=headers)
        assert again.json()["id"] == mid and again.json()["status"] == "successful"


def test_listing_is_newest_first_and_paginated(stack: Any, small_doc: Any) -> None:
    with stack.client("carol") as c:
        names = [f"list-{i}" for i in range(3)]
        ids = [c.post("/v1/missions", json=dict(small_doc, name=n)).json()["id"] for n in names]
        page = c.get("/v1/missions", params={"limit": 2}).json()
        assert [m["id"] for m in page["missions"]] == ids[::-1][:2]
        assert page["limit"] == 2 and page["offset"] == 0 and page["total"] >= 3
        nxt = {link["rel"]: link["href"] for link in page["links"]}["next"]
        assert nxt == "/v1/missions?limit=2&offset=2"
        page2 = c.get(nxt).json()
        assert page2["missions"][0]["id"] == ids[0]
        for mid in ids:
            stack.wait(c, mid, {"successful"})


def test_a_status_request_that_prefers_to_wait_answers_at_each_change(
    stack: Any, small_doc: Any
) -> None:
    answers: list[tuple[dict[str, Any], float]] = []
    with stack.client() as c:
        mid = c.post("/v1/missions", json=small_doc).json()["id"]
        url = f"/v1/missions/{mid}"
        give_up = time.monotonic() + 90
        while not answers or answers[-1][0]["status"] not in ("successful", "failed"):
            assert time.monotonic() < give_up, answers[-1:]
            t0 = time.monotonic()
            r = c.get(url, headers={"Prefer": "wait=5"})
            assert r.status_code == 200, r.text
            assert r.headers["Preference-Applied"] == "wait=5"
            answers.append((r.json(), time.monotonic() - t0))
        assert answers[-1][0]["status"] == "successful"
        # each answer was held until the status changed, or for the whole 5 s
        for (before, _), (after, took) in itertools.pairwise(answers):
            assert after != before or took >= 4.9, (before, after, took)
        assert any(took > 0.04 for _, took in answers[1:])  # it did hold some of them
        # an ended mission is answered at once; a wait it cannot read is no preference
        t0 = time.monotonic()
        r = c.get(url, headers={"Prefer": "wait=5"})
        assert time.monotonic() - t0 < 2.5 and r.json()["status"] == "successful"
        r = c.get(url, headers={"Prefer": "wait=soon"})
        assert r.status_code == 200 and "Preference-Applied" not in r.headers
