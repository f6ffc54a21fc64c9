"""The exported page and the live stream in a real (headless) Chromium: the arm is drawn
in its link colours, moves between two animation times, and the page fetches nothing."""

from __future__ import annotations

import io
import json
import threading
import time

import numpy as np
import pytest
from PIL import Image

from twolink_pin import Spring, TwoLinkParameters, load_arm
from twolink_pin.simulation.motion import simulate
from twolink_pin.viz import LiveViewer, export_html, play
from twolink_pin.viz.browser import Browser, find_chromium
from twolink_pin.viz.scene import TIME_PATH, ArmScene, Command

from .cli_processes import DEADLINE

pytestmark = pytest.mark.skipif(find_chromium() is None, reason="needs Debian's chromium (CI installs it in .ci/run)")

BLUE = (38, 99, 199)  # link1 of the shipped two-link URDF, (0.15, 0.39, 0.78)
ORANGE = (230, 115, 26)  # link2, (0.90, 0.45, 0.10)


def _pixels(png: bytes, rgb: tuple[int, int, int], tol: float = 60.0) -> np.ndarray:
    """(row, col) of the pixels within ``tol`` of the hue-normalised colour ``rgb``.

    Shading scales a surface's colour, so pixels are compared after dividing by their
    brightness (max channel)."""
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)
    peak = img.max(axis=2, keepdims=True)
    norm = 255.0 * img / np.maximum(peak, 1.0)
    target = 255.0 * np.array(rgb) / max(rgb)
    close = (np.linalg.norm(norm - target, axis=2) < tol) & (peak[..., 0] > 60)
    return np.argwhere(close)


def _centroid(points: np.ndarray) -> np.ndarray:
    return points.mean(axis=0)


@pytest.fixture(scope="module")
def paper_page(tmp_path_factory):
    arm = load_arm(TwoLinkParameters.paper("printed"))
    run = simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 3.0, samples=277)
    path = tmp_path_factory.mktemp("page") / "paper.html"
    export_html(arm, run, path)
    return path


def test_page_draws_the_arm_moving_and_fetches_nothing(paper_page, tmp_path):
    with Browser() as browser:
        browser.open(paper_page.as_uri() + "#t=0.5")
        browser.wait_for("window.twolink && document.body.dataset.ready === '1'")
        opened_at = browser.evaluate("window.twolink.drawn()")  # the #t=0.5 fragment seeks, paused
        pane = browser.evaluate(
            "(() => { const r = document.getElementById('scene-pane').getBoundingClientRect();"
            " return {x: r.x, y: r.y, width: r.width, height: r.height}; })()")
        title, controls = (browser.evaluate(f"(() => {{ const r = document.querySelector('{sel}')"
                                            ".getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; })()")
                           for sel in ("#side h1", ".dg.main"))
        shots, cursors, readouts = [], [], []
        for t in (0.5, 2.0):
            assert browser.evaluate(f"window.twolink.seek({t}); window.twolink.drawn()") == pytest.approx(t, abs=1e-3)
            shots.append(browser.screenshot(clip=pane))
            cursors.append(float(browser.evaluate("document.querySelector('.cursor').getAttribute('x1')")))
            readouts.append(browser.evaluate("document.getElementById('time-readout').textContent"))
        (tmp_path / "t0.5.png").write_bytes(shots[0])
        (tmp_path / "t2.0.png").write_bytes(shots[1])
        clicked = time.monotonic()
        browser.evaluate("window.twolink.seek(0.5); document.getElementById('play-button').click()")
        playing_at = browser.wait_for("window.twolink.time() > 0.9 && window.twolink.time()", timeout=DEADLINE)
        wall = time.monotonic() - clicked
        requests = list(browser.requests)
        errors = [c for c in browser.console if c.startswith("exception")]
    assert not errors, errors
    assert opened_at == pytest.approx(0.5, abs=1e-3)
    assert readouts == ["t = 0.50 s", "t = 2.00 s"]
    # meshcat's "Open Controls" bar sits in the scene's top right corner, clear of the title
    assert controls[2] == pytest.approx(pane["x"] + pane["width"], abs=1) and controls[1] == pytest.approx(pane["y"])
    assert controls[2] <= title[0] or controls[3] <= title[1]
    assert cursors[1] > cursors[0]  # the plot cursor follows the animation time
    # The play button runs the animation on the browser's clock: it moves on, and never
    # ahead of the wall clock (however slowly a loaded machine draws its frames).
    assert 0.9 < playing_at <= 0.5 + wall + 0.1
    for rgb in (BLUE, ORANGE):
        a, b = _pixels(shots[0], rgb), _pixels(shots[1], rgb)
        assert len(a) > 300 and len(b) > 300, f"link colour {rgb} not drawn: {len(a)}, {len(b)} pixels"
        assert np.linalg.norm(_centroid(a) - _centroid(b)) > 15, f"link colour {rgb} did not move"
    page = paper_page.as_uri()
    fetched = [r.url for r in requests if not r.url.startswith(page) and not r.url.startswith(("data:", "blob:"))]
    assert fetched == []
    assert sum(r.url.startswith(page) for r in requests) == 1  # the page itself, once


def _wait_drawn_at(browser: Browser, path: str, matrix: list[float]) -> None:
    """Wait until meshcat's page has scene node ``path`` at ``matrix`` (column-major, as
    set_transform sends it), then for two drawn frames, so that a screenshot shows it."""
    node = json.dumps([part for part in path.split("/") if part])
    browser.wait_for(f"(() => {{ const m = viewer.scene_tree.find({node}).object.matrix.elements, "
                     f"e = {json.dumps(matrix)}; return m.every((x, i) => Math.abs(x - e[i]) < 1e-4); }})()",
                     timeout=DEADLINE)
    browser.evaluate("new Promise(ok => requestAnimationFrame(() => requestAnimationFrame(() => ok(true))))")


def test_live_stream_shows_the_arm_in_a_browser():
    """Mid-stream (the stream held at t = 0.7 s while the page is checked) and after it
    (the arm left at the last pose streamed), the browser draws the arm, in two poses."""
    arm = load_arm(TwoLinkParameters.paper("printed"), springs={"joint1": Spring(20.0, 0.0)})
    run = simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 2.0, samples=201)
    elbow = ArmScene(arm).joint_paths[-1]  # its transform turns with q2
    outcome: dict[str, object] = {}
    held, resume = threading.Event(), threading.Event()
    with LiveViewer() as viewer:
        assert viewer.url.startswith("http://127.0.0.1:")
        send, sent = viewer.send, {}

        def holding_send(command: Command) -> None:  # viewer.send, held once at t >= 0.7 s
            send(command)
            if command.type == "set_transform" and command.path == elbow:
                sent["elbow"] = command.data["matrix"]
            if command.type == "set_object" and command.path == TIME_PATH and not held.is_set():
                if float(command.data["object"]["textures"][0]["text"].split()[2]) >= 0.7:  # "t = 0.70 s"
                    held.set()
                    resume.wait(DEADLINE)

        viewer.send = holding_send

        def stream() -> None:
            try:
                play(arm, run, viewer=viewer, timeout=DEADLINE, log=lambda s: None)
                outcome["ok"] = True
            except Exception as err:  # noqa: BLE001 - reported by the main thread below
                outcome["error"] = err

        thread = threading.Thread(target=stream)
        thread.start()
        try:
            with Browser() as browser:
                browser.open(viewer.url)
                assert held.wait(DEADLINE), outcome
                _wait_drawn_at(browser, elbow, sent["elbow"])
                during = browser.screenshot()
                resume.set()
                thread.join(timeout=DEADLINE)
                assert outcome.get("ok"), outcome
                _wait_drawn_at(browser, elbow, sent["elbow"])  # the pose at t = 2 s
                after = browser.screenshot()
        finally:
            resume.set()
            thread.join(timeout=DEADLINE)
    for rgb in (BLUE, ORANGE):
        assert len(_pixels(during, rgb)) > 300, f"link colour {rgb} not drawn live"
        assert len(_pixels(after, rgb)) > 300
    assert np.linalg.norm(_centroid(_pixels(during, ORANGE)) - _centroid(_pixels(after, ORANGE))) > 15


def test_page_colours_the_spring_coil_by_its_torque(tmp_path):
    """The coil on joint1 turns red where the spring torque -k q1 peaks and is not red
    where it is most negative (the tip sphere, also red, is drawn in both)."""
    arm = load_arm(TwoLinkParameters.paper("printed"), springs={"joint1": Spring(40.0, 0.0)})
    run = simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 2.0, samples=201)
    torque = -40.0 * run.q[:, 0]
    page = tmp_path / "spring.html"
    export_html(arm, run, page)
    red = (217, 26, 26)  # POSITIVE_COIL
    counts = []
    with Browser() as browser:
        browser.open(page.as_uri())
        browser.wait_for("window.twolink && document.body.dataset.ready === '1'")
        pane = browser.evaluate(
            "(() => { const r = document.getElementById('scene-pane').getBoundingClientRect();"
            " return {x: r.x, y: r.y, width: r.width, height: r.height}; })()")
        for k in (int(np.argmax(torque)), int(np.argmin(torque))):
            browser.evaluate(f"window.twolink.seek({run.t[k]}); window.twolink.drawn()")
            counts.append(len(_pixels(browser.screenshot(clip=pane), red, tol=40.0)))
    assert torque.max() > 0 > torque.min()
    assert counts[0] > counts[1] + 200, counts
