"""The ``views`` section of ``twolink reproduce``: one offline HTML page per run.

It lives in the viewer package (the library's report does not depend on meshcat);
``twolink reproduce`` appends it to the report's sections.
"""

from __future__ import annotations

from typing import Any

from twolink_pin.reproduce.runs import Context, SectionResult

from .html import export_html


def section(ctx: Context) -> SectionResult:
    """Write ``view_<run>.html`` for every run of the report; list them with their sizes."""
    rows = []
    files = []
    data: dict[str, Any] = {"pages": []}
    for run in ctx.all_runs():
        path = ctx.out_dir / f"view_{run.name}.html"
        size = export_html(run.arm, run.trajectory, path, title=f"twolink-pin: {run.label}")
        files.append(path)
        rows.append(f"| {run.label} | [{path.name}]({path.name}) | {size / 1e6:.2f} MB |")
        data["pages"].append({"run": run.name, "file": path.name, "bytes": size})
    markdown = "\n".join(
        [
            "## The motions in 3D",
            "",
            "Each page is self-contained and works offline: the arm replayed by meshcat (play, pause, "
            "scrub; a coil on each spring coloured by its torque; the tip's recent path), with the angle, "
            "velocity and energy plots beside it and a cursor at the animation's time. Open one in a browser.",
            "",
            "| run | page | size |",
            "| --- | --- | --- |",
            *rows,
        ]
    )
    return SectionResult(markdown, data, files)
