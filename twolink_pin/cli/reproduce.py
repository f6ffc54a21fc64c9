"""``twolink reproduce [--out DIR]``: the paper's Section 5 run redone, corrected and finished."""

from __future__ import annotations

import argparse
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "reproduce",
        help="redo the paper's simulation and write report.md, report.json and the figures",
        description=(
            "Redo the paper's Section 5 run under each reading of its inertia; write the comparison table, "
            "Figs. 2-4, the chaos study (tolerance, initial state, Lyapunov exponent), the errata with "
            "evidence and the spring-attached runs of its future work into DIR. The model and the errata "
            "are set out in docs/model.md (the errata in §3)."
        ),
    )
    parser.add_argument("--out", default=None, metavar="DIR", help="output folder (default ./reproduce-output)")
    parser.add_argument("--quiet", action="store_true", help="print only the result")
    parser.set_defaults(handler=run)


def report_sections() -> list:
    """The library's report sections plus the ones of the packages built on it.

    The 3D views come from the viewer package, which depends on the library (never the
    reverse), so they are plugged in here rather than in the library's own list.
    """
    from ..reproduce.runner import SECTIONS
    from ..viz import reproduce_views

    return [*SECTIONS, ("views", reproduce_views.section)]


def run(args: argparse.Namespace) -> int:
    """Redo the paper's run and write the report and its figures into --out; exit status 0."""
    from ..reproduce.runner import DEFAULT_OUT, reproduce

    def tell(message: str) -> None:
        if not args.quiet:
            print(f"... {message}", file=sys.stderr, flush=True)

    result = reproduce(args.out or DEFAULT_OUT, sections=report_sections(), progress=tell)
    chosen = result.chosen_reading
    print(f"wrote {len(result.files)} files to {result.out_dir} in {result.seconds:.1f} s")
    print(f"reading that reproduces the paper: {chosen or 'none'}")
    print(f"report: {result.out_dir / 'report.md'}")
    return 0
