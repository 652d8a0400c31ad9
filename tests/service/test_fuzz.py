"""Bad and hostile input over real HTTP: never a 5xx, always a 4xx that names the field and why.

1. schemathesis runs the service's own OpenAPI document against it: every
   operation, at least 1000 generated requests in all (bounded in time), with
   no 5xx and every response matching the schema (status code, content type,
   body, headers), and schema-violating requests rejected with a 4xx;
2. hypothesis properties of the mission document: non-finite numbers, huge
   arrays, negative radii, an empty or duplicated UAV list, positions outside
   the DEM, corrupt and truncated GeoTIFFs, DEM names with ``../`` in them.

The API under test is a private ``uavplan serve`` on the session's Redis with
its own queue, which no worker listens on: a generated mission that happens to
be valid is accepted and stays queued, and uses no CPU.
"""

from __future__ import annotations

import copy
import io
import json
import os
import re
import signal
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from service.auth import owner_of
from tests.processes import free_port

pytestmark = [pytest.mark.service, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
CHRISTMAS_TIF = REPO / "data" / "dem" / "christmas-island" / "ChrismasTerrain.tif"
KEY = "fuzz-test-key-0b7e3c5a91"
#: Requests schemathesis must send in all, and the examples per operation that get there.
MIN_REQUESTS = 1000
EXAMPLES_PER_OPERATION = 30
#: The time schemathesis may take (it stops generating then, and reports; its stateful phase
#: keeps generating, so it always runs to this cap). 25 s gave only 722 requests on a loaded
#: 2-core machine; 60 s leaves room for MIN_REQUESTS under load.
MAX_TIME_S = 60


@dataclass
class FuzzApi:
    base_url: str
    dem_dir: Path
    log: Path

    def client(self) -> httpx.Client:
        return httpx.Client(base_url=self.base_url, headers={"X-API-Key": KEY}, timeout=30)


def small_geotiff(n: int = 32) -> bytes:
    """A valid GeoTIFF: an ``n`` x ``n`` hill at 50 m cells in UTM 33N, strips of 4 rows."""
    import numpy as np
    import rasterio
    from rasterio.transform import from_origin

    y, x = np.mgrid[0:n, 0:n]
    heights = (100.0 * np.exp(-((x - n / 2) ** 2 + (y - n / 2) ** 2) / n)).astype("float32")
    buf = io.BytesIO()
    with rasterio.open(
        buf, "w", driver="GTiff", width=n, height=n, count=1, dtype="float32",
        crs="EPSG:32633", transform=from_origin(400000.0, 5801600.0, 50.0, 50.0),
        blockysize=4,
    ) as ds:  # fmt: skip
        ds.write(heights, 1)
    return buf.getvalue()


@pytest.fixture(scope="module")
def fuzz_api(redis_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[FuzzApi]:
    folder = tmp_path_factory.mktemp("fuzz")
    dem_dir = folder / "dems"
    own = dem_dir / "keys" / owner_of(KEY)  # the key's own DEM folder
    own.mkdir(parents=True)
    (own / "hill.tif").write_bytes(small_geotiff())
    port = free_port()
    env = {
        **os.environ,
        "REDIS_URL": redis_url,
        "UAVPLAN_API_KEYS": KEY,
        "UAVPLAN_DEM_DIR": str(dem_dir),
        "UAVPLAN_QUEUE_NAME": f"fuzz-{uuid.uuid4().hex[:8]}",  # no worker listens here
        "UAVPLAN_MAX_UAVS": "8",
        "UAVPLAN_MAX_WORK": "400000",
        "UAVPLAN_MAX_BODY_BYTES": "262144",
        "UAVPLAN_MAX_DEM_BYTES": "4500000",
        "UAVPLAN_MAX_DEM_CELLS": "1000000",
        "UAVPLAN_DEM_QUOTA_COUNT": "10000",  # the properties upload many DEMs
    }
    env.pop("UAVPLAN_API_KEYS_FILE", None)
    log = folder / "api.log"
    with log.open("wb") as out:
        proc = subprocess.Popen(
            [sys.executable, "-m", "planner_core", "serve", "--host", "127.0.0.1",
             "--port", str(port)],
            env=env, cwd=folder, stdout=out, stderr=subprocess.STDOUT,
        )  # fmt: skip
    api = FuzzApi(f"http://127.0.0.1:{port}", dem_dir, log)
    try:
        deadline = time.monotonic() + 30
        while True:
            if proc.poll() is not None:
                pytest.fail(f"the API exited: {log.read_text()}")
            try:
                if httpx.get(f"{api.base_url}/healthz", timeout=2).status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            if time.monotonic() > deadline:
                pytest.fail("the API did not start")
            time.sleep(0.2)
        yield api
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


# -- 1. schemathesis over the OpenAPI document ------------------------------------------
#: The checks: no 5xx, and every answer as documented (status, content type, headers, body).
CHECKS = ",".join(
    [
        "not_a_server_error",
        "status_code_conformance",
        "content_type_conformance",
        "response_headers_conformance",
        "response_schema_conformance",
    ]
)
_ACCESS = re.compile(r'"(?:GET|POST|PUT|PATCH|DELETE|HEAD|OPTIONS|TRACE) .*" (\d{3})')


def uniform_tuples(node: Any) -> Any:
    """``prefixItems`` whose items are all alike as ``items``: the same schema for JSON.

    schemathesis 4 rewrites ``prefixItems`` (OpenAPI 3.1) into a list-valued
    ``items``, which it then refuses as an invalid schema object, and skips
    those operations (the DEM descriptions' ``bounds``, say).
    """
    if isinstance(node, list):
        return [uniform_tuples(v) for v in node]
    if not isinstance(node, dict):
        return node
    out = {k: uniform_tuples(v) for k, v in node.items()}
    prefix = out.get("prefixItems")
    if isinstance(prefix, list) and prefix and all(p == prefix[0] for p in prefix):
        del out["prefixItems"]
        out["items"] = prefix[0]
    return out


def test_openapi_schemathesis(fuzz_api: FuzzApi, tmp_path: Path) -> None:
    """schemathesis over the service's own OpenAPI document: >= 1000 requests, no 5xx.

    Every operation but ``/readyz`` (whose 503 says that no worker listens on
    this queue, as designed; the Redis-down tests cover it); all of
    schemathesis's phases (examples, coverage, fuzzing, stateful), a fixed
    seed so that CI reproduces a failure, ``MAX_TIME_S`` at most. The
    requests are counted, with their status, from the API's own access log.
    """
    pytest.importorskip("schemathesis")  # the dev extra installs it
    spec = uniform_tuples(httpx.get(f"{fuzz_api.base_url}/openapi.json").json())
    spec_path = tmp_path / "openapi.json"
    spec_path.write_text(json.dumps(spec))
    before = len(fuzz_api.log.read_text(errors="replace").splitlines())
    cmd = [
        sys.executable, "-m", "schemathesis.cli", "run", str(spec_path),
        "--url", fuzz_api.base_url, "-H", f"X-API-Key: {KEY}", "--checks", CHECKS,
        "--exclude-path", "/readyz", "--max-examples", str(EXAMPLES_PER_OPERATION),
        "--seed", "20251212", "--workers", "2", "--max-time", str(MAX_TIME_S),
        "--request-timeout", "20", "--continue-on-failure", "--no-color",
        "--report", "json", "--report-dir", str(tmp_path),
    ]  # fmt: skip
    run = subprocess.run(
        cmd, capture_output=True, text=True, timeout=MAX_TIME_S + 120, cwd=tmp_path
    )
    out = run.stdout + run.stderr
    (report_path,) = tmp_path.glob("json-*.json")
    report = json.loads(report_path.read_text())
    lines = fuzz_api.log.read_text(errors="replace").splitlines()[before:]
    statuses = [int(m.group(1)) for line in lines if (m := _ACCESS.search(line))]
    counts: dict[int, int] = {}
    for code in statuses:
        counts[code] = counts.get(code, 0) + 1
    errors = sum(n for code, n in counts.items() if code >= 500)
    print(
        f"\n[fuzz] schemathesis: {len(statuses)} requests in {report['running_time']:.0f} s, "
        f"{errors} 5xx; by status {sorted(counts.items())}; "
        f"{report['test_cases']['generated']} test cases"
    )
    assert report["failures"] == [], out[-20000:]
    assert report["errors"] == [], out[-20000:]
    assert run.returncode == 0, out[-20000:]
    assert errors == 0, counts
    assert len(statuses) >= MIN_REQUESTS, counts
    assert report["operations"]["tested"] == report["operations"]["selected"], report
    assert "Traceback" not in "\n".join(lines)
    assert KEY not in fuzz_api.log.read_text(errors="replace")  # not even in the access log


# -- 2. properties of the mission document ---------------------------------------------
PROPERTY = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,  # CI sends the same documents every run: a failure reproduces
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@pytest.fixture(scope="module")
def api(fuzz_api: FuzzApi) -> Iterator[httpx.Client]:
    with fuzz_api.client() as c:
        yield c


def base_doc() -> dict[str, Any]:
    """The documented example: two UAVs over a 3 km x 3 km grid DEM (x, y in [0, 3000] m)."""
    from service.examples import EXAMPLE_MISSION

    return copy.deepcopy(EXAMPLE_MISSION)


def numeric_paths(value: Any, prefix: tuple[str | int, ...] = ()) -> list[tuple[str | int, ...]]:
    """Every number's location in a document, e.g. ``('uavs', 0, 'start', 2)``."""
    if isinstance(value, bool):
        return []
    if isinstance(value, int | float):
        return [prefix]
    items = value.items() if isinstance(value, dict) else enumerate(value)
    if isinstance(value, dict | list):
        return [p for k, v in items for p in numeric_paths(v, (*prefix, k))]
    return []


def field_name(path: tuple[str | int, ...]) -> str:
    """``('uavs', 0, 'start', 2)`` -> ``uavs[0].start[2]``: how the API names a field."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


def put(doc: dict[str, Any], path: tuple[str | int, ...], value: Any) -> dict[str, Any]:
    target: Any = doc
    for part in path[:-1]:
        target = target[part]
    target[path[-1]] = value
    return doc


def rejected(r: httpx.Response, field: str, *reason: str) -> None:
    """A 422 whose first item names ``field`` and whose reason holds each of ``reason``."""
    assert r.status_code == 422, (r.status_code, r.text[:500])
    detail = r.json()["detail"]
    assert isinstance(detail, list) and detail
    assert all(set(d) == {"field", "reason"} and d["reason"] for d in detail), detail
    assert detail[0]["field"] == field, detail
    for text in reason:
        assert text in detail[0]["reason"], detail


NUMBERS = numeric_paths(base_doc())


@PROPERTY
@given(path=st.sampled_from(NUMBERS), token=st.sampled_from(["NaN", "Infinity", "-Infinity"]))
def test_non_finite_numbers_are_rejected_naming_the_field(
    api: httpx.Client, path: tuple[str | int, ...], token: str
) -> None:
    text = json.dumps(put(base_doc(), path, float(token.replace("Infinity", "inf"))))
    assert token in text  # sent as the bare JSON token that Python's json writes
    r = api.post("/v1/missions", content=text, headers={"Content-Type": "application/json"})
    rejected(r, field_name(path), "Input should be a finite number")


HUGE = st.one_of(
    st.tuples(st.just("threats"), st.integers(1001, 2500)),
    st.tuples(st.just("uavs"), st.integers(9, 150)),
    st.tuples(st.just("planner.waypoints"), st.integers(501, 10**9)),
    st.tuples(st.just("dem.heights"), st.integers(2, 20)),
    st.tuples(st.just("body"), st.integers(300_000, 3_000_000)),
)


@PROPERTY
@given(case=HUGE)
def test_huge_arrays_are_refused_with_the_field_or_413(
    api: httpx.Client, case: tuple[str, int]
) -> None:
    what, n = case
    doc = base_doc()
    if what == "threats":  # the document allows at most 1000
        doc["threats"] = [doc["threats"][0]] * n
        rejected(api.post("/v1/missions", json=doc), "threats", "at most 1000")
    elif what == "uavs":  # this service plans at most 8 (the document allows 64)
        doc["uavs"] = [dict(doc["uavs"][0], id=f"u{i}") for i in range(n)]
        r = api.post("/v1/missions", json=doc)
        rejected(r, "uavs", "at most 64" if n > 64 else f"{n} UAVs; this service plans at most 8")
    elif what == "planner.waypoints":
        doc["planner"]["waypoints"] = n
        rejected(api.post("/v1/missions", json=doc), "planner.waypoints", "less than or equal")
    elif what == "dem.heights":  # a ragged grid: one row much longer than the others
        doc["dem"]["heights"][1] = [50.0] * (4 + 1000 * n)
        rejected(api.post("/v1/missions", json=doc), "dem.heights", "row 1 has")
    else:  # a body over the limit: 413 before anything is parsed, naming the limit
        doc["dem"]["heights"] = [[0.0] * 4] * (n // 18)
        text = json.dumps(doc)
        assert len(text.encode()) >= n > 262_144
        r = api.post("/v1/missions", content=text, headers={"Content-Type": "application/json"})
        assert r.status_code == 413, r.text[:300]
        assert r.json() == {"detail": "request body too large: the limit is 262,144 bytes"}


RADIUS_PATHS = [
    ("threats", 0, "radius_m"),
    ("threats", 1, "radius_m"),
    ("threats", 1, "height_m"),
    ("dem", "resolution_m"),
    ("uavs", 1, "max_range_m"),
]


@PROPERTY
@given(
    path=st.sampled_from(RADIUS_PATHS),
    value=st.one_of(st.just(0.0), st.floats(max_value=0.0, allow_nan=False, allow_infinity=False)),
)
def test_negative_radii_and_sizes_are_rejected(
    api: httpx.Client, path: tuple[str | int, ...], value: float
) -> None:
    r = api.post("/v1/missions", json=put(base_doc(), path, value))
    rejected(r, field_name(path), "greater than 0")


def test_an_empty_uav_list_is_rejected(api: httpx.Client) -> None:
    rejected(api.post("/v1/missions", json=dict(base_doc(), uavs=[])), "uavs", "at least 1")


UAV_IDS = st.from_regex(r"\A[A-Za-z0-9_.\-]{1,64}\Z", fullmatch=True)


@PROPERTY
@given(ids=st.lists(UAV_IDS, min_size=1, max_size=6, unique=True), data=st.data())
def test_duplicate_uav_ids_are_rejected(
    api: httpx.Client, ids: list[str], data: st.DataObject
) -> None:
    twin = data.draw(st.sampled_from(ids))
    order = data.draw(st.permutations([*ids, twin]))
    doc = base_doc()
    uav = doc["uavs"][0]
    doc["uavs"] = [dict(uav, id=i) for i in order]
    rejected(api.post("/v1/missions", json=doc), "uavs", f"duplicate UAV id {twin!r}")


OUTSIDE = st.one_of(  # the DEM covers x and y in [0, 3000] m
    st.floats(min_value=-1e7, max_value=-1.0), st.floats(min_value=3001.0, max_value=1e7)
)


@PROPERTY
@given(
    which=st.sampled_from([(0, "start"), (0, "goal"), (1, "start"), (1, "goal")]),
    axis=st.sampled_from([0, 1]),
    value=OUTSIDE,
)
def test_positions_outside_the_dem_are_rejected(
    api: httpx.Client, which: tuple[int, str], axis: int, value: float
) -> None:
    i, end = which
    doc = base_doc()
    doc["uavs"][i][end][axis] = value
    r = api.post("/v1/missions", json=doc)
    rejected(r, f"uavs[{i}].{end}", "outside the map")


def _upload(api: httpx.Client, content: bytes, name: str | None = None) -> httpx.Response:
    name = name or f"t-{uuid.uuid4().hex[:12]}.tif"
    return api.post("/v1/dems", files={"file": (name, content, "image/tiff")}, data={"name": name})


GEOTIFF = small_geotiff()


@PROPERTY
@given(cut=st.integers(min_value=1, max_value=len(GEOTIFF) - 1))
def test_truncated_geotiffs_are_rejected(api: httpx.Client, fuzz_api: FuzzApi, cut: int) -> None:
    r = _upload(api, GEOTIFF[:cut])
    rejected(r, "file")
    assert str(fuzz_api.dem_dir) not in r.text  # no server path in the reason
    assert ".upload-" not in r.text  # nor the name of the server's temporary file


@PROPERTY
@given(data=st.data())
def test_corrupt_geotiffs_are_rejected_or_read_as_they_are(
    api: httpx.Client, fuzz_api: FuzzApi, data: st.DataObject
) -> None:
    """Bytes of the header and first tags overwritten: a 422 naming ``file``, or (when
    what was hit does not matter) a DEM that lists like any other; never a 5xx."""
    content = bytearray(GEOTIFF)
    for _ in range(data.draw(st.integers(1, 8))):
        at = data.draw(st.integers(0, 255))
        content[at] = data.draw(st.integers(0, 255))
    name = f"c-{uuid.uuid4().hex[:12]}.tif"
    r = _upload(api, bytes(content), name)
    if r.status_code == 201:
        assert r.json()["name"] == name and r.json()["format"] == "GTiff"
        assert api.get(f"/v1/dems/{name}").status_code == 200
    else:
        rejected(r, "file")
        assert not (fuzz_api.dem_dir / name).exists()
        assert str(fuzz_api.dem_dir) not in r.text and ".upload-" not in r.text


@pytest.mark.parametrize("fraction", [0.001, 0.5, 0.999])
def test_the_real_geotiff_truncated(api: httpx.Client, fraction: float) -> None:
    content = CHRISTMAS_TIF.read_bytes()
    rejected(_upload(api, content[: int(len(content) * fraction)]), "file")


DOTS = st.builds(
    lambda a, b, ext: f"{a}../{b}{ext}",
    st.text("abc./\\", max_size=6),
    st.text("abcdef/.", max_size=12),
    st.sampled_from([".tif", ".asc", ".tiff", ""]),
)


@PROPERTY
@given(name=DOTS)
def test_dem_names_with_dot_dot_slash_are_rejected(
    api: httpx.Client, fuzz_api: FuzzApi, name: str
) -> None:
    doc = dict(base_doc(), dem={"kind": "file", "path": name})
    rejected(api.post("/v1/missions", json=doc), "dem.path")
    r = _upload(api, GEOTIFF, name)
    rejected(r, "name")
    outside = [
        p for p in fuzz_api.dem_dir.parent.rglob("*.tif") if fuzz_api.dem_dir not in p.parents
    ]
    assert outside == []  # nothing was written next to the DEM folder, or above it
