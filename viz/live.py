"""Streaming a recorded motion to a meshcat server in real time.

:class:`LiveViewer` is a connection to a meshcat server: an embedded one it starts on
127.0.0.1 (web and ZMQ ports; nothing listens on other interfaces), or a running one
given its ZMQ URL.  Every request has a timeout, so a server that does not answer
raises :class:`ViewerServerError` instead of hanging; a busy port given explicitly
raises it too.  :func:`play` draws the arm, waits for a browser, then plays the motion
at ``speed`` times real time (optionally looping) with the spring coils coloured by
their torque, the tip's trail and the time, and finally leaves the recorded animation
in the scene so that the browser's own controls replay it.

No call here blocks for longer than :data:`WAKE_PERIOD` at a time, so a signal (Ctrl-C,
or SIGTERM where a handler raises, as ``twolink view`` installs) is acted on within it
whatever the viewer is waiting for, and the embedded server is stopped on the way out.
The server also exits by itself when the process that started it is gone, however
that process ended (SIGKILL too): it watches the pipe of its standard input, its parent's
pid and, on Linux, asks the kernel for a signal at its parent's end (see ``_server.py``).
Its web server serves only requests whose ``Host`` header is a loopback name at its port
(``127.0.0.1:PORT``, ``localhost:PORT``, ``[::1]:PORT``), so that a page of another site
cannot reach the scene through DNS rebinding.

Ports and timeouts are checked before anything starts: a port is an integer in 1..65535
(:func:`check_port`), a timeout a finite number of seconds > 0 (:func:`check_timeout`).
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import select
import signal
import subprocess
import sys
import threading
import time
import weakref
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import umsgpack
import zmq

from twolink_pin.checks import positive
from twolink_pin.errors import BrowserTimeoutError, ViewerServerError, VizError
from twolink_pin.model.arm import Arm
from twolink_pin.simulation.trajectory import Trajectory

if TYPE_CHECKING:
    import IPython.display
    from typing_extensions import Self  # typing.Self from Python 3.11

from .animation import (
    DEFAULT_FPS,
    animation_command,
    check_trajectory,
    hermite,
    make_frames,
)
from .scene import (
    TIME_PATH,
    TRAIL_PATH,
    ArmScene,
    Command,
    coil_colour,
    set_object,
    set_property,
    set_transform,
    text_command,
    trail_object,
)

REQUEST_TIMEOUT = 10.0  # [s] for one request to the server
START_TIMEOUT = 30.0  # [s] for the embedded server to come up
STOP_TIMEOUT = 5.0  # [s] for the embedded server to exit after SIGTERM before it is killed
WAKE_PERIOD = 0.1  # [s] longest single blocking wait (socket poll, select, sleep)
TRAIL_SECONDS = 1.5  # [s] of tip path drawn behind the tip
TEXT_PERIOD = 0.1  # [s] of wall time between updates of the time readout

# The embedded server is _server.py run by path: ``-m twolink_pin.viz._server`` would
# import the whole twolink_pin package (Pinocchio, SciPy: seconds on a loaded machine)
# before the server could watch its stdin, and so outlive a process stopped meanwhile.
_SERVER = Path(__file__).with_name("_server.py")
_RUN_SERVER = "import runpy, sys; sys.argv.pop(0); runpy.run_path(sys.argv[0], run_name='__main__')"
_ZMQ_TCP = re.compile(r"tcp://(?P<host>\[[^\]]*\]|[^:/\[\]]+):(?P<port>[^:/]+)")


def check_port(value: object, name: str = "port") -> int:
    """A TCP port: an integer (not a bool) in 1..65535, else :class:`VizError` naming
    ``name`` (0 would let the kernel choose one that the URL does not say; a larger
    number would be wrapped round by the socket layer to another port)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= 65535:
        raise VizError(f"{name} must be an integer from 1 to 65535, got {value!r}")
    return int(value)


def check_timeout(value: object, name: str = "timeout", *, none_ok: bool = False) -> float | None:
    """A timeout: a finite number of seconds > 0 (``None`` too if ``none_ok``: wait
    forever), else :class:`~twolink_pin.errors.StateError` naming ``name``.  NaN, which
    every comparison calls false, and infinity would wait forever unasked."""
    if value is None and none_ok:
        return None
    return positive(value, name, "s")


def check_zmq_url(url: object) -> str:
    """A ZMQ URL the viewer can connect to: ``tcp://HOST:PORT`` with a port in 1..65535,
    or ``ipc://PATH``; else :class:`ViewerServerError` naming it."""
    if isinstance(url, str) and url.startswith("ipc://") and len(url) > len("ipc://"):
        return url
    match = _ZMQ_TCP.fullmatch(url) if isinstance(url, str) else None
    if match is None or not isinstance(url, str):
        raise ViewerServerError(f"bad ZMQ URL {url!r}; expected tcp://HOST:PORT", url=str(url))
    if match["host"] == "*":
        raise ViewerServerError(f"bad ZMQ URL {url!r}: '*' is an address to bind, not a host to connect to",
                                url=url)
    port = match["port"]
    if not (port.isascii() and port.isdigit() and 1 <= int(port) <= 65535):
        raise ViewerServerError(f"bad ZMQ URL {url!r}: the port must be an integer from 1 to 65535", url=url)
    return url


def _wait_in_slices(ready: Callable[[float], bool], timeout: float) -> bool:
    """Whether a state came within ``timeout`` [s].

    ``ready(seconds)`` waits at most ``seconds`` for the state and says whether it came;
    it is called again until the deadline.  Waiting in slices of :data:`WAKE_PERIOD`
    means that a signal whose handler ran on another thread (one that did not interrupt
    this thread's system call) is acted on at the end of the slice, not the timeout.
    """
    deadline = time.monotonic() + timeout
    while True:
        left = deadline - time.monotonic()
        if ready(min(WAKE_PERIOD, max(left, 0.0))):
            return True
        if left <= WAKE_PERIOD:
            return False


def _stop(proc: subprocess.Popen) -> None:
    """Stop the embedded server: close its pipes (it exits when its stdin closes), send
    SIGTERM, and SIGKILL it after :data:`STOP_TIMEOUT` or when another signal cuts the
    wait short (that signal's exception then goes on)."""
    for pipe in (proc.stdin, proc.stdout):
        if pipe is not None:
            with contextlib.suppress(OSError):
                pipe.close()
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=STOP_TIMEOUT)
    except BaseException as err:  # TimeoutExpired, or a second Ctrl-C while waiting
        proc.kill()
        proc.wait()
        if not isinstance(err, subprocess.TimeoutExpired):
            raise


class LiveViewer:
    """A connection to a meshcat server (embedded or external).

    Args:
        zmq_url: ZMQ URL of a running server (e.g. ``"tcp://127.0.0.1:6000"``); ``None``
            starts an embedded server on 127.0.0.1.
        port: Web port of the embedded server, 1..65535 (default: the first free one
            from 7000).  A busy port raises :class:`ViewerServerError`.
        zmq_port: ZMQ port of the embedded server (default: first free from 6000).

    Raises:
        VizError: a port out of 1..65535.
        StateError: a timeout that is not a finite number > 0.
        ViewerServerError: a bad ZMQ URL, a busy port, a server that does not start
            or does not answer.
        timeout: Seconds to wait for any one answer of the server (finite, > 0).

    A signal's exception (KeyboardInterrupt) raised while the viewer waits leaves it
    usable: the unanswered request is dropped.  If it comes while the embedded server is
    starting, the server is stopped before the exception goes on.

    Attributes:
        url: The web URL to open in a browser.
        zmq_url: The server's ZMQ URL.
        embedded: Whether this object started (and will stop) the server.
    """

    def __init__(self, zmq_url: str | None = None, *, port: int | None = None, zmq_port: int | None = None,
                 timeout: float = REQUEST_TIMEOUT) -> None:
        self._proc: subprocess.Popen | None = None
        self._socket: zmq.Socket | None = None
        self.timeout = float(positive(timeout, "timeout", "s"))
        port = None if port is None else check_port(port, "port")
        zmq_port = None if zmq_port is None else check_port(zmq_port, "zmq_port")
        if zmq_url is not None:
            check_zmq_url(zmq_url)
        self._context: zmq.Context = zmq.Context.instance()
        self.embedded = zmq_url is None
        self.zmq_url, self.url = zmq_url or "", ""
        try:
            if zmq_url is None:
                self.zmq_url, self.url = self._start(port, zmq_port)
                self._connect()
            else:
                self.zmq_url = zmq_url
                self._connect()
                self.url = self.request(b"url").decode("utf-8", "replace")
                self._connect()  # meshcat's server needs a fresh socket after "url"
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ server
    def _start(self, port: int | None, zmq_port: int | None) -> tuple[str, str]:
        args = [sys.executable, "-c", _RUN_SERVER, str(_SERVER), "--stop-at-eof", "--parent-pid", str(os.getpid())]
        if threading.current_thread() is threading.main_thread():
            # Linux's parent-death signal follows the thread that forks: from any other
            # thread, its end (not the process's) would kill the server.
            args.append("--pdeathsig")
        if port is not None:
            args += ["--port", str(int(port))]
        if zmq_port is not None:
            args += ["--zmq-port", str(int(zmq_port))]
        try:
            # Its own session: a Ctrl-C at the terminal reaches this process only, which
            # stops the server on its way out.  Its stdin is a pipe from this process,
            # closed by the kernel however this process ends (SIGKILL too): at that EOF
            # the server exits by itself; it also watches its parent's pid (a child
            # forked from this process would keep the pipe open).
            proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.PIPE,
                                    start_new_session=True, env=dict(os.environ))
        except OSError as err:
            raise ViewerServerError(f"cannot start the meshcat server: {err}") from err
        self._finalizer = weakref.finalize(self, _stop, proc)
        self._proc = proc
        stdout = proc.stdout
        assert stdout is not None  # stdout=PIPE
        ready = _wait_in_slices(lambda seconds: bool(select.select([stdout], [], [], seconds)[0]), START_TIMEOUT)
        line = stdout.readline().decode("utf-8", "replace") if ready else ""
        try:
            info = json.loads(line)
        except ValueError:
            self._finalizer()
            raise ViewerServerError(
                f"the embedded meshcat server did not start within {START_TIMEOUT:g} s"
                + (f" (exit status {proc.poll()})" if proc.poll() is not None else "")) from None
        if "error" in info:
            self._finalizer()
            wanted = port if info.get("which") == "web" else zmq_port
            what = "web" if info.get("which") == "web" else "ZMQ"
            if wanted is None:
                detail = f"no free {what} port"
            elif info.get("errno") == errno.EACCES:
                detail = f"{what} port {wanted} on 127.0.0.1 is not allowed to this user (below 1024?)"
            else:
                detail = f"{what} port {wanted} on 127.0.0.1 is busy"
            raise ViewerServerError(f"cannot start the meshcat server: {detail} ({info['error']})")
        return info["zmq_url"], info["web_url"]

    def _connect(self) -> None:
        if self._socket is not None:
            self._socket.close(linger=0)
        self._socket = self._context.socket(zmq.REQ)
        self._socket.setsockopt(zmq.LINGER, 0)
        if self.zmq_url.startswith("tcp://["):
            self._socket.setsockopt(zmq.IPV6, 1)
        try:
            self._socket.connect(self.zmq_url)
        except zmq.ZMQError as err:
            self._socket.close(linger=0)
            self._socket = None
            raise ViewerServerError(f"cannot connect to the meshcat server at {self.zmq_url}: {err}",
                                    url=self.zmq_url) from err

    def request(self, *frames: bytes, timeout: float | None = None) -> bytes:
        """Send one multipart request and return the reply; a silent server raises
        :class:`ViewerServerError` after ``timeout`` seconds (default: the viewer's)."""
        if self._socket is None:
            raise ViewerServerError("the viewer is closed", url=self.zmq_url)
        wait = self.timeout if timeout is None else float(timeout)
        socket = self._socket
        try:
            socket.send_multipart(list(frames), flags=zmq.NOBLOCK)
            answered = _wait_in_slices(lambda seconds: bool(socket.poll(math.ceil(1000 * seconds), zmq.POLLIN)), wait)
        except zmq.Again:
            self._connect()
            raise ViewerServerError(f"the meshcat server at {self.zmq_url} does not accept requests",
                                    url=self.zmq_url) from None
        except BaseException:  # e.g. Ctrl-C while waiting
            self._connect()  # a REQ socket is stuck after an unanswered request
            raise
        if not answered:
            self._connect()
            raise ViewerServerError(
                f"the meshcat server at {self.zmq_url} did not answer within {wait:g} s "
                "(is it running? is that its ZMQ URL?)", url=self.zmq_url)
        return socket.recv()

    def send(self, command: Command) -> None:
        """Send one lowered meshcat command."""
        reply = self.request(command.type.encode(), command.path.encode(), umsgpack.packb(command.data))
        if reply != b"ok":
            raise ViewerServerError(f"the meshcat server refused {command.type} {command.path}: {reply[:200]!r}",
                                    url=self.zmq_url)

    def browsers(self) -> int | None:
        """Number of connected browsers (embedded server only; ``None`` if unknown)."""
        if not self.embedded:
            return None
        return int(self.request(b"browsers"))

    def wait_for_browser(self, timeout: float | None = 60.0) -> None:
        """Block until a browser shows the scene; ``timeout`` [s] (``None``: forever)
        then raises :class:`BrowserTimeoutError`; a timeout that is not ``None`` nor a
        finite number > 0 raises :class:`~twolink_pin.errors.StateError`."""
        timeout = check_timeout(timeout, "timeout", none_ok=True)
        deadline = None if timeout is None else time.monotonic() + timeout
        if self.embedded:
            while self.browsers() == 0:
                if deadline is not None and time.monotonic() > deadline:
                    raise BrowserTimeoutError(f"no browser opened {self.url} within {timeout:g} s", url=self.url)
                self.check_server()
                time.sleep(WAKE_PERIOD)
        else:
            try:
                reply = self.request(b"wait", timeout=1e6 if timeout is None else timeout)
            except ViewerServerError as err:
                raise BrowserTimeoutError(f"no browser opened {self.url} within {timeout:g} s "
                                          "(the server stays busy until one does)", url=self.url) from err
            if reply != b"ok":
                raise ViewerServerError(f"unexpected answer to wait: {reply[:200]!r}", url=self.zmq_url)

    def check_server(self) -> None:
        """Raise :class:`ViewerServerError` if the embedded server has exited (an external
        server is not watched)."""
        status = None if self._proc is None else self._proc.poll()
        if status is not None:
            raise ViewerServerError(f"the embedded meshcat server at {self.url} exited (status {status})",
                                    url=self.url)

    def static_html(self) -> str:
        """meshcat's own static page of the current scene (from the server)."""
        return self.request(b"get_scene").decode("utf-8")

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called (no request can be sent)."""
        return self._socket is None

    def jupyter_cell(self, height: int = 520) -> IPython.display.HTML:
        """The viewer's page in a notebook cell (as meshcat's ``Visualizer.jupyter_cell``):
        what is played to this viewer shows there.  See :func:`twolink_pin.viz.notebook.live_cell`."""
        from .notebook import live_cell

        return live_cell(self, height=height)

    def close(self) -> None:
        """Close the connection; stop the embedded server if this object started it."""
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None
        if self._proc is not None:
            self._finalizer()
            self._proc = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"LiveViewer(url={self.url!r}, zmq_url={self.zmq_url!r}, embedded={self.embedded})"


def serve_until_interrupted(viewer: LiveViewer, *, exit_now: bool = False) -> bool:
    """After playback, keep an embedded server up (its recorded animation replayable in the
    browser) until Ctrl-C; return whether it was kept.  A server given by ZMQ URL, or
    ``exit_now``, returns at once.  The caller still closes ``viewer``.

    Ctrl-C (a KeyboardInterrupt from SIGINT) is the way to end it and returns; any other
    stop (``StopRequested`` from SIGTERM) goes on to the caller.  A server that exits
    meanwhile raises :class:`ViewerServerError`."""
    if not viewer.embedded or exit_now:
        return False
    try:  # from before the line that invites Ctrl-C
        print(f"played; the recorded animation stays at {viewer.url} (Animations panel: play, pause, scrub). "
              "Ctrl-C stops the server.", flush=True)
        while True:
            viewer.check_server()
            time.sleep(WAKE_PERIOD)
    except KeyboardInterrupt as err:
        if getattr(err, "signum", signal.SIGINT) != signal.SIGINT:
            raise
    return True


def show_scene(viewer: LiveViewer, scene: ArmScene) -> None:
    """Replace whatever the server shows by the arm at rest (q = 0 of its joints)."""
    viewer.send(Command("delete", "/meshcat/arm", {"type": "delete", "path": "/meshcat/arm"}))
    viewer.send(Command("delete", "/meshcat/overlay", {"type": "delete", "path": "/meshcat/overlay"}))
    for command in (*scene.commands, *scene.view_commands()):
        viewer.send(command)


def play(
    arm: Arm,
    trajectory: Trajectory,
    *,
    speed: float = 1.0,
    loop: bool = False,
    zmq_url: str | None = None,
    viewer: LiveViewer | None = None,
    wait: bool = True,
    timeout: float | None = 60.0,
    port: int | None = None,
    record: bool = True,
    fps: float = DEFAULT_FPS,
    log: Callable[[str], None] | None = None,
) -> LiveViewer:
    """Play ``trajectory`` on ``arm`` in a meshcat scene, in real time.

    The playback clock runs ``speed`` times faster than the wall clock; the pose at
    each displayed instant is the cubic Hermite interpolant of the samples (q, v).

    Args:
        arm: The arm (its joints must be the trajectory's).
        trajectory: The motion.
        speed: Playback speed factor (> 0; 0.5 is slow motion).
        loop: Replay from the start forever (until KeyboardInterrupt).
        zmq_url: ZMQ URL of a running meshcat server; ``None`` starts an embedded one.
        viewer: An open :class:`LiveViewer` to reuse (then ``zmq_url``/``port`` are ignored).
        wait: Wait for a browser to connect before playing.
        timeout: Seconds to wait for the browser (finite, > 0; ``None``: forever).
        port: Web port of the embedded server (1..65535).
        record: After playing, leave the recorded animation (at ``fps``) in the scene
            for the browser's own play/pause/scrub controls.
        fps: Frame rate of that recorded animation [frames/s].
        log: Where to say the URL and progress (default: print to stdout).

    Returns:
        The :class:`LiveViewer` (the embedded server keeps running until it is closed or
        the interpreter exits).

    Raises:
        TrajectoryMismatchError: the joints do not match.
        StateError: a timeout that is not ``None`` nor a finite number > 0.
        VizError: a speed that is not a finite number > 0, a port out of 1..65535.
        ViewerServerError: the server cannot start (busy port) or does not answer.
        BrowserTimeoutError: ``wait`` and no browser connected within ``timeout``.
    """
    if not (isinstance(speed, (int, float)) and np.isfinite(speed) and speed > 0):
        raise VizError(f"speed must be a positive number, got {speed!r}")
    timeout = check_timeout(timeout, "timeout", none_ok=True)
    if viewer is None and port is not None:
        check_port(port, "port")
    say = log or (lambda text: print(text, flush=True))
    scene = ArmScene(arm)
    check_trajectory(scene, trajectory)
    owned = viewer is None
    viewer = viewer or LiveViewer(zmq_url, port=port)
    try:
        show_scene(viewer, scene)
        say(f"meshcat: open {viewer.url}")
        if wait:
            say("waiting for a browser" + ("" if timeout is None else f" (up to {timeout:g} s)") + " ...")
            viewer.wait_for_browser(timeout)
            time.sleep(0.5)  # let the page build the scene it has just been sent
        shown, wall = _stream(viewer, scene, trajectory, speed=speed, loop=loop)
        say(f"played {float(trajectory.t[-1] - trajectory.t[0]):g} s of motion in {wall:.2f} s "
            f"({shown} frames, {shown / max(wall, 1e-9):.0f} per second)")
        if record:
            viewer.send(Command("delete", TIME_PATH, {"type": "delete", "path": TIME_PATH}))
            frames = make_frames(scene, trajectory, fps)
            viewer.send(set_object(TRAIL_PATH, trail_object(frames.tip)))
            viewer.send(animation_command(scene, frames, play=False))
    except BaseException:
        if owned:
            viewer.close()
        raise
    return viewer


def _stream(viewer: LiveViewer, scene: ArmScene, trajectory: Trajectory, *, speed: float,
            loop: bool) -> tuple[int, float]:
    """Send poses in real time; returns (frames sent, wall time [s]) of the last pass."""
    t, q, v = trajectory.t, trajectory.q, trajectory.v
    t_start, t_end = float(t[0]), float(t[-1])
    scale = scene.torque_scale(q)
    text_width = 0.5 * scene.reach
    viewer.send(set_transform(TIME_PATH, scene.label_placement()))
    period = 1.0 / 60.0  # [s] of wall time between frames at most
    while True:
        trail: deque[tuple[float, np.ndarray]] = deque()
        wall0 = time.monotonic()
        shown = 0
        last_text = -np.inf
        while True:
            now = time.monotonic()
            sim_t = min(t_start + (now - wall0) * speed, t_end)
            qt = hermite(t, q, v, np.array([sim_t]))
            for path, local in zip(scene.joint_paths, scene.local_transforms(qt)[0]):
                viewer.send(set_transform(path, local))
            torque = scene.spring_torques(qt)[0]
            for i, path in scene.coil_paths.items():
                node = path.rsplit("/", 1)[0]
                viewer.send(set_property(node, "color", [*map(float, coil_colour(torque[i], scale)), 1.0]))
            trail.append((sim_t, scene.tip_positions(qt)[0]))
            while trail and trail[0][0] < sim_t - TRAIL_SECONDS:
                trail.popleft()
            if len(trail) >= 2:
                viewer.send(set_object(TRAIL_PATH, trail_object(np.array([p for _, p in trail]))))
            if now - last_text >= TEXT_PERIOD or sim_t >= t_end:
                viewer.send(text_command(TIME_PATH, f"t = {sim_t:.2f} s", text_width))
                last_text = now
            shown += 1
            if sim_t >= t_end:
                break
            time.sleep(max(0.0, period - (time.monotonic() - now)))
        if not loop:
            return shown, time.monotonic() - wall0

