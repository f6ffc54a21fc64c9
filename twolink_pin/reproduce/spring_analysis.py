"""The ``spring_analysis`` section: equilibria, modes and optimal springs of the
spring-attached paper arm (from :mod:`twolink_pin.analysis`), on the reading the table
section chose."""

from __future__ import annotations

from ..analysis.report import spring_arm_section
from .runs import Context, SectionResult


def section(ctx: Context) -> SectionResult:
    """Run :func:`~twolink_pin.analysis.report.spring_arm_section` into the report folder."""
    markdown, data, files = spring_arm_section(ctx.out_dir, ctx.reading_for_extensions)
    return SectionResult(markdown, data, list(files))
