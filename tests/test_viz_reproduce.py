"""The ``views`` section that ``twolink reproduce`` adds: one offline page per run."""

from __future__ import annotations

import numpy as np

from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate
from twolink_pin.cli.reproduce import report_sections
from twolink_pin.reproduce.runs import Context, Run
from twolink_pin.viz import reproduce_views


def test_views_section_writes_one_page_per_run(tmp_path) -> None:
    ctx = Context(out_dir=tmp_path)
    for name, kind, springs in (("free", "free", None), ("sprung", "springs", [Spring(40.0, np.pi / 2), Spring(15.0)])):
        arm = load_arm(TwoLinkParameters.paper("slender-rod"), springs=springs)
        traj = simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 1.0, samples=51)
        ctx.runs.append(Run(name=name, label=f"label {name}", arm=arm, trajectory=traj, reading="slender-rod",
                            kind=kind))  # runs the context holds already: the section makes none
    markdown, data, files = reproduce_views.section(ctx)
    assert [p.name for p in files] == ["view_free.html", "view_sprung.html"]
    for page, path in zip(data["pages"], files, strict=True):
        text = path.read_text(encoding="utf-8")
        assert path.stat().st_size == page["bytes"] > 100_000
        assert "<html" in text.lower() and f"label {page['run']}" in text
        assert "http://" not in text.split("<script", 1)[0]  # no remote stylesheet or font in the head
    assert "view_free.html" in markdown and "view_sprung.html" in markdown


def test_twolink_reproduce_adds_the_views_after_the_library_sections() -> None:
    keys = [key for key, _ in report_sections()]
    assert keys[-1] == "views" and keys[:2] == ["forensics", "paper_table"]
