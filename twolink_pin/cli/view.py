"""``twolink view RUN``: a saved trajectory in the browser, live or as one HTML page."""

from __future__ import annotations

import argparse
import math
import warnings

from ..errors import StateError
from ._common import add_source, stop_on_signals

DEFAULT_TIMEOUT = 120.0  # [s] to wait for a browser
# Options of the live viewer, which an offline page (--html) has no use for.
LIVE_ONLY = ("zmq_url", "port", "loop", "no_wait", "timeout", "exit", "speed")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``view`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "view",
        help="show a saved trajectory in the browser (meshcat), live or as one offline HTML page",
        description=(
            "Play RUN (a trajectory saved as .npz, .csv or .mcap, or a robot's ROS 2 bag of JointState with "
            "--source) in a meshcat scene: an embedded server on "
            "127.0.0.1 (its URL is printed; playback starts when a browser connects) or a running one "
            "(--zmq-url). With --html, write one self-contained offline page instead (the 3D view with "
            "its play/scrub controls and the angle, velocity and energy plots beside it)."
        ),
    )
    parser.add_argument("run", metavar="RUN", help="saved trajectory (.npz, .csv or .mcap) or a robot's ROS 2 bag")
    add_source(parser, "--source", "draw this arm instead of RUN's (needed for a robot's bag, which carries no arm)")
    parser.add_argument("--topic", default=None, metavar="TOPIC",
                        help="the JointState topic of a robot's ROS 2 bag (default /joint_states)")
    parser.add_argument("--speed", type=float, default=None, metavar="X", help="playback speed factor (default 1)")
    parser.add_argument("--loop", action="store_true", help="replay forever (Ctrl-C or SIGTERM stops)")
    parser.add_argument("--html", metavar="OUT.html", default=None, help="write an offline HTML page and exit")
    parser.add_argument("--fps", type=float, default=60.0, help="frame rate of the recorded animation (default 60)")
    parser.add_argument("--zmq-url", default=None, metavar="URL", help="use a running meshcat server")
    parser.add_argument("--port", type=int, default=None,
                        help="web port of the embedded server, 1..65535 (default: the first free from 7000)")
    parser.add_argument("--no-wait", action="store_true", help="play without waiting for a browser")
    parser.add_argument("--timeout", type=float, default=None, metavar="S",
                        help=f"seconds to wait for a browser, finite and > 0 (default {DEFAULT_TIMEOUT:g})")
    parser.add_argument("--exit", action="store_true",
                        help="exit after playing instead of keeping the embedded server up for replay")
    parser.set_defaults(handler=run)


def _given(args: argparse.Namespace, dest: str) -> bool:
    return getattr(args, dest) not in (None, False)


def _flag(dest: str) -> str:
    return "--" + dest.replace("_", "-")


def check_options(args: argparse.Namespace) -> None:
    """Refuse, before anything is loaded or started, options that cannot be honoured:
    an impossible port, a timeout, speed or frame rate that is not a finite number > 0,
    and combinations where one option would silently be ignored."""
    from twolink_pin.viz.animation import MAX_FPS
    from twolink_pin.viz.live import check_port, check_timeout, check_zmq_url

    from ..errors import VizError

    if args.html is not None:
        ignored = [_flag(dest) for dest in LIVE_ONLY if _given(args, dest)]
        if ignored:
            raise VizError(f"{', '.join(ignored)} {'has' if len(ignored) == 1 else 'have'} no use with --html "
                           "(an offline page plays in the browser at its own pace)")
    if args.zmq_url is not None:
        check_zmq_url(args.zmq_url)
        if args.port is not None:
            raise VizError("--port is the embedded server's web port; with --zmq-url the running server has its own")
    if args.no_wait and args.timeout is not None:
        raise VizError("--timeout is how long to wait for a browser; with --no-wait nothing waits")
    if args.loop and args.exit:
        raise VizError("--loop replays until stopped, so --exit after playing would never come")
    if args.port is not None:
        check_port(args.port, "--port")
    if args.timeout is not None:
        check_timeout(args.timeout, "--timeout")
    if args.speed is not None and not (math.isfinite(args.speed) and args.speed > 0):
        raise StateError(f"--speed must be > 0 and finite, got {args.speed:g}", name="--speed", value=args.speed)
    if not (math.isfinite(args.fps) and 0 < args.fps <= MAX_FPS):
        raise StateError(f"--fps must be in (0, {MAX_FPS:g}] frames/s, got {args.fps:g}", name="--fps",
                         value=args.fps)


@stop_on_signals()
def run(args: argparse.Namespace) -> int:
    """Show a saved run in the browser (live, until stopped) or write it as one HTML page; exit status 0."""
    from ..errors import RecordingWarning, TrajectoryFileError
    from ..identify import Recording
    from ..simulation import rosbag_io
    from ..simulation.trajectory import Trajectory
    from ..urdf_io.loading import load_arm
    from ._common import resolve_source

    check_options(args)
    if rosbag_io.is_bag(args.run) and (args.topic is not None or not rosbag_io.has_run_header(args.run)):
        if args.source is None:
            raise TrajectoryFileError(f"{args.run}: a robot's bag carries no arm; give the one it recorded with "
                                      "--source (a URDF path, 'erd:NAME' or 'paper')", path=str(args.run))
        arm = load_arm(resolve_source(args.source))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RecordingWarning)
            recording = Recording.load(args.run, topic=args.topic or rosbag_io.TOPIC, joints=arm.joint_names)
        for w in caught:
            print(f"warning: {w.message}")
        trajectory = recording.as_trajectory(arm)
    elif args.source is not None:
        arm = load_arm(resolve_source(args.source))
        trajectory = Trajectory.load(args.run, arm)
    else:
        trajectory = Trajectory.load(args.run)
        arm = trajectory.arm()

    from twolink_pin.viz import export_html, play
    from twolink_pin.viz.live import serve_until_interrupted

    if args.html is not None:
        size = export_html(arm, trajectory, args.html, fps=args.fps)
        print(f"wrote {args.html}: {size / 1e6:.2f} MB ({size} bytes; {len(trajectory)} samples over "
              f"{float(trajectory.t[-1] - trajectory.t[0]):g} s, animation at {args.fps:g} fps)")
        return 0
    viewer = play(arm, trajectory, speed=1.0 if args.speed is None else args.speed, loop=args.loop,
                  zmq_url=args.zmq_url, port=args.port, wait=not args.no_wait,
                  timeout=DEFAULT_TIMEOUT if args.timeout is None else args.timeout, fps=args.fps)
    try:
        if not serve_until_interrupted(viewer, exit_now=args.exit):
            print("played", flush=True)
    finally:
        viewer.close()
    return 0
