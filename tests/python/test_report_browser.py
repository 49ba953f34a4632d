"""The HTML report in a real browser: Debian's Chromium, headless, driven by Playwright.

It fails (does not skip) without /usr/bin/chromium: scripts/test installs it. The page is
loaded from a file:// URL with every other request refused; any console error or page
error fails the test.
"""

import io
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import servohex as sx
from servohex import report

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def page_path(tmp_path_factory):
    signal = sx.signals.circle()
    runs = [sx.simulate("hahn-map", controller=c, signal=signal, t_end=t_end) for c, t_end in (("PD", 1.0), ("MS", 0.8))]
    return report.write(runs, tmp_path_factory.mktemp("report") / "report.html")


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.exists():
        pytest.fail(f"{CHROMIUM} is missing: apt-get install chromium (scripts/test does, as root or with sudo -n)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield chromium
        chromium.close()


def pixels(locator):
    """The element's screenshot as a grey-level array."""
    return np.asarray(Image.open(io.BytesIO(locator.screenshot())).convert("L"), dtype=np.float64)


def settled(page):
    """Waits until every 3-D view has drawn its current frame and the browser painted it."""
    page.wait_for_function("!window.servohexReport.busy()")
    page.evaluate("new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)))")


def cursor(page, run):
    """The time (s) at which the time cursor of run ``run`` stands, checked against where it
    is drawn: over that time of the plots' time axis (range 0 to the run's end)."""
    line = page.locator(f"#plots-{run} .cursor")
    t = float(line.get_attribute("data-t"))
    area = page.locator(f"#plots-{run} .draglayer .xy .nsewdrag").bounding_box()
    t_end = page.evaluate(f"document.getElementById('plots-{run}').layout.xaxis.range[1]")
    box = line.bounding_box()
    assert box["x"] + box["width"] / 2 == pytest.approx(area["x"] + t / t_end * area["width"], abs=1.5)
    assert box["height"] > 0.8 * page.locator(f"#plots-{run}").bounding_box()["height"]  # over all six rows
    return t


def test_the_report_animates_scrubs_and_shares_one_camera(browser, page_path):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    problems, requests = [], []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))

    def only_the_file(route):
        if route.request.url != page_path.as_uri():
            requests.append(route.request.url)
            route.abort()
        else:
            route.continue_()

    page.route("**/*", only_the_file)
    page.goto(page_path.as_uri())
    page.wait_for_function("window.servohexReport !== undefined")
    settled(page)
    scene = page.locator("#scene-0")
    assert scene.locator("canvas").count() > 0  # a WebGL view, not a fallback message

    # not blank: the platform drawn over the white background
    start = pixels(scene)
    assert start.std() > 10.0
    assert np.mean(start < 200) > 0.02

    # both runs' plots on one time axis: the page's longest run (1 s)
    assert page.evaluate("[0, 1].map((r) => document.getElementById('plots-' + r).layout.xaxis.range)") == [[0.0, 1.0], [0.0, 1.0]]

    # the clock stepped (not played in real time): the slider, the 3-D view and the cursor follow it
    page.evaluate("window.servohexReport.setTime(0.7, false)")
    settled(page)
    state = page.evaluate("window.servohexReport.state")
    times = page.evaluate("JSON.parse(document.getElementById('servohex-data').textContent).runs[0].frames.t")
    assert not state["playing"] and state["t"] == 0.7
    assert float(page.input_value("#time-slider")) == pytest.approx(0.7)
    assert state["frame"][0] == max(k for k, tk in enumerate(times) if tk <= 0.7)  # the last frame at or before the clock
    stepped = pixels(scene)
    assert np.mean(np.abs(stepped - start) > 30) > 0.01  # the table and legs are elsewhere
    assert cursor(page, 0) == times[state["frame"][0]]

    # play: the clock advances frame by frame and the view with it (however fast the browser
    # draws: waited for by frames, not by time)
    page.click("#play")
    # playing, or already at the run's end (which pauses): on a loaded machine one frame can
    # take longer than the 0.3 s left from 0.7 s
    playing, t, label = page.evaluate("[window.servohexReport.state.playing, window.servohexReport.state.t, document.getElementById('play').textContent]")
    assert (playing and "pause" in label) or (t == 1.0 and "play" in label)
    page.wait_for_function(f"window.servohexReport.state.frame[0] >= {state['frame'][0] + 40}", timeout=120_000)
    page.evaluate("window.servohexReport.pause()")  # not the button: the run may have reached its end, which pauses
    settled(page)
    played = page.evaluate("window.servohexReport.state")
    assert not played["playing"] and times[state["frame"][0] + 40] <= played["t"] <= 1.0
    assert float(page.input_value("#time-slider")) == pytest.approx(played["t"])
    assert np.mean(np.abs(pixels(scene) - stepped) > 30) > 0.002
    assert played["t"] - 1.0 / 399 <= cursor(page, 0) <= played["t"]

    # scrub: a click a quarter along the slider puts the clock and both cursors there
    box = page.locator("#time-slider").bounding_box()
    page.mouse.click(box["x"] + 0.25 * box["width"], box["y"] + box["height"] / 2)
    settled(page)
    t = page.evaluate("window.servohexReport.state.t")
    assert t == pytest.approx(0.25, abs=0.03)
    frame_step = 1.0 / 399
    assert t - frame_step <= cursor(page, 0) <= t
    assert t - frame_step <= cursor(page, 1) <= t  # the shorter run too (0.8 s)
    page.mouse.click(box["x"] + box["width"] - 1, box["y"] + box["height"] / 2)
    settled(page)
    assert cursor(page, 1) == pytest.approx(0.8)  # past its end a run shows its last frame

    # one camera: turning the first view turns the second
    page.evaluate("Plotly.relayout('scene-0', {'scene.camera': {eye: {x: 0.2, y: -2.0, z: 0.4}}})")
    page.wait_for_function("document.getElementById('scene-1').layout.scene.camera.eye.y === -2.0")

    # the colour choice redraws the legs by pressure difference, on a scale of its own whose
    # bar stands beside the last view (on this pneumatic table p_I - p_II is nearly F_i / A:
    # the legs keep much the same colour, the bar changes)
    settled(page)
    last = page.locator("#scene-1")
    before = pixels(last)
    page.select_option("#colour", "dp")
    settled(page)
    legs = page.evaluate("document.getElementById('scene-1').data[1].line")
    frames = page.evaluate("JSON.parse(document.getElementById('servohex-data').textContent).runs[1].frames")
    k = page.evaluate("window.servohexReport.state.frame[1]")
    assert k == len(frames["t"]) - 1
    assert legs["color"] == [v for v in frames["dp"][k] for _ in range(3)]  # both ends and the gap of each leg
    assert legs["cmax"] == -legs["cmin"] >= max(abs(v) for v in frames["dp"][k])
    assert legs["colorbar"]["title"]["text"] == "p_I − p_II (bar)"
    assert np.mean(np.abs(pixels(last) - before) > 30) > 0.0005

    assert requests == []
    assert problems == []
    page.close()
