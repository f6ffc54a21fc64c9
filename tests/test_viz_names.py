"""Hostile names in a real (headless) Chromium (issue 12 item 16): a page whose joint
names and title are markup builds its plots (``data-ready`` comes), shows the names as
text, and runs no script of theirs.  The corpus (tests/hostile/cases/viz.py) checks the
page's text for many more names; this is the browser's word on a few."""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

import pytest

from twolink_pin import load_arm, simulate
from twolink_pin.reproduce.shipped import shipped_urdf_path
from twolink_pin.viz import export_html
from twolink_pin.viz.browser import Browser, find_chromium

pytestmark = pytest.mark.skipif(find_chromium() is None, reason="needs Debian's chromium (CI installs it in .ci/run)")

JOINTS = ("<!--<script>window.pwned = 'comment'</script>", "</script><img src=x onerror=\"window.pwned='img'\">&amp;")
TITLE = "</title><script>window.pwned = 'title'</script> & \u2028 \U0001F916"


def test_markup_in_names_stays_text(tmp_path: Path) -> None:
    text = Path(shipped_urdf_path("twolink.urdf")).read_text(encoding="utf-8")
    for old, new in zip(("joint1", "joint2"), JOINTS):
        text = re.sub(rf'\b(name)="{old}"', lambda m, n=new: f'{m.group(1)}="{html.escape(n, quote=True)}"', text)
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(text, encoding="utf-8")
    arm = load_arm(str(urdf))
    assert arm.joint_names == JOINTS
    run = simulate(arm, [0.5, 0.3], [0.0, 0.0], 0.5, samples=26)
    page = tmp_path / "page.html"
    export_html(arm, run, page, title=TITLE)
    with Browser() as browser:
        browser.open(page.as_uri())
        browser.wait_for("window.twolink && document.body.dataset.ready === '1'")
        labels = browser.evaluate("JSON.stringify([...document.querySelectorAll('figcaption span')]"
                                  ".map(s => s.textContent))")
        title = browser.evaluate("document.title")
        heading = browser.evaluate("document.querySelector('h1').textContent")
        pwned = browser.evaluate("typeof window.pwned")
        images = browser.evaluate("document.images.length")
        errors = [c for c in browser.console if c.startswith("exception")]
    assert not errors, errors
    assert json.loads(labels)[:4] == [*JOINTS, *JOINTS]  # angle and velocity plots
    assert title == TITLE.replace("\u2028", " ") or title == TITLE  # the browser may fold the separator
    assert heading == TITLE
    assert pwned == "undefined" and images == 0
