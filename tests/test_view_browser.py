"""The plan's 3-D page in a real browser: Debian's headless Chromium driven by Playwright.

The page opens from file:// with the network off, makes no request but for itself, logs no
error, draws a canvas that is not blank, and the time slider changes the picture; what it
draws at a sample's time is that sample's poses; play moves the time. One browser, one page,
a few seconds. Skipped, with the reason, only where Debian's chromium is not installed
(.ci/run installs it).
"""

import io
import shutil
from pathlib import Path

import numpy as np
import pytest

from hyperjump.planner.app.plan_files import read_csv, write_csv
from hyperjump.planner.app.view import render_html

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
#: Headless on a machine without a GPU or a network: no background connections (they stall
#: on refused connections), WebGL through SwiftShader.
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
]
#: The drawn matrices are float32 (three.js): relative ~1e-7 of the poses' ~0.1 m.
FLOAT32_POSE_TOL = 1e-6
#: Share of the canvas's pixels that must change when the slider moves (dimensionless):
#: the baton turns by tens of degrees between the two times.
MIN_CHANGED_SHARE = 0.005

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not Path(CHROMIUM).exists(),
        reason="Debian's chromium is not installed (.ci/run installs it with apt-get)",
    ),
]


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


@pytest.fixture(scope="module")
def page_file(baton_plan, baton_problem, tmp_path_factory):
    """The baton's page written from its CSV, as ``hyperjump view`` does, and the plan read."""
    folder = tmp_path_factory.mktemp("view")
    csv_path = folder / "baton.csv"
    write_csv(baton_plan, csv_path)
    names = [[j.name for j in f.chain.joints] for f in baton_problem.system.fingers]
    plan = read_csv(csv_path, joint_names=names)
    html = folder / "baton.html"
    html.write_text(render_html(plan, baton_problem), encoding="utf-8")
    return html, plan


def test_the_page_plays_in_headless_chromium(page_file, baton_problem):
    from playwright.sync_api import sync_playwright

    html, plan = page_file
    errors, requests = [], []
    with sync_playwright() as playwright:
        # Playwright starts Chromium with a fresh temporary profile (--user-data-dir) itself
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            context = browser.new_context(offline=True, viewport={"width": 1000, "height": 640})
            page = context.new_page()
            page.set_default_timeout(15_000)  # a broken page fails in seconds, not 30
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda error: errors.append(str(error)))
            page.on("request", lambda request: requests.append(request.url))
            page.goto(html.as_uri())
            page.wait_for_function("Number(document.documentElement.dataset.frames) >= 1")
            assert page.evaluate("hyperjumpView.three") == "187"
            canvas = page.locator("#view canvas")

            # the canvas is not blank: many colours, much of it not the background
            first = _pixels(canvas.screenshot())
            background = first[2, 2]
            drawn = np.any(np.abs(first - background) > 8, axis=2)
            assert drawn.mean() > 0.02
            assert len(np.unique(first.reshape(-1, 3), axis=0)) > 50

            # the slider, moved by the mouse, changes the time, the text and the picture
            box = page.locator("#slider").bounding_box()
            page.mouse.click(box["x"] + 0.31 * box["width"], box["y"] + box["height"] / 2)
            page.wait_for_function("hyperjumpView.time() > 0")
            state = page.evaluate("hyperjumpView.state()")
            t = state["time"]
            span = plan.segments[-1].t[-1]
            assert 0.25 * span < t < 0.37 * span
            page.evaluate("new Promise(requestAnimationFrame)")
            second = _pixels(canvas.screenshot())
            changed = np.any(np.abs(second - first) > 24, axis=2)
            assert changed.mean() > MIN_CHANGED_SHARE
            segment = plan.segments[state["segment"]]
            text = page.locator("#segment").inner_text()
            assert f"{segment.kind.value}" in text
            if segment.released is not None:
                assert f"{plan.finger_names[segment.released]} released" in text

            # at a sample's time the page draws that sample: the object and a fingertip
            jump = next(s for s in plan.segments if s.released == 0)  # f1
            r = len(jump.t) // 2
            page.evaluate(f"hyperjumpView.setTime({float(jump.t[r])!r})")
            for name, expected in (
                ("object", jump.T_PO[r]),
                ("f1", baton_problem.body_poses(jump.q[r], jump.T_PO[r])["f1"]),
            ):
                drawn = np.array(page.evaluate(f"hyperjumpView.nodeMatrix({name!r})"))
                drawn = drawn.reshape(4, 4).T  # three.js is column-major
                np.testing.assert_allclose(drawn, expected, rtol=0, atol=FLOAT32_POSE_TOL)
            markers = page.evaluate("hyperjumpView.markerPositions()")
            assert [marker is not None for marker in markers] == [False, True, True]
            assert "jump, f1 released" in page.locator("#segment").inner_text()
            assert f"{len(plan.segments)}" in page.locator("#heading").inner_text()

            # play moves the time on (only that it moves: no speed is assumed)
            page.locator("#play").click()
            page.wait_for_function(f"hyperjumpView.time() > {float(jump.t[r])!r}")
            page.locator("#play").click()
            data_samples = page.evaluate("hyperjumpView.data.samples.t.length")
            assert data_samples == sum(len(s.t) for s in plan.segments)
        finally:
            browser.close()
    assert errors == []
    assert requests == [html.as_uri()]  # nothing but the page itself
