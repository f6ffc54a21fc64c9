"""The README's Python snippets run as written: each saved as a script of its own and run
in a fresh interpreter, in an empty folder, as a reader who copies one would run it."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from twolink_pin.viz.browser import Browser, find_chromium

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
TIMEOUT = 600.0  # [s] for one snippet; the slowest (the quick benchmark sections) takes about a minute


def _start(block: str, folder: Path) -> subprocess.Popen[str]:
    script = folder / "snippet.py"
    script.write_text(block, encoding="utf-8")
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "MPLBACKEND": "Agg"}
    return subprocess.Popen([sys.executable, str(script)], cwd=folder, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


def test_readme_has_python_snippets() -> None:
    assert len(BLOCKS) >= 7


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_snippet_runs_as_a_script(index: int, tmp_path: Path) -> None:
    block = BLOCKS[index]
    proc = _start(block, tmp_path)
    if "play(" in block:  # it waits for a browser: be one, as the reader would
        if find_chromium() is None:
            proc.kill()
            pytest.skip("the play() snippet needs a browser to connect; no chromium here")
        assert proc.stdout is not None
        deadline = time.monotonic() + TIMEOUT
        url = None
        printed = []
        while url is None and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            printed.append(line)
            found = re.search(r"open (http://127\.0\.0\.1:\d+/\S*)", line)
            url = found.group(1) if found else None
        assert url, "".join(printed)
        with Browser() as browser:
            browser.open(url)
            out, _ = proc.communicate(timeout=TIMEOUT)
        out = "".join(printed) + out
    else:
        out, _ = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 0, f"README snippet {index} failed:\n{block}\n--- output ---\n{out[-4000:]}"
    if "export_html(" in block:
        assert (tmp_path / "run.html").stat().st_size > 100_000
    if "run.save(" in block:
        assert (tmp_path / "run.npz").exists()
    if "run_suite(" in block:
        assert (tmp_path / "bench.json").exists() and (tmp_path / "bench.md").exists()


@pytest.mark.parametrize("marker", ["<!-- main-command -->", "<!-- test-command -->"])
def test_readme_keeps_the_two_setup_commands(marker: str) -> None:
    text = README.read_text(encoding="utf-8")
    assert text.count(marker) == 1
    assert text.split(marker, 1)[1].lstrip().startswith("```\n")
