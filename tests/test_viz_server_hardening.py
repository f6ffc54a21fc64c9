"""The embedded meshcat server dies with the process that started it, however that
ends, and serves only requests addressed to the loopback interface (issue 12 item 17).

Process tests: ``twolink view`` killed by SIGTERM or SIGKILL while it waits for a
browser; a viewer process SIGKILLed while a process forked from it still holds the
server's stdin pipe (so only the parent-pid watch and Linux's parent-death signal can
tell the server), its viewer made on the main thread and on another one.  Every wait is
for a state with a generous deadline.

Host tests: raw HTTP and WebSocket requests to a live server with a loopback ``Host``
are served (200, 101), with any other ``Host`` (what a page of another site sends after
a DNS rebinding) are answered 403 and get nothing of the scene.
"""

from __future__ import annotations

import base64
import contextlib
import math
import os
import signal
import socket
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.errors import StateError, ViewerServerError, VizError
from twolink_pin.simulation.motion import simulate
from twolink_pin.viz import LiveViewer, play
from twolink_pin.viz._server import allowed_hosts, host_allowed
from twolink_pin.viz.live import check_port, check_timeout, check_zmq_url

from .cli_processes import DEADLINE, Cli, children, free_port, listening, wait_gone

linux_proc = pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="reads Linux's /proc")


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    arm = load_arm(TwoLinkParameters.paper("printed"))
    path = tmp_path_factory.mktemp("hardening") / "run.npz"
    simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 0.3, samples=31).save(path)
    return str(path)


def _wait_released(port: int) -> None:
    """Wait until nothing listens on ``port`` (the kernel closes a dead server's sockets)."""
    import time

    end = time.monotonic() + DEADLINE
    while listening(port):
        assert time.monotonic() < end, f"port {port} still listening {DEADLINE:g} s later"
        time.sleep(0.02)


# ------------------------------------------------------------------ orphans
@linux_proc
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_view_killed_while_waiting_takes_its_server_along(saved, signum):
    port = free_port()
    with Cli("view", saved, "--port", str(port), "--timeout", str(DEADLINE * 10)) as cli:
        cli.wait_line("waiting for a browser")
        server = cli.wait_child()
        assert listening(port), "the server is not listening"
        cli.proc.send_signal(signum)
        status = cli.finish()
        assert status == (143 if signum == signal.SIGTERM else -signal.SIGKILL)
        wait_gone(server)
    _wait_released(port)


#: A viewer process: it starts a LiveViewer (on its main thread, or another one), forks
#: a child that keeps every descriptor it inherited (the server's stdin pipe among
#: them) and sleeps, then prints the pids and waits to be killed.
HOLDER = textwrap.dedent("""
    import os, sys, threading, time
    from twolink_pin.viz import LiveViewer
    port, on_thread = int(sys.argv[1]), sys.argv[2] == "thread"
    made = []
    if on_thread:
        maker = threading.Thread(target=lambda: made.append(LiveViewer(port=port)))
        maker.start()
        maker.join()
    else:
        made.append(LiveViewer(port=port))
    viewer = made[0]
    holder = os.fork()
    if holder == 0:
        time.sleep(float(sys.argv[3]))
        os._exit(0)
    print(viewer._proc.pid, holder, flush=True)
    time.sleep(float(sys.argv[3]))
""")


@linux_proc
@pytest.mark.parametrize("where", ["main", "thread"])
def test_server_goes_when_its_parent_is_killed_though_a_fork_holds_its_pipe(where):
    """The stdin pipe alone would keep the server: the forked child holds its write end."""
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(port), where, str(DEADLINE * 4)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    holder = None
    try:
        line = proc.stdout.readline() if proc.stdout is not None else ""
        assert line, f"the viewer process printed nothing; stderr {proc.stderr.read() if proc.stderr else ''}"
        server, holder = map(int, line.split())
        assert listening(port)
        proc.kill()
        proc.wait(timeout=DEADLINE)
        wait_gone(server)
        _wait_released(port)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if holder is not None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(holder, signal.SIGKILL)
            with contextlib.suppress(ChildProcessError):
                os.waitpid(holder, 0)  # not our child (the viewer's): already reaped by init


def test_a_viewer_made_on_a_thread_outlives_that_thread():
    """Linux's parent-death signal follows the forking thread: it is asked for only from
    the main thread, so a viewer whose thread ended keeps its server."""
    made: list[LiveViewer] = []
    maker = threading.Thread(target=lambda: made.append(LiveViewer()))
    maker.start()
    maker.join(timeout=DEADLINE)
    assert made, "no viewer was made"
    with made[0] as viewer:
        assert viewer.browsers() == 0  # the server answers after its thread's end
        viewer.check_server()


# ------------------------------------------------------------------ Host header
def _request(port: int, host: str | None, *, websocket: bool = False) -> tuple[str, bytes]:
    """Send one raw HTTP request (GET /static/, or a WebSocket upgrade of GET /) with
    ``Host: host``; return the status line and whatever else came within a moment."""
    path = "/" if websocket else "/static/"
    lines = [f"GET {path} HTTP/1.1"] + ([f"Host: {host}"] if host is not None else [])
    if websocket:
        key = base64.b64encode(os.urandom(16)).decode()
        lines += ["Upgrade: websocket", "Connection: Upgrade", "Sec-WebSocket-Version: 13", f"Sec-WebSocket-Key: {key}"]
    with socket.create_connection(("127.0.0.1", port), timeout=DEADLINE) as s:
        s.sendall(("\r\n".join(lines) + "\r\n\r\n").encode("latin-1"))
        data = b""
        while b"\r\n\r\n" not in data:
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
        s.settimeout(1.0)  # the scene, if it is sent, follows the handshake at once
        with contextlib.suppress(TimeoutError, ConnectionError):
            while chunk := s.recv(65536):
                data += chunk
                if len(data) > 1 << 20:
                    break
    head, _, rest = data.partition(b"\r\n\r\n")
    return head.split(b"\r\n", 1)[0].decode("latin-1"), rest


@pytest.fixture(scope="module")
def scene_server():
    """A live viewer with the arm's scene in it (what a hostile page would want)."""
    arm = load_arm(TwoLinkParameters.paper("printed"))
    run = simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 0.1, samples=11)
    with LiveViewer() as viewer:
        play(arm, run, viewer=viewer, wait=False, record=False, log=lambda line: None)
        yield viewer, int(viewer.url.split(":")[2].split("/")[0])


def test_loopback_hosts_are_served(scene_server):
    _, port = scene_server
    for host in (f"127.0.0.1:{port}", f"localhost:{port}", f"LocalHost:{port}", f"[::1]:{port}"):
        status, body = _request(port, host)
        assert status == "HTTP/1.1 200 OK" and b"<html" in body.lower(), (host, status)
        status, frames = _request(port, host, websocket=True)
        assert status == "HTTP/1.1 101 Switching Protocols", (host, status)
        assert len(frames) > 100  # the scene's commands, sent to a new browser at once


def test_foreign_hosts_are_refused_with_nothing_of_the_scene(scene_server):
    _, port = scene_server
    foreign = [f"evil.example:{port}", f"127.0.0.1.evil.example:{port}", f"localhost.:{port}",
               f"localhost:{port + 1}", "localhost", "127.0.0.1", f"127.0.0.2:{port}", f"0.0.0.0:{port}",
               f"[::ffff:127.0.0.1]:{port}", f"2130706433:{port}"]
    for host in foreign:
        for websocket in (False, True):
            status, body = _request(port, host, websocket=websocket)
            assert status == "HTTP/1.1 403 Forbidden", (host, websocket, status)
            assert body.startswith(b"403: this server answers only Host 127.0.0.1:"), body[:200]
    # Missing, two at once, or not a host name at all: tornado answers 400 itself.
    for host in (None, f"127.0.0.1:{port}, evil.example", f"evil.example:{port}@localhost"):
        status, body = _request(port, host, websocket=True)
        assert status.split()[1] in ("400", "403"), (host, status)
        assert b"meshcat" not in body


def test_host_check_rules():
    assert allowed_hosts(7000) == {"127.0.0.1:7000", "localhost:7000", "[::1]:7000"}
    assert "localhost" in allowed_hosts(80) and "localhost" not in allowed_hosts(8080)
    assert host_allowed(" LOCALHOST:7000 ", 7000) and not host_allowed("localhost:7000", 7001)
    assert not host_allowed(None, 7000) and not host_allowed("", 7000)


# ------------------------------------------------------------------ up-front checks
def test_ports_timeouts_and_urls_are_checked_before_anything_starts():
    for bad in (0, -1, 65536, 99999, True, 7000.0, "7000", None):
        with pytest.raises(VizError, match=r"port must be an integer from 1 to 65535"):
            check_port(bad)
    assert check_port(1) == 1 and check_port(np.int64(65535)) == 65535
    for bad in (math.nan, math.inf, -math.inf, 0.0, -1.0, "soon", None):
        with pytest.raises(StateError, match=r"timeout must be (finite and > 0 s|finite s|a number \[s\])"):
            check_timeout(bad)
    assert check_timeout(None, none_ok=True) is None and check_timeout(np.float32(2.5)) == 2.5
    for bad in ("tcp://127.0.0.1:99999", "tcp://127.0.0.1:0", "tcp://127.0.0.1", "tcp://127.0.0.1:*",
                "tcp://127.0.0.1:６０００", "tcp://:6000", "tcp://*:6000", "udp://127.0.0.1:6000", "ipc://", 6000):
        with pytest.raises(ViewerServerError, match="bad ZMQ URL"):
            check_zmq_url(bad)
    for bad in ("tcp://a b:6000", "tcp://%:6000", "ipc://" + "x" * 300):  # passes the check, not ZMQ's
        with pytest.raises(ViewerServerError, match="cannot connect to the meshcat server at"):
            LiveViewer(bad, timeout=0.5)
    for good in ("tcp://127.0.0.1:6000", "tcp://[::1]:6000", "tcp://localhost:65535", "ipc:///tmp/meshcat"):
        assert check_zmq_url(good) == good


def test_play_refuses_a_bad_timeout_before_starting_a_server():
    arm = load_arm(TwoLinkParameters.paper("printed"))
    run = simulate(arm, [0.3, 0.2], [0.0, 0.0], 0.1, samples=11)
    before = children(os.getpid())  # the servers of other tests' viewers
    for timeout in (math.nan, math.inf, -3.0):
        with pytest.raises(StateError, match="timeout"):
            play(arm, run, timeout=timeout, log=lambda line: None)
    with pytest.raises(VizError, match="port must be an integer from 1 to 65535, got 99999"):
        play(arm, run, port=99999, log=lambda line: None)
    assert children(os.getpid()) == before  # no server was started
