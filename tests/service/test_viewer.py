"""The mission viewer at ``/viewer/``: its API (examples, hillshades) and a real headless browser.

The browser test drives Debian's ``chromium`` through ``chromium-driver`` with
selenium against the real stack of ``conftest.py`` (Redis, two workers, the
API): it enters a key, sees a validation error per field, submits a bundled
example with fewer iterations, waits for ``successful``, checks the drawing
(every route, the threats, the terrain, the markers following the time
slider, the altitude profile and its marker), downloads the GeoJSON,
cancels a second mission, and saves a screenshot (``viewer.png`` in the
test's temporary folder; also copied to ``$UAVPLAN_VIEWER_SCREENSHOT`` when
that is set, e.g. ``docs/viewer.png``).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import shutil
import struct
import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.service

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
WINDOW = (1400, 900)
#: The example the browser submits, and the budget it lowers it to.
EXAMPLE = "paper-3uav"
POPULATION, ITERATIONS = 20, 60


def _png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    return width, height


def _upload(c: Any, name: str, data: bytes) -> Any:
    return c.post("/v1/dems", files={"file": (name, data, "application/octet-stream")})


# -- the page and the API it uses (no browser) -------------------------------------------------
def test_page_and_assets_are_served_without_a_key(stack: Any) -> None:
    with stack.client(None) as c:
        r = c.get("/viewer/")
        assert r.status_code == 200
        assert r.headers["content-type"].startswith("text/html")
        csp = r.headers["content-security-policy"]
        assert "script-src 'self'" in csp and "connect-src 'self'" in csp
        assert '<script type="module" src="app.js">' in r.text and 'id="time-slider"' in r.text
        # app.js and every module it imports, transitively, are served as JavaScript
        seen, todo = set(), ["app.js"]
        while todo:
            name = todo.pop()
            js = c.get(f"/viewer/{name}")
            assert js.status_code == 200, name
            assert js.headers["content-type"].startswith("text/javascript")
            seen.add(name)
            todo += [m for m in re.findall(r"from '\./([a-z-]+\.js)';", js.text) if m not in seen]
        assert {"state.js", "api.js", "map.js", "panels.js"} <= seen
        files = {p.name for p in (Path(__file__).parents[2] / "service" / "viewer").glob("*.js")}
        assert seen == files  # no module left unused
        assert c.get("/viewer/style.css").headers["content-type"].startswith("text/css")
        assert c.get("/viewer/index.py").status_code == 404
        assert c.get("/viewer/..%2Fapp.py").status_code == 404
        r = c.get("/viewer", follow_redirects=False)
        assert (r.status_code, r.headers["location"]) == (308, "/viewer/")
        assert c.get("/v1/examples").status_code == 401


def test_examples_list_the_runnable_missions(stack: Any, build: Any) -> None:
    with stack.client("carol") as c:
        body = c.get("/v1/examples").json()
        assert body["limits"] == {"max_uavs": 8, "max_work": 400000}
        ex = {e["id"]: e for e in body["examples"]}
        assert body["examples"][0]["id"] == "two-uavs-over-a-hill"
        assert {"paper-1uav", "paper-3uav", "christmas-island"} <= set(ex)
        p3 = ex["paper-3uav"]
        assert p3["available"] and p3["note"] is None
        assert p3["summary"] == (
            "3 UAVs · synthetic DEM 500 x 500 km · 5 threats · population 30 x 1000 iterations"
        )
        assert p3["mission"] == json.loads((EXAMPLES / "paper-3uav.json").read_text())
        if not (stack.dems_of("carol") / "ChrismasTerrain.tif").exists():
            xmas = ex["christmas-island"]
            assert not xmas["available"]
            assert "upload the DEM ChrismasTerrain.tif" in xmas["note"]
        if not build.christmas_tif.exists():
            return
        r = _upload(c, "ChrismasTerrain.tif", build.christmas_tif.read_bytes())
        assert r.status_code in (201, 409), r.text
        xmas = {e["id"]: e for e in c.get("/v1/examples").json()["examples"]}["christmas-island"]
        assert xmas["available"]
        assert xmas["mission"]["dem"]["path"] == "ChrismasTerrain.tif"  # a name, not a path
        # the uploaded DEM's own hillshade, in its CRS (EPSG:28348): pixel centres, 5 m cells
        meta = c.get("/v1/dems/ChrismasTerrain.tif/hillshade").json()
        assert meta["frame"] == "dem"
        assert meta["bounds"] == pytest.approx([566712.5, 8838247.5, 571932.5, 8842637.5])
        assert (meta["width"], meta["height"]) == (1024, 861)  # 1045 x 879 points, capped
        png = c.get(meta["url"])
        assert png.headers["content-type"] == "image/png"
        assert _png_size(png.content) == (1024, 861)
        assert c.get("/v1/dems/nope.tif/hillshade.png").status_code == 404


def test_hillshade_of_a_mission_is_in_its_frame_and_owner_only(
    stack: Any, build: Any, small_doc: dict[str, Any]
) -> None:
    with stack.client("carol") as c, stack.client("bob") as other:
        mid = c.post("/v1/missions", json=small_doc).json()["id"]
        meta = c.get(f"/v1/missions/{mid}/hillshade").json()
        # a 4 x 4 grid at 1 km: bounds 0..3 km, resampled up to 256 pixels a side
        assert meta == {
            "bounds": [0.0, 0.0, 3000.0, 3000.0],
            "frame": "mission",
            "width": 256,
            "height": 256,
            "elevation_m": meta["elevation_m"],
            "url": f"/v1/missions/{mid}/hillshade.png",
        }
        lo, hi = meta["elevation_m"]
        assert 0.0 <= lo < 1.0 and hi == pytest.approx(100.0)
        r = c.get(meta["url"])
        assert r.status_code == 200 and r.headers["content-type"] == "image/png"
        assert r.headers["x-hillshade-bounds"] == "0.0,0.0,3000.0,3000.0"
        assert _png_size(r.content) == (256, 256)
        again = c.get(meta["url"], headers={"If-None-Match": r.headers["etag"]})
        assert again.status_code == 304 and again.content == b""
        assert other.get(f"/v1/missions/{mid}/hillshade").status_code == 404
        assert other.get(f"/v1/missions/{mid}/hillshade.png").status_code == 404
        assert c.get("/v1/missions/" + "0" * 32 + "/hillshade").status_code == 404
        # the plan's frame bounds are the same numbers: routes can be drawn on the image
        stack.wait(c, mid, {"successful"})
        plan = c.get(f"/v1/missions/{mid}/plan").json()
        assert plan["frame"]["terrain_bounds"] == meta["bounds"]
        assert c.delete(f"/v1/missions/{mid}").status_code == 200
        gone = c.get(f"/v1/missions/{mid}/hillshade")
        assert gone.status_code == 409 and gone.json()["status"] == "dismissed"


def test_hillshade_of_a_file_dem_mission(stack: Any, build: Any) -> None:
    name = f"viewer-{uuid.uuid4().hex[:8]}.asc"
    with stack.client("carol") as c:
        assert _upload(c, name, build.ascii_grid().encode()).status_code == 201
        # 21 x 21 points of 100 m from (400000, 5800000): pixel centres 50 m in
        expected = [400050.0, 5800050.0, 402050.0, 5802050.0]
        assert c.get(f"/v1/dems/{name}/hillshade").json()["bounds"] == pytest.approx(expected)
        doc = build.grid_mission(name, iterations=5, n_uavs=1)  # no origin: frame = the CRS
        mid = c.post("/v1/missions", json=doc).json()["id"]
        meta = c.get(f"/v1/missions/{mid}/hillshade").json()
        assert meta["bounds"] == pytest.approx(expected)
        assert (meta["width"], meta["height"]) == (256, 256)
        stack.wait(c, mid, {"successful", "failed"})
        assert c.get(f"/v1/missions/{mid}/plan").json()["frame"]["terrain_bounds"] == (
            pytest.approx(meta["bounds"])
        )


def test_hillshade_cache_renders_once_per_key_and_stays_bounded() -> None:
    import numpy as np

    from planner_core.model.terrain import Terrain
    from planner_core.outputs.hillshade import HillshadeParams, hillshade
    from service.hillshades import HillshadeCache

    calls: list[str] = []

    def render(key: str) -> Any:
        calls.append(key)
        return hillshade(Terrain(np.zeros((2, 2)), 0, 0, 1, 1), HillshadeParams(min_pixels=8))

    one = len(render("probe").to_png())
    calls.clear()
    cache = HillshadeCache(max_bytes=2 * one)  # room for two images
    a = cache.get_or_render("a", lambda: render("a"))
    assert cache.get_or_render("a", lambda: render("a")) is a
    cache.get_or_render("b", lambda: render("b"))
    cache.get_or_render("a", lambda: render("a"))  # a is now the most recent
    cache.get_or_render("c", lambda: render("c"))  # evicts b, the least recent
    cache.get_or_render("a", lambda: render("a"))
    cache.get_or_render("b", lambda: render("b"))
    assert calls == ["a", "b", "c", "b"]
    assert (a.width, a.height, a.bounds) == (8, 8, (0.0, 0.0, 1.0, 1.0))


# -- the browser -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
        pytest.skip("Debian's chromium and chromium-driver are not installed")
    folder = tmp_path_factory.mktemp("chromium")
    downloads = folder / "downloads"
    downloads.mkdir()
    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for arg in (
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-dev-shm-usage",
        f"--user-data-dir={folder / 'profile'}",
        f"--window-size={WINDOW[0]},{WINDOW[1]}",
    ):
        opts.add_argument(arg)
    opts.add_experimental_option(
        "prefs",
        {"download.default_directory": str(downloads), "download.prompt_for_download": False},
    )
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    service = Service(executable_path=str(CHROMEDRIVER), log_output=str(folder / "driver.log"))
    driver = webdriver.Chrome(service=service, options=opts)
    try:
        driver.set_page_load_timeout(30)
        driver.set_script_timeout(30)
        driver.execute_cdp_cmd(
            "Browser.setDownloadBehavior", {"behavior": "allow", "downloadPath": str(downloads)}
        )
        # the page's viewport exactly WINDOW, whatever the window decorations
        driver.execute_cdp_cmd(
            "Emulation.setDeviceMetricsOverride",
            {"width": WINDOW[0], "height": WINDOW[1], "deviceScaleFactor": 1, "mobile": False},
        )
        driver.downloads = downloads  # type: ignore[attr-defined]
        yield driver
    finally:
        driver.quit()


def _wait(driver: Any, check: Any, timeout: float, what: str) -> Any:
    from selenium.common.exceptions import StaleElementReferenceException, TimeoutException
    from selenium.webdriver.support.ui import WebDriverWait

    try:
        return WebDriverWait(driver, timeout, poll_frequency=0.1, ignored_exceptions=[
            StaleElementReferenceException]).until(lambda d: check(d))  # fmt: skip
    except TimeoutException:
        logs = "\n".join(str(e) for e in driver.get_log("browser"))
        pytest.fail(f"timed out after {timeout} s waiting for {what}\nbrowser log:\n{logs}")


def _markers(driver: Any) -> dict[str, tuple[float, float, str]]:
    out = driver.execute_script(
        "return [...document.querySelectorAll('#markers .uav-marker')].map(g => "
        "[g.dataset.uav, +g.dataset.x, +g.dataset.y, g.dataset.state]);"
    )
    return {u: (x, y, s) for u, x, y, s in out}


def _profile_marker(driver: Any) -> tuple[float, float]:
    """Distance flown and altitude of the profile's marker (frame metres)."""
    d, z = driver.execute_script(
        "const m = document.getElementById('profile-marker'); return [+m.dataset.d, +m.dataset.z];"
    )
    return d, z


def _severe(driver: Any) -> list[str]:
    """Console errors, except the refused key's 401 and the invalid mission's 422 (on purpose)."""
    expected = ("status of 401 (Unauthorized)", "status of 422 (Unprocessable")
    return [
        e["message"]
        for e in driver.get_log("browser")
        if e["level"] == "SEVERE" and not any(x in e["message"] for x in expected)
    ]


def test_the_whole_job_in_a_real_browser(
    stack: Any, build: Any, browser: Any, tmp_path: Path
) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import Select

    d = browser
    find = d.find_element
    d.get(f"{stack.base_url}/viewer/")
    assert "mission viewer" in d.title

    # a wrong key is refused, the right one lists the missions
    find(By.ID, "api-key").send_keys("not-a-key-of-this-service")
    find(By.ID, "key-use").click()
    _wait(d, lambda d: "not accepted" in find(By.ID, "key-state").text, 10, "the key refusal")
    find(By.ID, "api-key").clear()
    find(By.ID, "api-key").send_keys(build.keys["carol"])
    find(By.ID, "key-use").click()
    _wait(d, lambda d: find(By.ID, "key-state").text == "key accepted", 10, "the key")
    assert (
        d.execute_script("return sessionStorage.getItem('uavplan.apiKey')") == build.keys["carol"]
    )
    _wait(d, lambda d: find(By.ID, "submit-view").is_displayed(), 5, "the submit form")

    # pick the example, lower its budget in the form: the JSON follows
    _wait(d, lambda d: len(find(By.ID, "example-select").find_elements(By.TAG_NAME, "option")) > 3,
          10, "the examples")  # fmt: skip
    Select(find(By.ID, "example-select")).select_by_value(EXAMPLE)
    assert "3 UAVs" in find(By.ID, "example-note").text
    assert find(By.ID, "f-iterations").get_attribute("value") == "1000"
    for field, value in (("f-population", "0"), ("f-iterations", str(ITERATIONS))):
        box = find(By.ID, field)
        box.send_keys(Keys.CONTROL, "a")
        box.send_keys(value)
    doc = json.loads(find(By.ID, "mission-json").get_attribute("value"))
    assert (doc["planner"]["population"], doc["planner"]["iterations"]) == (0, ITERATIONS)

    # the API's validation error is shown next to its field
    find(By.ID, "submit-mission").click()
    _wait(d, lambda d: find(By.ID, "submit-errors").is_displayed(), 10, "the validation errors")
    rows = [r.text for r in find(By.ID, "submit-error-rows").find_elements(By.TAG_NAME, "tr")]
    assert any(r.startswith("planner.population ") for r in rows), rows
    assert "invalid" in find(By.ID, "f-population").get_attribute("class")
    box = find(By.ID, "f-population")
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys(str(POPULATION))

    # submit for real and wait for the plan
    find(By.ID, "submit-mission").click()
    _wait(d, lambda d: find(By.ID, "mission-view").is_displayed(), 10, "the mission view")
    _wait(d, lambda d: find(By.ID, "m-status").text == "successful", 60, "status successful")
    mid = d.execute_script("return document.querySelector('#mission-list .selected').dataset.id")
    with stack.client("carol") as c:
        plan = c.get(f"/v1/missions/{mid}/plan").json()
    assert plan["mission"]["planner"]["iterations"] == ITERATIONS
    routes = {
        f["properties"]["uav_id"]: f["properties"]
        for f in plan["features"]
        if f["properties"]["kind"] == "route"
    }
    assert list(routes) == ["uav1", "uav2", "uav3"]

    # every route drawn with all its waypoints, threats to scale, the terrain under them
    _wait(d, lambda d: len(d.find_elements(By.CSS_SELECTOR, "#routes polyline.route")) == 3, 10,
          "the routes")  # fmt: skip
    drawn = d.execute_script(
        "return [...document.querySelectorAll('#routes polyline.route')].map(p => "
        "[p.dataset.uav, p.points.numberOfItems, p.getBBox().width * p.getBBox().height]);"
    )
    assert [u for u, _, _ in drawn] == list(routes)
    for uav, n_points, area in drawn:
        assert n_points == len(routes[uav]["waypoints_frame"])
        assert area > 0
    _wait(d, lambda d: d.find_elements(By.ID, "hillshade"), 10, "the hillshade")
    assert find(By.ID, "hillshade").get_attribute("href").startswith("blob:")
    threats = d.find_elements(By.CSS_SELECTOR, "#threats circle.threat")
    assert len(threats) == 5
    assert len(d.find_elements(By.CSS_SELECTOR, "#threats circle.threat-no_fly")) == 1
    # scale: map pixels per metre from the terrain image, the same for a threat's radius
    k = d.execute_script(
        "const i = document.getElementById('hillshade'); return i.width.baseVal.value / 500000;"
    )
    sam2 = d.find_element(By.CSS_SELECTOR, '#threats circle[data-name="sam2"]')
    assert float(sam2.get_attribute("r")) == pytest.approx(50000 * k, rel=1e-6)
    assert len(d.find_elements(By.CSS_SELECTOR, "#endpoints path.start")) == 3
    assert len(d.find_elements(By.CSS_SELECTOR, "#endpoints path.goal")) == 3
    assert len(d.find_elements(By.CSS_SELECTOR, "#convergence polyline.curve")) == 3
    progress = find(By.ID, "progress-rows").text
    assert progress.count(f"{ITERATIONS} / {ITERATIONS}") == 3 and "successful" in progress
    assert find(By.CSS_SELECTOR, "#feasibility .feas-table").is_displayed()
    assert find(By.CSS_SELECTOR, "#coordination .headline").text

    # the time slider moves the markers: at t = 0 every UAV at its start, at the end at its goal
    starts = {
        f["properties"]["uav_id"]: f["properties"]["position_frame"]
        for f in plan["features"]
        if f["properties"]["kind"] == "start"
    }
    goals = {
        f["properties"]["uav_id"]: f["properties"]["position_frame"]
        for f in plan["features"]
        if f["properties"]["kind"] == "goal"
    }
    at0 = _markers(d)
    for uav, (x, y, _) in at0.items():
        assert (x, y) == pytest.approx(tuple(starts[uav][:2]), abs=0.01)
    # the altitude profile of the first UAV: the terrain, the route and the min-AGL lines
    assert find(By.ID, "profile-block").is_displayed()
    assert Select(find(By.ID, "profile-uav")).first_selected_option.text == "uav1"
    for cls in ("terrain", "route", "min-agl"):
        box = d.execute_script(
            f"const p = document.querySelector('#profile path.{cls}'); "
            "const b = p.getBBox(); return [p.getAttribute('d').length, b.width, b.height];"
        )
        assert box[0] > 100 and box[1] > 300, (cls, box)  # drawn across the chart
    prof = routes["uav1"]["profile"]
    assert _profile_marker(d) == pytest.approx(
        (0.0, routes["uav1"]["waypoints_frame"][0][2]), abs=0.1
    )
    slider = find(By.ID, "time-slider")
    label0 = find(By.ID, "time-label").text
    ActionChains(d).move_to_element(slider).click().perform()  # the middle of the track
    value = int(slider.get_attribute("value"))
    assert 300 < value < 700
    mid_t = _markers(d)
    assert find(By.ID, "time-label").text != label0
    for uav in routes:
        assert math.dist(mid_t[uav][:2], at0[uav][:2]) > 1000.0  # moved (frame metres)
        assert mid_t[uav][2] in ("flying", "arrived")
    mid_d, mid_z = _profile_marker(d)  # the profile's marker moved with the slider
    assert 0.1 * prof["distance_m"][-1] < mid_d < 0.9 * prof["distance_m"][-1]
    assert min(prof["terrain_m"]) < mid_z < max(prof["altitude_m"]) + 0.1
    coordinated = all(r["vertex_times_s"] for r in routes.values())
    if coordinated:  # a common arrival: nobody is there before the others
        assert {s for _, _, s in mid_t.values()} == {"flying"}
        assert "arrive together" in find(By.CSS_SELECTOR, "#coordination .headline").text
    shot = tmp_path / "viewer.png"
    slider.send_keys(Keys.END)
    end = _markers(d)
    for uav, (x, y, state) in end.items():
        assert (x, y) == pytest.approx(tuple(goals[uav][:2]), abs=0.01)
        assert state == "arrived"
    assert _profile_marker(d)[0] == pytest.approx(prof["distance_m"][-1], abs=0.5)
    Select(find(By.ID, "profile-uav")).select_by_value("uav3")  # another UAV, at the slider's time
    assert d.execute_script(
        "return document.querySelector('#profile path.route').dataset.uav") == "uav3"  # fmt: skip
    assert _profile_marker(d)[0] == pytest.approx(
        routes["uav3"]["profile"]["distance_m"][-1], abs=0.5
    )
    # the picture for the README: the UAVs en route, two thirds of the way
    d.execute_script(
        "const s = document.getElementById('time-slider'); s.value = 640;"
        "s.dispatchEvent(new Event('input'));"
    )
    d.execute_script("document.activeElement.blur();")
    time.sleep(0.3)
    assert d.save_screenshot(str(shot))
    target = os.environ.get("UAVPLAN_VIEWER_SCREENSHOT")
    if target:
        shutil.copyfile(shot, target)

    # downloads: the GeoJSON plan and a QGroundControl plan, byte for byte what the API gives
    find(By.ID, "dl-geojson").click()
    name = f"{plan['mission']['name']}.geojson"
    got = _wait(d, lambda d: _downloaded(d.downloads / name), 10, "the GeoJSON download")
    assert json.loads(got) == plan
    find(By.CSS_SELECTOR, '#dl-plans button[data-uav="uav2"]').click()
    got = _wait(d, lambda d: _downloaded(d.downloads / "paper-3uav-uav2.plan"), 10, "the .plan")
    assert json.loads(got)["fileType"] == "Plan"

    # cancel a running mission: a big budget, cancelled from its page
    find(By.ID, "new-mission").click()
    Select(find(By.ID, "example-select")).select_by_value(EXAMPLE)
    box = find(By.ID, "f-iterations")
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys("10000")  # 30 x 10000 = 300000 <= this stack's 400000
    # edited in the document as a user would: the paper's encoding runs every iteration
    # (the default guide refinement ends at a stall, long before 10000)
    doc_box = find(By.ID, "mission-json")
    doc = json.loads(doc_box.get_attribute("value"))
    doc["planner"]["encoding"] = "axis"
    d.execute_script("arguments[0].value = arguments[1];", doc_box, json.dumps(doc, indent=2))
    find(By.ID, "submit-mission").click()
    _wait(d, lambda d: find(By.ID, "m-cancel").is_displayed(), 10, "the cancel button")

    # while it runs: the progress per UAV moves and the live convergence curves grow
    def iterations(d: Any) -> list[int]:
        cells = d.find_elements(By.CSS_SELECTOR, "#progress-rows tr td:nth-child(3)")
        return [int(c.text.split("/")[0]) for c in cells]

    first = _wait(d, lambda d: (its := iterations(d)) and max(its) > 0 and its, 30, "progress")
    _wait(d, lambda d: max(iterations(d)) > max(first), 15, "the progress to move on")
    _wait(d, lambda d: d.find_elements(By.CSS_SELECTOR, "#convergence polyline.curve"), 10,
          "live convergence curves")  # fmt: skip
    assert find(By.ID, "m-status").text == "running"
    assert len(d.find_elements(By.CSS_SELECTOR, "#threats circle.threat")) == 5  # from the doc
    assert len(d.find_elements(By.CSS_SELECTOR, "#endpoints path.start")) == 3
    _wait(d, lambda d: d.find_elements(By.ID, "hillshade"), 10, "the terrain while running")
    assert d.save_screenshot(str(tmp_path / "viewer-running.png"))
    find(By.ID, "m-cancel").click()
    d.switch_to.alert.accept()
    _wait(d, lambda d: find(By.ID, "m-status").text == "dismissed", 10, "status dismissed")
    assert "cancelled" in find(By.ID, "m-message").text
    assert not find(By.ID, "m-cancel").is_displayed()
    _wait(d, lambda d: d.execute_script(
        "const s = document.querySelector('#mission-list .selected'); return s && s.dataset.status;"
    ) == "dismissed", 10, "the list to show it dismissed")  # fmt: skip

    assert _severe(d) == []


def _downloaded(path: Path) -> str | None:
    with contextlib.suppress(OSError):
        if path.is_file() and not path.with_name(path.name + ".crdownload").exists():
            text = path.read_text()
            return text or None
    return None


def test_airspace_zones_in_a_real_browser(stack: Any, browser: Any) -> None:
    """The viewer's modules read zone features and draw a mission's zones as polygons."""
    d = browser
    d.get(f"{stack.base_url}/viewer/")
    ring = [[1000.0, 1000.0], [3000.0, 1000.0], [3000.0, 3000.0], [1000.0, 3000.0]]
    hole = [[1500.0, 1500.0], [2000.0, 1500.0], [2000.0, 2000.0]]
    doc = {
        "threats": [
            {"kind": "zone", "name": "ctr", "polygon": ring, "holes": [hole], "lower_m": 0,
             "lower_ref": "agl", "upper_m": 1200, "upper_ref": "msl"},
            {"kind": "no_fly", "name": "cyl", "center": [4000, 4000], "radius_m": 300,
             "height_m": 500},
        ],
        "uavs": [{"id": "u1", "start": [0, 0, 100], "goal": [5000, 5000, 100]}],
    }  # fmt: skip
    plan = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "geometry": None, "properties": {
                "kind": "zone", "name": "ed1", "polygon_frame": ring, "holes_frame": [],
                "lower_m": 30.48, "lower_ref": "agl", "upper_m": None, "upper_ref": "msl"}},
        ],
    }  # fmt: skip
    out = d.execute_async_script(
        """
        const [doc, plan, done] = arguments;
        Promise.all([import('./map.js'), import('./plan.js')]).then(([m, p]) => {
          const parsed = p.readPlan(plan);
          m.drawMap({ doc, order: ['u1'] });
          const paths = [...document.querySelectorAll('#threats path.zone')].map((e) =>
            [e.dataset.name, e.getAttribute('d').split('M').length - 1,
             e.querySelector('title').textContent]);
          done({ zones: parsed.zones, paths,
                 circles: document.querySelectorAll('#threats circle.threat').length });
        }).catch((e) => done({ error: String(e) }));
        """,
        doc,
        plan,
    )
    assert "error" not in out, out
    assert out["zones"] == [{"name": "ed1", "rings": [ring], "limits": "30.48 m AGL - unlimited"}]
    assert out["paths"] == [["ctr", 2, "ctr: airspace zone, 0 m AGL - 1200 m MSL"]]
    assert out["circles"] == 1


def test_a_line_of_sight_radar_s_seen_area_in_a_real_browser(stack: Any, browser: Any) -> None:
    """A real plan of the masked valley: the viewer draws the radar's seen area it carries."""
    from planner_core.model.mission import load_mission
    from planner_core.outputs.geojson import plan_to_geojson
    from planner_core.pipeline.mission import Overrides, plan_mission

    example = EXAMPLES / "masked-valley.json"
    plan = plan_mission(
        load_mission(example), example.parent, overrides=Overrides(None, 0, 20, None), workers=1
    )
    doc = json.loads(json.dumps(plan_to_geojson(plan)))
    radar = next(f["properties"] for f in doc["features"] if f["properties"].get("coverage_frame"))
    d = browser
    d.get(f"{stack.base_url}/viewer/")
    out = d.execute_async_script(
        """
        const [plan, done] = arguments;
        Promise.all([import('./map.js'), import('./plan.js')]).then(([m, p]) => {
          const parsed = p.readPlan(plan);
          m.drawMap({ plan: parsed, order: parsed.routes.map((r) => r.uav) });
          const polys = [...document.querySelectorAll('#threats polygon.coverage')];
          const points = (e) => e.getAttribute('points').split(' ').length;
          done({ polys: polys.map((e) => [e.dataset.name, points(e),
                                          e.querySelector('title').textContent]),
                 routes: parsed.routes.length });
        }).catch((e) => done({ error: String(e) }));
        """,
        doc,
    )
    assert "error" not in out, out
    assert out["routes"] == 1
    rings = radar["coverage_frame"]
    assert rings, radar
    assert [(n, k) for n, k, _ in out["polys"]] == [(radar["name"], len(r)) for r in rings]
    for _, _, title in out["polys"]:
        assert title.startswith(f"{radar['name']}: seen at ") and title.endswith("(line of sight)")
