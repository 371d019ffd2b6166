"""The web viewer, in headless Chromium, shows the recording's blueprint (slow).

Chromium runs with the flags of ``CHROMIUM_ARGS`` (no sandbox, no GPU, no background
networking: the machine has no network). Needs Debian's ``chromium``
(``apt-get install -y chromium``) and the ``playwright`` Python package (``pip install
playwright``; never ``playwright install``). Missing either is a failure, not a skip.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from ports import free_port_pair, wait_port
from synthetic_run import synthetic_run

from anat_mj.model import build
from anat_mj.record.replay import viewer_command, web_url
from anat_mj.record.rerun import write_recording

CHROMIUM_ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
]  # fmt: skip
#: Seconds for the wasm viewer to compile and render with the software rasterizer.
SETTLE_S = 20.0
#: Longest wait for a full render, by the clock (playwright's own waits stretch when the
#: cores are busy): with the other test worker busy on the 2 cores, the software
#: rasterizer has been seen to leave a quarter of the page blank at 20 s, and a single
#: screenshot to take over 30 s (9-10 s on an idle 2-core machine).
RENDER_LIMIT_S = 240.0
#: Longest wait for one screenshot [s]; a screenshot that times out is retried.
SCREENSHOT_TIMEOUT_S = 90.0
#: Seconds between screenshots after the first.
RETRY_S = 5.0


@pytest.mark.slow
def test_web_viewer_shows_the_blueprint(tmp_path: Path) -> None:
    chromium = shutil.which("chromium")
    assert chromium, "chromium not found: run `apt-get install -y chromium`"
    try:
        from playwright.sync_api import TimeoutError as PlaywrightTimeout
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail(f"playwright missing: run `{sys.executable} -m pip install playwright`")
    model = build(trunk=4, wrist=False)
    run = synthetic_run(model, duration=4.0)
    rrd = write_recording(tmp_path, model, run.columns, run.summary, run.scenario_yaml)
    port = free_port_pair()
    env = {**os.environ, "RERUN_ANALYTICS": "off"}
    server = subprocess.Popen(viewer_command([rrd], web=True, port=port), env=env)
    try:
        wait_port(port)
        png = tmp_path / "web_viewer.png"
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1600, "height": 1000})
            start = time.monotonic()
            page.goto(web_url(port))
            page.wait_for_timeout(SETTLE_S * 1000)
            while True:  # the same check each time; only the render gets more time
                try:
                    page.screenshot(path=str(png), timeout=SCREENSHOT_TIMEOUT_S * 1000)
                    failure = _render_failure(png)
                except PlaywrightTimeout as exc:
                    failure = f"no screenshot within {SCREENSHOT_TIMEOUT_S:.0f} s: {exc}"
                waited = time.monotonic() - start
                if failure is None or waited >= RENDER_LIMIT_S:
                    break
                page.wait_for_timeout(RETRY_S * 1000)
            browser.close()
    finally:
        server.terminate()
        server.wait(timeout=10)
    assert failure is None, f"after {waited:.0f} s: {failure}"


def _render_failure(png: Path) -> str | None:
    """None when the page is rendered (not the loading screen: many distinct colours,
    spread over the page), else what is missing."""
    from PIL import Image

    img = np.asarray(Image.open(png).convert("RGB"), dtype=float)
    colours = len(np.unique(img.reshape(-1, 3).astype(np.uint8), axis=0))
    if not (img.std() > 10.0 and colours > 200):
        return f"{png}: std {img.std():.1f}, {colours} colours"
    # content in every quarter of the page (the blueprint fills it), not one centred logo
    h, w = img.shape[0] // 2, img.shape[1] // 2
    quarters = [img[:h, :w], img[:h, w:], img[h:, :w], img[h:, w:]]
    if not all(q.std() > 5.0 for q in quarters):
        return f"{png}: a quarter is blank, stds {[round(q.std(), 1) for q in quarters]}"
    return None
