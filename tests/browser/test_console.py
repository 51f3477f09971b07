"""The console (GET /) in a real browser: Debian's chromium driven by Playwright.

The server is a real ``zonoplan serve`` started by ``.ci/browser.sh``, which passes its
address in ``ZONOPLAN_URL`` and the binary in ``ZONOPLAN_BIN`` (the CLI is the reference
for e_p). Each test opens a fresh page, records every request the page makes and checks at
the end that none left the server's origin. Screenshots are written to ``target/browser/``.

Run with ``bash .ci/browser.sh``.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import time
from pathlib import Path
from urllib.parse import urlsplit

import pytest
from playwright.sync_api import Page, expect, sync_playwright

from holding_proxy import HoldingProxy

REPO = Path(__file__).resolve().parents[2]
SHOTS = REPO / "target" / "browser"
BASE = os.environ.get("ZONOPLAN_URL", "http://127.0.0.1:8080")
BIN = os.environ.get("ZONOPLAN_BIN", str(REPO / "target" / "debug" / "zonoplan"))

# wall-0.15: h = 0.1 s, 3 s, so K = 30 steps and 31 sets X_0..X_30.
WALL = "wall-0.15"
WALL_SETS = 31
HORIZON = 4
# 1000 s at h = 0.1 s: K = 10,000 steps (the documented maximum), 10,001 sets.
LONG_DURATION = "1000"
LONG_SETS = 10_001
# The motion-model presets (docs/motion-models.md): omni-doorway runs 10 s and dynamic-discs
# 16 s at h = 0.1 s, both with N = 20.
OMNI = "omni-doorway"
OMNI_SETS = 101
DYNAMIC = "dynamic-discs"
DYNAMIC_SETS = 161
MODEL_HORIZON = 20
# Waits in the browser: generous, since CI shares two cores (they bound a hang, they are
# not measurements).
RUN_TIMEOUT_MS = 60_000
LONG_TIMEOUT_MS = 180_000


@pytest.fixture(scope="module")
def browser():
    chromium = shutil.which("chromium")
    assert chromium, "Debian's chromium is not on PATH (.ci/browser.sh installs it)"
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        yield b
        b.close()


class Requests:
    """Every URL the page asked for."""

    def __init__(self, page: Page, base: str):
        self.base = base
        self.urls: list[str] = []
        page.on("request", lambda r: self.urls.append(r.url))

    def assert_same_origin(self):
        origin = urlsplit(self.base)
        foreign = []
        for url in self.urls:
            u = urlsplit(url)
            if u.scheme == "data":
                continue
            # A download's object URL is blob:<origin>/<uuid>, of the page's own origin.
            inner = urlsplit(url[len("blob:"):]) if u.scheme == "blob" else u
            if (inner.scheme, inner.netloc) != (origin.scheme, origin.netloc):
                foreign.append(url)
        assert self.urls, "the page made no request at all"
        assert not foreign, f"requests outside {self.base}: {foreign}"


def open_console(browser, base: str):
    """A fresh page on the console at `base`; yields it, then checks it threw nothing."""
    context = browser.new_context(viewport={"width": 1280, "height": 800}, accept_downloads=True)
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    # console.error messages, for the tests that expect none (a refused request logs one).
    page.console_errors = []
    page.on("console", lambda m: m.type == "error" and page.console_errors.append(m.text))
    page.requests = Requests(page, base)
    page.goto(base + "/")
    expect(page.locator(f"#scenario-select option[value='{WALL}']")).to_have_count(1)
    yield page
    context.close()
    assert not errors, f"uncaught errors in the page: {errors}"


@pytest.fixture
def page(browser):
    yield from open_console(browser, BASE)


@pytest.fixture
def proxy():
    """A proxy in front of the server that can hold a session's stream mid-way."""
    u = urlsplit(BASE)
    p = HoldingProxy((u.hostname, u.port))
    yield p
    p.close()


@pytest.fixture
def held_page(browser, proxy):
    """A console page served through `proxy`: its session replies stop after 256 KiB (a
    few hundred steps of the 10,000) until the test releases them."""
    proxy.hold_sessions_after(256 * 1024)
    yield from open_console(browser, proxy.url)


def shot(page: Page, name: str, **kw) -> Path:
    SHOTS.mkdir(parents=True, exist_ok=True)
    path = SHOTS / f"{name}.png"
    page.screenshot(path=str(path), **kw)
    return path


def run_and_wait(page: Page, sets: int, timeout: int = RUN_TIMEOUT_MS):
    page.click("#run-button")
    expect(page.locator("#layer-sets polygon.set")).to_have_count(sets, timeout=timeout)
    expect(page.locator("#run-button")).to_be_enabled(timeout=timeout)


def cli_e_p(scenario: str, *flags: str) -> str:
    """e_p as `zonoplan simulate` prints it ("e_p = 0.02846 m at ...")."""
    out = subprocess.run(
        [BIN, "simulate", "--scenario", scenario, *flags],
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
    ).stdout
    m = re.search(r"^e_p = ([0-9.]+) m", out, re.M)
    assert m, f"no e_p line in:\n{out}"
    return m.group(1)


def metric(page: Page, key: str, run: str = "current") -> str:
    return page.inner_text(f"#metrics [data-metric='{key}'][data-run='{run}']").strip()


def move_slider(page: Page, k: int):
    slider = page.locator("#step-slider")
    slider.focus()
    slider.press("Home")
    for _ in range(k):
        slider.press("ArrowRight")


def zoom_at_tube(page: Page, clicks: int = 6):
    """Wheel-zooms around the drawn plan tube (the wheel zooms about the pointer)."""
    canvas = page.locator("#canvas")
    before = canvas.get_attribute("viewBox")
    box = page.locator("#layer-tube polyline.tube-centres").bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    for _ in range(clicks):
        page.mouse.wheel(0, -100)
    expect(canvas).not_to_have_attribute("viewBox", before)


def test_wall_run_matches_the_cli_and_shows_a_plan_tube(page: Page):
    page.select_option("#scenario-select", WALL)
    assert page.input_value("#horizon-input") == str(HORIZON)
    run_and_wait(page, WALL_SETS)
    assert metric(page, "min_position_error") == cli_e_p(WALL)
    assert metric(page, "steps") == str(WALL_SETS - 1)
    shot(page, "wall-0.15")

    # The slider, moved by keyboard, shows step 12's plan: N + 1 predicted sets and as many
    # model-error sets, and its inputs in the table.
    assert page.locator("#layer-tube polygon").count() == 2 * (HORIZON + 1)  # step 0 after the run
    move_slider(page, 12)
    expect(page.locator("#step-label")).to_contain_text("k = 12")
    expect(page.locator("#layer-tube polygon.tube")).to_have_count(HORIZON + 1)
    expect(page.locator("#layer-tube polygon.model-error")).to_have_count(HORIZON + 1)
    expect(page.locator("#inputs-table tbody tr")).to_have_count(HORIZON)
    expect(page.locator("#layer-sets polygon.set.current")).to_have_attribute("data-k", "12")
    zoom_at_tube(page)
    # "Fit step" frames the step's set and its predicted sets.
    page.click("#zoom-step")
    shot(page, "plan-tube")

    # A second run in another mode keeps the first one drawn faintly, and both metrics show.
    page.select_option("#mode-select", "sound")
    run_and_wait(page, WALL_SETS)
    expect(page.locator("#layer-previous polygon.set")).to_have_count(WALL_SETS)
    assert metric(page, "min_position_error", "previous") == cli_e_p(WALL)
    assert metric(page, "min_position_error") == cli_e_p(WALL, "--error-bound", "sound")
    move_slider(page, 12)
    page.click("#zoom-step")
    shot(page, "compare-tight-sound")
    page.requests.assert_same_origin()


def test_an_obstacle_on_the_start_is_a_422_naming_the_field(page: Page):
    page.select_option("#scenario-select", WALL)
    run_and_wait(page, WALL_SETS)
    page.click("#add-disc")
    # The new disc is drawn where the view's centre is; dragging it moves its centre.
    disc = page.locator("#layer-obstacles circle.obstacle")
    expect(disc).to_have_count(1)
    before = float(page.input_value("#obstacle-0-cx"))
    box = disc.bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] / 2 - 40, box["y"] + box["height"] / 2, steps=5)
    page.mouse.up()
    assert float(page.input_value("#obstacle-0-cx")) < before

    for field, value in (("cx", "0"), ("cy", "0"), ("radius", "0.05")):
        page.fill(f"#obstacle-0-{field}", value)
    page.click("#run-button")
    error = page.locator("#error")
    expect(error).to_be_visible(timeout=RUN_TIMEOUT_MS)
    expect(error).to_contain_text("422")
    expect(error.locator("li[data-pointer='/obstacles/0']")).to_contain_text("start set")
    # A refused run leaves the last good run on the canvas.
    expect(page.locator("#layer-sets polygon.set")).to_have_count(WALL_SETS)
    shot(page, "obstacle-422")

    # Deleting the obstacle makes the request valid again.
    page.click("#obstacle-0-delete")
    run_and_wait(page, WALL_SETS)
    expect(error).to_be_hidden()
    page.requests.assert_same_origin()


def test_downloads_carry_the_edited_request(page: Page, tmp_path: Path):
    page.select_option("#scenario-select", WALL)
    page.fill("#wall-x_max", "0.19")
    page.fill("#waypoints-input", "0.1 1\n0.15 2")
    page.select_option("#measurement-select", "intersect")
    page.fill("#seed-input", "7")
    page.check("#failure-toggle")
    page.fill("#failure-step", "12")
    page.select_option("#failure-mode", "zero")
    with page.expect_download() as d:
        page.click("#download-request")
    req = json.loads(Path(d.value.path()).read_text())
    assert req["scenario"] == WALL
    assert req["walls"]["x_max"] == 0.19
    assert req["path"]["waypoints"] == [[0.1, 1], [0.15, 2]]
    assert "reference" not in req
    assert req["measurement"]["update"] == "intersect" and req["measurement"]["seed"] == 7
    assert req["failure"] == {"at_step": 12, "mode": "zero"}

    run_and_wait(page, WALL_SETS)
    with page.expect_download() as d:
        page.click("#download-session")
    session = json.loads(Path(d.value.path()).read_text())
    assert len(session["steps"]) == WALL_SETS - 1
    assert session["metrics"]["steps"] == WALL_SETS - 1
    assert session["steps"][-1]["applied"] == "failure"
    assert "true_state" in session["steps"][0]
    assert metric(page, "min_position_error") == f"{session['metrics']['min_position_error']:.5f}"

    with page.expect_download() as d:
        page.click("#download-svg")
    figure = Path(d.value.path()).read_text()
    assert figure.lstrip().startswith("<svg") or figure.lstrip().startswith("<?xml")
    assert "</svg>" in figure
    page.requests.assert_same_origin()


def test_passive_safety_is_a_preset_toggle_and_reaches_the_request(page: Page, tmp_path: Path):
    # The passive-safety preset opens with the toggle on; its request and its session reply
    # carry the constraint, and switching it off sends `enabled: false`.
    page.select_option("#scenario-select", "passive-wall")
    expect(page.locator("#passive-toggle")).to_be_checked()
    page.fill("#passive-horizon", "0.4")
    with page.expect_download() as d:
        page.click("#download-request")
    req = json.loads(Path(d.value.path()).read_text())
    assert req["config"]["passive_safety"]["failures"] == ["stuck", "zero", "nominal"]
    assert req["config"]["passive_safety"]["horizon"] == 0.4
    run_and_wait(page, 31)
    with page.expect_download() as d:
        page.click("#download-session")
    session = json.loads(Path(d.value.path()).read_text())
    assert session["passive_safety"] == {"failures": ["nominal", "zero", "stuck"], "horizon": 0.4}
    assert session["metrics"]["violations"] == 0
    page.uncheck("#passive-toggle")
    with page.expect_download() as d:
        page.click("#download-request")
    req = json.loads(Path(d.value.path()).read_text())
    assert req["config"]["passive_safety"] == {"enabled": False}
    # A preset without it sends nothing.
    page.select_option("#scenario-select", WALL)
    expect(page.locator("#passive-toggle")).not_to_be_checked()
    with page.expect_download() as d:
        page.click("#download-request")
    assert "passive_safety" not in json.loads(Path(d.value.path()).read_text())["config"]
    page.requests.assert_same_origin()


def test_a_path_at_a_speed_reaches_the_request_and_its_metrics_show(page: Page):
    # The path-speed preset opens with its speed; the request carries it, the run shows the
    # path metrics, and an empty field sends the waypoints without a speed.
    page.select_option("#scenario-select", "path-speed")
    expect(page.locator("#path-speed")).to_have_value("0.4")
    with page.expect_download() as d:
        page.click("#download-request")
    req = json.loads(Path(d.value.path()).read_text())
    assert req["path"]["speed"] == 0.4
    assert req["path"]["waypoints"] == [[0.3, 0.6], [0, 1.2], [0.3, 1.8]]
    run_and_wait(page, 81)
    with page.expect_download() as d:
        page.click("#download-session")
    session = json.loads(Path(d.value.path()).read_text())
    t = session["metrics"]["time_to_path_end"]
    assert t is not None and metric(page, "time_to_path_end") == f"{t:.2f}"
    assert metric(page, "max_path_distance") == f"{session['metrics']['max_path_distance']:.4f}"
    page.fill("#path-speed", "")
    with page.expect_download() as d:
        page.click("#download-request")
    assert "speed" not in json.loads(Path(d.value.path()).read_text())["path"]
    # A preset without a path shows no path metrics.
    page.select_option("#scenario-select", WALL)
    expect(page.locator("#path-speed")).to_have_value("")
    page.requests.assert_same_origin()


def test_the_vehicle_body_is_drawn_at_every_set(page: Page):
    # diff-drive-discs has a 10 cm disc footprint: each X_k gets its body as a circle of that
    # radius at the set's centre; a preset without one draws none.
    page.select_option("#scenario-select", "diff-drive-discs")
    page.fill("#duration-input", "2")
    run_and_wait(page, 21)
    bodies = page.locator("#layer-sets circle.body")
    expect(bodies).to_have_count(21)
    assert float(bodies.first.get_attribute("r")) == 0.1
    page.select_option("#scenario-select", WALL)
    run_and_wait(page, 31)
    expect(page.locator("#layer-sets .body")).to_have_count(0)
    page.requests.assert_same_origin()


def test_the_model_picker_reaches_the_request_and_the_steps_report_the_steering(
    page: Page, tmp_path: Path
):
    # ackermann-turn opens with its car; the request carries it and every step of the run
    # reports a steering angle within the car's; a unicycle preset sends no model, and
    # picking the car there sends the page's wheelbase and steering.
    page.select_option("#scenario-select", "ackermann-turn")
    expect(page.locator("#model-select")).to_have_value("ackermann")
    expect(page.locator("#wheelbase-input")).to_have_value("0.25")
    with page.expect_download() as d:
        page.click("#download-request")
    req = json.loads(Path(d.value.path()).read_text())
    assert req["config"]["model"] == {"kind": "ackermann", "wheelbase": 0.25, "max_steering": 0.55}
    page.fill("#duration-input", "2")
    run_and_wait(page, 21)
    with page.expect_download() as d:
        page.click("#download-session")
    session = json.loads(Path(d.value.path()).read_text())
    assert len(session["steps"]) == 20
    assert all(abs(s["steering"]) <= 0.55 + 1e-12 for s in session["steps"])
    assert session["metrics"]["violations"] == 0
    page.select_option("#scenario-select", WALL)
    expect(page.locator("#model-select")).to_have_value("unicycle")
    expect(page.locator("#wheelbase-input")).to_be_disabled()
    with page.expect_download() as d:
        page.click("#download-request")
    assert "model" not in json.loads(Path(d.value.path()).read_text())["config"]
    page.select_option("#model-select", "ackermann")
    page.fill("#wheelbase-input", "0.3")
    with page.expect_download() as d:
        page.click("#download-request")
    req = json.loads(Path(d.value.path()).read_text())
    assert req["config"]["model"] == {"kind": "ackermann", "wheelbase": 0.3, "max_steering": 0.55}
    page.requests.assert_same_origin()


def download_json(page: Page, button: str) -> dict:
    with page.expect_download() as d:
        page.click(button)
    return json.loads(Path(d.value.path()).read_text())


def input_names(page: Page) -> list[str]:
    """The input rows of the chart and the table's head, as the page labels them."""
    chart = [t.strip() for t in page.locator("#inputs-chart text.u-name").all_text_contents()]
    table = [t.strip() for t in page.locator("#inputs-table thead th").all_text_contents()]
    return chart, table


def body_points(page: Page, k: int) -> list[list[float]]:
    points = page.locator(f"#layer-sets polygon.body[data-k='{k}']").get_attribute("points")
    return [[float(v) for v in p.split(",")] for p in points.split()]


def placed(vertices, pose):
    """The footprint's vertices at pose (x, y, θ): turned by θ, moved to (x, y)."""
    x, y, theta = pose[:3]
    c, s = math.cos(theta), math.sin(theta)
    return [[x + c * a - s * b, y + s * a + c * b] for a, b in vertices]


def assert_generic_controls(page: Page, model: str):
    """The unicycle-only controls are off, with the note saying why; the figure is on."""
    expect(page.locator("#model-select")).to_have_value(model)
    note = page.locator("#model-note")
    expect(note).to_be_visible()
    expect(note).not_to_contain_text("SVG figure")
    expect(note).to_contain_text("passive safety")
    expect(page.locator("#download-svg")).to_be_enabled()
    expect(page.locator("#passive-toggle")).to_be_disabled()
    expect(page.locator("#passive-toggle")).not_to_be_checked()
    expect(page.locator("#mode-select option[value='thesis']")).to_be_disabled()


# Fields of the unicycle's config that omni and unicycle_dynamic refuse (docs/motion-models.md).
UNICYCLE_ONLY = ("input_limits", "operating_point", "passive_safety", "acceleration_limits")


def test_omni_doorway_runs_from_the_page_with_its_inputs_and_body(page: Page):
    # The omni preset opens with its model; the request carries its U (three inputs) and its
    # heading bound and nothing of the unicycle's; the run ends with no violation, and the
    # step panel names v_x, v_y and ω.
    page.select_option("#scenario-select", OMNI)
    assert_generic_controls(page, "omni")
    expect(page.locator("#model-note")).to_contain_text("v_x (m/s), v_y (m/s), ω (rad/s)")
    req = download_json(page, "#download-request")
    assert req["config"]["model"] == {"kind": "omni", "heading": [-0.1, 0.1]}
    assert req["config"]["input_bounds"] == {"lower": [-0.5, -0.5, -1], "upper": [0.5, 0.5, 1]}
    assert not set(UNICYCLE_ONLY) & set(req["config"]), req["config"]
    run_and_wait(page, OMNI_SETS)
    assert metric(page, "violations") == "0"
    assert metric(page, "steps") == str(OMNI_SETS - 1)
    expect(page.locator("#error")).to_be_hidden()
    move_slider(page, 30)
    expect(page.locator("#step-label")).to_contain_text("k = 30")
    assert input_names(page) == (["v_x", "v_y", "ω"], ["j", "v_x (m/s)", "v_y (m/s)", "ω (rad/s)"])
    expect(page.locator("#inputs-table tbody tr")).to_have_count(MODEL_HORIZON)
    assert page.locator("#inputs-table tbody tr").first.locator("td").count() == 4
    expect(page.locator("#inputs-chart rect.u-mark.applied")).to_have_count(3)
    expect(page.locator("#step-info")).to_contain_text(re.compile(r"v_x -?\d+\.\d{4}, v_y -?\d+\.\d{4}, ω -?\d"))
    expect(page.locator("#layer-tube polygon.tube")).to_have_count(MODEL_HORIZON + 1)
    shot(page, "omni-doorway")

    # The polygon body at every set, turned by the set's heading: measured with `intersect`
    # (seed 3), whose estimates move θ within the preset's ±0.1 rad.
    page.select_option("#measurement-select", "intersect")
    page.fill("#seed-input", "3")
    run_and_wait(page, OMNI_SETS)
    assert metric(page, "violations") == "0"
    expect(page.locator("#layer-sets polygon.body")).to_have_count(OMNI_SETS)
    session = download_json(page, "#download-session")
    vertices = [[0.25, -0.4], [0.25, 0.4], [-0.25, 0.4], [-0.25, -0.4]]
    turned = [s for s in session["steps"] if abs(s["state"]["center"][2]) > 0.05]
    assert turned, "no set turned by more than 0.05 rad"
    for step in (turned[0], turned[-1], session["steps"][0]):
        want = placed(vertices, step["state"]["center"])
        got = body_points(page, step["k"])
        assert all(abs(a - b) < 1e-9 for p, q in zip(got, want) for a, b in zip(p, q)), (step["k"], got, want)
    # The figure of the same run, the model named and its inputs charted.
    with page.expect_download() as d:
        page.click("#download-svg")
    figure = Path(d.value.path()).read_text()
    assert "</svg>" in figure
    assert "Closed-loop session (omni)" in figure
    assert "lateral speed v_y" in figure
    assert page.console_errors == []
    page.requests.assert_same_origin()


def test_dynamic_discs_runs_from_the_page_with_its_accelerations_and_speed(page: Page):
    # The dynamic unicycle's preset: five states, inputs (a, α). The request carries its U and
    # its speed and yaw-rate bounds; the run follows the path with no violation; the step
    # panel names a and α and shows the state's v and ω; the disc body is at every set.
    page.select_option("#scenario-select", DYNAMIC)
    assert_generic_controls(page, "unicycle_dynamic")
    req = download_json(page, "#download-request")
    assert req["config"]["model"] == {"kind": "unicycle_dynamic", "speed": [0, 1], "yaw_rate": [-1, 1]}
    assert req["config"]["input_bounds"] == {"lower": [-1, -2.84], "upper": [0.3, 2.84]}
    assert not set(UNICYCLE_ONLY) & set(req["config"]), req["config"]
    assert len(req["measurement"]["generators"]) == 5
    run_and_wait(page, DYNAMIC_SETS)
    assert metric(page, "violations") == "0"
    assert metric(page, "time_to_path_end") != "never"
    move_slider(page, 40)
    expect(page.locator("#step-label")).to_contain_text("k = 40")
    assert input_names(page) == (["a", "α"], ["j", "a (m/s²)", "α (rad/s²)"])
    expect(page.locator("#inputs-table tbody tr")).to_have_count(MODEL_HORIZON)
    session = download_json(page, "#download-session")
    centre = session["steps"][40]["state"]["center"]
    assert len(centre) == 5 and centre[3] > 0.1, centre  # under way
    info = page.locator("#step-info")
    expect(info).to_contain_text(f"v {centre[3]:.4f}, ω {centre[4]:.4f}")
    expect(info).to_contain_text(re.compile(r": a -?\d+\.\d{4}, α -?\d"))
    bodies = page.locator("#layer-sets circle.body")
    expect(bodies).to_have_count(DYNAMIC_SETS)
    body = page.locator("#layer-sets circle.body[data-k='40']")
    assert float(body.get_attribute("r")) == 0.1
    assert abs(float(body.get_attribute("cx")) - centre[0]) < 1e-9
    assert abs(float(body.get_attribute("cy")) - centre[1]) < 1e-9
    shot(page, "dynamic-discs")
    # The brake failure from the picker: from step 30 the vehicle decelerates to a stop and
    # stays there (it does not reverse).
    page.check("#failure-toggle")
    page.fill("#failure-step", "30")
    page.select_option("#failure-mode", "brake")
    run_and_wait(page, DYNAMIC_SETS)
    session = download_json(page, "#download-session")
    after = session["steps"][30:]
    assert all(s["applied"] == "failure" for s in after)
    speeds = [s["state"]["center"][3] for s in after]
    assert speeds[0] > 0.1 and abs(speeds[-1]) < 0.02 and min(speeds) > -0.02, speeds
    assert page.console_errors == []
    page.requests.assert_same_origin()


def test_a_unicycle_preset_runs_as_omni_and_as_the_dynamic_unicycle(page: Page):
    # Picking a new model on a unicycle preset sends that model's config with the default U
    # (the server keeps the preset's world, step and horizon) and runs; picking the
    # unicycle again gives its controls back.
    page.select_option("#scenario-select", WALL)
    page.select_option("#mode-select", "thesis")
    page.check("#passive-toggle")
    page.select_option("#model-select", "omni")
    assert_generic_controls(page, "omni")
    expect(page.locator("#mode-select")).to_have_value("tight")
    expect(page.locator("#model-note")).to_contain_text("default")
    req = download_json(page, "#download-request")
    assert req["config"]["model"] == {"kind": "omni"}
    assert req["config"]["input_bounds"] == {"lower": [-0.5, -0.5, -1], "upper": [0.5, 0.5, 1]}
    assert not set(UNICYCLE_ONLY) & set(req["config"]), req["config"]
    run_and_wait(page, WALL_SETS)
    expect(page.locator("#error")).to_be_hidden()
    assert metric(page, "violations") == "0"
    move_slider(page, 12)
    assert input_names(page)[0] == ["v_x", "v_y", "ω"]
    expect(page.locator("#inputs-table tbody tr")).to_have_count(HORIZON)

    # The dynamic unicycle has five states: the preset's three-state G_M is left to the server.
    page.select_option("#model-select", "unicycle_dynamic")
    req = download_json(page, "#download-request")
    assert req["config"]["model"] == {"kind": "unicycle_dynamic"}
    assert req["config"]["input_bounds"] == {"lower": [-1, -2.84], "upper": [0.3, 2.84]}
    assert "generators" not in req["measurement"]
    run_and_wait(page, WALL_SETS)
    expect(page.locator("#error")).to_be_hidden()
    assert metric(page, "violations") == "0"
    assert metric(page, "violations", "previous") == "0"
    move_slider(page, 12)
    assert input_names(page)[0] == ["a", "α"]
    expect(page.locator("#step-info")).to_contain_text(re.compile(r"θ -?\d+\.\d{4}, v -?\d"))

    page.select_option("#model-select", "unicycle")
    expect(page.locator("#model-note")).to_be_hidden()
    expect(page.locator("#download-svg")).to_be_enabled()
    expect(page.locator("#passive-toggle")).to_be_enabled()
    expect(page.locator("#mode-select option[value='thesis']")).to_be_enabled()
    req = download_json(page, "#download-request")
    assert "model" not in req["config"] and "input_bounds" not in req["config"]
    assert len(req["measurement"]["generators"]) == 3
    run_and_wait(page, WALL_SETS)
    move_slider(page, 12)
    assert input_names(page)[0] == ["v", "ω"]
    assert page.console_errors == []
    page.requests.assert_same_origin()


def test_keyboard_and_a_narrow_window(page: Page):
    canvas = page.locator("#canvas")
    before = canvas.get_attribute("viewBox")
    canvas.focus()
    canvas.press("+")
    assert canvas.get_attribute("viewBox") != before
    # Every control can be reached with Tab: focus lands on the run button from the form.
    page.focus("#duration-input")
    for _ in range(12):
        if page.evaluate("document.activeElement.id") == "run-button":
            break
        page.keyboard.press("Tab")
    assert page.evaluate("document.activeElement.id") == "run-button"
    page.keyboard.press("Enter")
    # The first preset, `default`, also runs 3 s at h = 0.1 s.
    expect(page.locator("#layer-sets polygon.set")).to_have_count(WALL_SETS, timeout=RUN_TIMEOUT_MS)
    page.set_viewport_size({"width": 600, "height": 900})
    # Nothing wider than the window: one column.
    assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth")
    shot(page, "narrow", full_page=True)
    page.requests.assert_same_origin()


def test_a_ten_thousand_step_stream_draws_incrementally(held_page: Page, proxy: HoldingProxy):
    page = held_page
    page.select_option("#scenario-select", WALL)
    page.fill("#duration-input", LONG_DURATION)
    sets = page.locator("#layer-sets polygon.set")
    started = time.monotonic()
    page.click("#run-button")
    expect(sets.first).to_be_attached(timeout=RUN_TIMEOUT_MS)
    first = time.monotonic() - started
    # The proxy keeps the rest of the stream back: the page has what came before.
    assert proxy.holding.wait(RUN_TIMEOUT_MS / 1000), "the stream never reached the hold"
    # While the stream runs the page answers: a script evaluates and a click is handled (the
    # view zooms), before the last set has arrived.
    canvas = page.locator("#canvas")
    before = canvas.get_attribute("viewBox")
    page.click("#zoom-out")
    drawn_meanwhile = page.evaluate("document.querySelectorAll('#layer-sets polygon.set').length")
    assert canvas.get_attribute("viewBox") != before
    assert 0 < drawn_meanwhile < LONG_SETS, drawn_meanwhile
    assert page.is_disabled("#run-button"), "the run is still streaming"
    proxy.release()
    expect(sets).to_have_count(LONG_SETS, timeout=LONG_TIMEOUT_MS)
    last = time.monotonic() - started
    expect(page.locator("#run-button")).to_be_enabled(timeout=LONG_TIMEOUT_MS)
    assert metric(page, "steps") == str(LONG_SETS - 1)
    print(
        f"\n10,000-step session: first set after {first:.2f} s, last (10,001st) set after "
        f"{last:.2f} s; {drawn_meanwhile} sets drawn when the page answered mid-stream; "
        f"page status: {page.inner_text('#run-status')}; server elapsed_ms "
        f"{metric(page, 'elapsed_ms')}"
    )
    shot(page, "ten-thousand-steps")
    page.requests.assert_same_origin()


def test_stop_ends_a_streaming_run(held_page: Page, proxy: HoldingProxy):
    page = held_page
    page.select_option("#scenario-select", WALL)
    page.fill("#duration-input", LONG_DURATION)
    page.click("#run-button")
    sets = page.locator("#layer-sets polygon.set")
    expect(sets.first).to_be_attached(timeout=RUN_TIMEOUT_MS)
    assert proxy.holding.wait(RUN_TIMEOUT_MS / 1000), "the stream never reached the hold"
    page.click("#stop-button")
    expect(page.locator("#run-button")).to_be_enabled(timeout=RUN_TIMEOUT_MS)
    expect(page.locator("#run-status")).to_contain_text("stopped after")
    kept = sets.count()
    assert 0 < kept < LONG_SETS
    # The sets drawn so far stay and can be inspected; no metrics without a summary.
    move_slider(page, 1)
    expect(page.locator("#step-label")).to_contain_text("k = 1")
    assert page.locator("#metrics [data-run='current']").count() == 0
    expect(page.locator("#error")).to_be_hidden()
    page.requests.assert_same_origin()
