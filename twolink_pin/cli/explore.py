"""``twolink explore SOURCE --html explore.html``: the spring explorer, one offline page."""

from __future__ import annotations

import argparse

import numpy as np

from ._common import _number, add_arm_arguments, arm_overrides, parse_vector, resolve_source

MEASURE_RUNS = 20  # recomputations of 10 s timed in the page by --measure
WARM_UP = 5  # untimed recomputations before them (the JavaScript engine compiles the hot code)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``explore`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "explore",
        help="write the spring explorer: an offline page whose sliders set the springs, dampers and start",
        description=(
            "Write one self-contained offline HTML page for SOURCE (a planar two-link arm: 'paper[:READING]', "
            "a URDF path, 'erd:NAME') in which both springs' stiffness and rest angle, both dampers, the initial "
            "angles and velocities and the duration are sliders; on every change the motion is recomputed in the "
            "page, with its energies, the springs' static equilibria and the natural frequencies. Starts at the "
            "arm's own springs and damping (--spring, --damping override them)."
        ),
    )
    parser.add_argument("source", metavar="SOURCE")
    parser.add_argument("--html", required=True, metavar="OUT.html", help="the page to write")
    parser.add_argument("--q0", default=None, metavar="Q1,Q2", help="initial angles [rad] (default pi/3,pi/4)")
    parser.add_argument("--v0", default=None, metavar="V1,V2", help="initial velocities [rad/s] (default 0)")
    parser.add_argument("--t-final", default="10", metavar="T", help="duration [s] (default 10)")
    parser.add_argument("--measure", action="store_true",
                        help=f"open the page in headless Chromium and print how long recomputing 10 s takes "
                             f"there (median, fastest and slowest of {MEASURE_RUNS})")
    add_arm_arguments(parser)
    parser.set_defaults(handler=run)


def measure(page: str) -> dict:
    """Open the page's text in headless Chromium and time :data:`MEASURE_RUNS`
    recomputations of 10 s (motion, energies, equilibria, frequencies, plots) with
    ``performance.now()``. The browser reads a scratch copy in a temporary folder: the
    ``--html`` file itself is renamed into place only when the command ends (all or none)."""
    import tempfile
    from pathlib import Path

    from twolink_pin.viz.browser import Browser

    script = (f"(() => {{ const x = window.twolinkExplorer; x.pause(); x.set({{t_final: 10}}); const ms = [], mo = [];"
              f" for (let i = 0; i < {WARM_UP}; i++) x.recompute();"
              f" for (let i = 0; i < {MEASURE_RUNS}; i++) {{ const t = x.recompute(); ms.push(t.total_ms);"
              " mo.push(t.motion_ms); } ms.sort((a, b) => a - b); mo.sort((a, b) => a - b);"
              " return {median: ms[ms.length >> 1], min: ms[0], max: ms[ms.length - 1], motion: mo[mo.length >> 1],"
              " steps: x.timing().steps}; })()")
    with tempfile.TemporaryDirectory(prefix="twolink-explore-") as folder, Browser() as browser:
        scratch = Path(folder) / "explore.html"
        scratch.write_text(page, encoding="utf-8")
        browser.open(scratch.as_uri())
        browser.wait_for("window.twolinkExplorer && document.body.dataset.ready === '1'")
        return dict(browser.evaluate(script))


def run(args: argparse.Namespace) -> int:
    """Write the explorer page (and with --measure time it in Chromium); exit status 0."""
    from twolink_pin.viz.explorer import explorer_html
    from twolink_pin.viz.html import write_page

    from ..urdf_io.loading import load_arm
    from .simulate import PAPER_Q0

    arm = load_arm(resolve_source(args.source), **arm_overrides(args))
    q0 = np.array(PAPER_Q0) if args.q0 is None else parse_vector(args.q0, "--q0", arm.nv)
    v0 = np.zeros(arm.nv) if args.v0 is None else parse_vector(args.v0, "--v0", arm.nv)
    page = explorer_html(arm, q=q0, v=v0, t_final=_number(args.t_final, "--t-final"))
    size = write_page(page, args.html)
    print(f"wrote {args.html}: {size / 1e6:.2f} MB ({size} bytes); the spring explorer of {arm.source}")
    if args.measure:
        m = measure(page)
        print(f"in headless Chromium: recomputing 10 s took {m['median']:.1f} ms (median of {MEASURE_RUNS} "
              f"after {WARM_UP} untimed; fastest {m['min']:.1f} ms, slowest {m['max']:.1f} ms), of which the "
              f"motion and its energies {m['motion']:.1f} ms ({m['steps']} steps)")
    return 0
