"""Runs shown inline in Jupyter (issue 12 item 23): the offline page in a sandboxed
``srcdoc`` frame, escaped so that the browser gets the page back exactly; the live
viewer's page in a frame; and docs/example.ipynb executed by a real kernel of this
environment."""

from __future__ import annotations

import html.parser
import json
import re
import time
from pathlib import Path

import numpy as np
import pytest

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.errors import TrajectoryFileError, ViewerServerError, VizError
from twolink_pin.simulation.motion import simulate
from twolink_pin.viz import LiveViewer, show
from twolink_pin.viz.browser import Browser, find_chromium

from .cli_processes import DEADLINE, listening

ROOT = Path(__file__).resolve().parents[1]
HOSTILE_TITLE = "a \"quoted\" 'title' & <b>bold</b> </script><script>window.pwned = 1</script> \u00e9\u4e2d"


class _Frames(html.parser.HTMLParser):
    """The iframes of some markup, with their attributes as the browser reads them
    (entities decoded)."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.frames: list[dict[str, str | None]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "iframe":
            self.frames.append(dict(attrs))


def iframes(markup: str) -> list[dict[str, str | None]]:
    parser = _Frames()
    parser.feed(markup)
    parser.close()
    return parser.frames


def page_data(page: str) -> dict:
    """The JSON of the page's data script, decoded."""
    match = re.search(r'<script id="twolink-data" type="application/json">(.*?)</script>', page, re.S)
    assert match, "no data script in the page"
    return json.loads(match.group(1))


@pytest.fixture(scope="module")
def arm():
    return load_arm(TwoLinkParameters.paper("printed"))


@pytest.fixture(scope="module")
def run(arm):
    return simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 1.0, samples=51)


def test_show_puts_the_whole_page_in_a_sandboxed_srcdoc_frame(arm, run):
    shown = show(run, arm, height=400, title=HOSTILE_TITLE)
    markup = shown.data
    frames = iframes(markup)
    assert len(frames) == 1
    frame = frames[0]
    assert frame["sandbox"] == "allow-scripts"  # scripts, but not the notebook's origin
    assert 'style="height: 400px;' in markup
    page = frame["srcdoc"]
    assert page is not None and page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    # The attribute holds no raw '<' or '"': nothing of the page is parsed as the
    # notebook's own markup, and the frame's attribute ends where the page does.
    raw = re.search(r'srcdoc="([^"]*)"', markup)
    assert raw and "<" not in raw.group(1) and len(raw.group(1)) > len(page)
    data = page_data(page)
    assert data["title"] == HOSTILE_TITLE
    assert [s["label"] for s in data["plots"][0]["series"]] == ["joint1", "joint2"]
    assert len(data["plot_t"]) == 51 and data["duration"] == pytest.approx(1.0)


def test_show_reads_a_saved_run_and_refuses_bad_input(arm, run, tmp_path):
    saved = tmp_path / "run.npz"
    run.save(saved)
    page = iframes(show(saved).data)[0]["srcdoc"]
    assert page is not None and page_data(page)["plot_t"][-1] == pytest.approx(1.0)
    for height in (0, 49, 10_001, 400.0, True):
        with pytest.raises(VizError, match=r"height must be an integer number of pixels from 50 to 10000"):
            show(run, arm, height=height)  # type: ignore[arg-type]
    with pytest.raises(TrajectoryFileError):
        show(tmp_path / "missing.npz")


def test_jupyter_cell_frames_the_live_viewers_page():
    with LiveViewer() as viewer:
        frames = iframes(viewer.jupyter_cell(height=300).data)
        assert [f["src"] for f in frames] == [viewer.url] and viewer.url.startswith("http://127.0.0.1:")
        assert "sandbox" not in frames[0]  # meshcat's own page, from its own origin
    with pytest.raises(ViewerServerError, match="the viewer is closed"):
        viewer.jupyter_cell()


def _outputs(cell: dict) -> str:
    """Every text and HTML output of an executed cell, joined."""
    parts = []
    for out in cell.get("outputs", []):
        if out.get("output_type") == "stream":
            parts.append(out["text"])
        for kind in ("text/html", "text/plain"):
            value = out.get("data", {}).get(kind)
            if value is not None:
                parts.append("".join(value) if isinstance(value, list) else value)
    return "".join(parts)


def test_example_notebook_runs_in_a_kernel_of_this_environment(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    notebook = nbformat.read(ROOT / "docs" / "example.ipynb", as_version=4)
    client = nbclient.NotebookClient(notebook, timeout=int(DEADLINE * 5), kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # a cell that raises fails here, naming it
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    printed = _outputs(code[0])
    assert re.search(r"201 samples, relative energy drift \d\.\de-\d+", printed), printed
    shown = iframes(_outputs(code[1]))
    assert len(shown) == 1 and shown[0]["sandbox"] == "allow-scripts"
    page = shown[0]["srcdoc"]
    assert page is not None and page.startswith("<!DOCTYPE html>")
    assert page_data(page)["duration"] == pytest.approx(2.0)
    live = iframes(_outputs(code[2]))
    assert len(live) == 1
    url = live[0]["src"]
    assert url is not None and re.fullmatch(r"http://127\.0\.0\.1:\d+/static/", url), url
    assert "played 2 s of motion" in _outputs(code[3])
    port = int(url.split(":")[2].split("/")[0])
    end = time.monotonic() + DEADLINE
    while listening(port) and time.monotonic() < end:  # viewer.close() stopped the server
        time.sleep(0.05)
    assert listening(port) == []
    assert list(tmp_path.iterdir()) == []  # the notebook wrote nothing where it ran


BLUE = (38, 99, 199)  # link1 of the shipped two-link URDF


def _blue_pixels(png: bytes) -> int:
    import io

    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)
    peak = img.max(axis=2, keepdims=True)
    norm = 255.0 * img / np.maximum(peak, 1.0)
    target = 255.0 * np.array(BLUE) / max(BLUE)
    return int(((np.linalg.norm(norm - target, axis=2) < 60.0) & (peak[..., 0] > 60)).sum())


@pytest.mark.skipif(find_chromium() is None, reason="needs Debian's chromium (CI installs it in .ci/run)")
def test_shown_page_draws_the_arm_inside_its_sandboxed_frame(arm, run, tmp_path):
    """The frame's scripts run (meshcat draws the arm in link1's blue), and the page's
    hostile title runs none in the notebook around it."""
    cell = tmp_path / "cell.html"
    cell.write_text("<!DOCTYPE html><html><head><meta charset=\"utf-8\"></head><body>"
                    + show(run, arm, height=500, title=HOSTILE_TITLE).data + "</body></html>", encoding="utf-8")
    with Browser() as browser:
        browser.open(cell.as_uri())
        end = time.monotonic() + DEADLINE
        drawn = 0
        while time.monotonic() < end:
            drawn = _blue_pixels(browser.screenshot())
            if drawn > 300:
                break
            time.sleep(0.2)
        pwned = browser.evaluate("typeof window.pwned")
        errors = [c for c in browser.console if c.startswith("exception")]
    assert drawn > 300, f"the arm was not drawn in the frame ({drawn} blue pixels)"
    assert pwned == "undefined"
    assert not errors, errors


@pytest.mark.skipif(find_chromium() is None, reason="needs Debian's chromium (CI installs it in .ci/run)")
def test_live_cell_connects_a_browser_to_the_server(tmp_path):
    """The live viewer's frame, in a page as a notebook shows it, opens meshcat's page
    and its WebSocket (the loopback Host check lets the frame's requests through)."""
    with LiveViewer() as viewer:
        cell = tmp_path / "cell.html"
        cell.write_text("<!DOCTYPE html><html><body>" + viewer.jupyter_cell(height=300).data + "</body></html>",
                        encoding="utf-8")
        with Browser() as browser:
            browser.open(cell.as_uri())
            end = time.monotonic() + DEADLINE
            while viewer.browsers() == 0:
                assert time.monotonic() < end, f"no browser connected within {DEADLINE:g} s"
                time.sleep(0.1)
            connected = viewer.browsers()
    assert connected == 1
