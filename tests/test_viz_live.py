"""The live viewer's server handling: loopback only, clear errors instead of hangs, and
the `twolink view` command."""

from __future__ import annotations

import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import zmq

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.cli import main
from twolink_pin.simulation.motion import simulate
from twolink_pin.viz import (
    BrowserTimeoutError,
    LiveViewer,
    TrajectoryMismatchError,
    ViewerServerError,
    play,
)

from .cli_processes import DEADLINE, free_port, listening


@pytest.fixture(scope="module")
def arm():
    return load_arm(TwoLinkParameters.paper("printed"))


@pytest.fixture(scope="module")
def run(arm):
    return simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 0.3, samples=31)


@pytest.fixture(scope="module")
def viewer():
    with LiveViewer() as v:
        yield v


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="reads Linux's /proc/net/tcp")
def test_embedded_server_listens_on_loopback_only(viewer):
    web_port = int(viewer.url.split(":")[2].split("/")[0])
    zmq_port = int(viewer.zmq_url.rsplit(":", 1)[1])
    for port in (web_port, zmq_port):
        assert listening(port) == ["0100007F"]  # 127.0.0.1, and nothing on tcp6


def test_busy_port_is_a_clear_error():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(ViewerServerError, match=rf"web port {port} on 127.0.0.1 is busy"):
            LiveViewer(port=port)
        with pytest.raises(ViewerServerError, match=rf"ZMQ port {port} on 127.0.0.1 is busy"):
            LiveViewer(zmq_port=port)


def test_silent_server_times_out_instead_of_hanging():
    port = free_port()
    start = time.monotonic()
    with pytest.raises(ViewerServerError, match=rf"tcp://127.0.0.1:{port} did not answer within 0.5 s"):
        LiveViewer(f"tcp://127.0.0.1:{port}", timeout=0.5)
    assert time.monotonic() - start < DEADLINE  # returned: a generous bound, not a speed test
    with pytest.raises(ViewerServerError, match=r"bad ZMQ URL 'localhost:6000'"):
        LiveViewer("localhost:6000")


def test_no_browser_is_a_timeout_error(arm, run, viewer):
    with pytest.raises(BrowserTimeoutError, match=r"no browser opened http://127.0.0.1:\d+/static/ within 0.3 s"):
        play(arm, run, viewer=viewer, timeout=0.3, log=lambda s: None)


def test_an_interrupted_request_leaves_the_viewer_usable():
    """Ctrl-C while a request waits for its answer (here SIGALRM's handler raising
    KeyboardInterrupt) drops that request; the next one is answered."""
    context = zmq.Context.instance()
    server = context.socket(zmq.REP)
    server.setsockopt(zmq.LINGER, 0)
    url = f"tcp://127.0.0.1:{server.bind_to_random_port('tcp://127.0.0.1')}"
    release = threading.Event()

    def serve() -> None:
        assert server.recv_multipart() == [b"url"]
        server.send(b"http://127.0.0.1:9/static/")
        assert server.recv_multipart() == [b"held"]
        release.wait(DEADLINE)
        server.send(b"too late")  # to the dropped socket: ZMQ discards it
        assert server.recv_multipart() == [b"next"]
        server.send(b"ok")

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    previous = signal.signal(signal.SIGALRM, interrupt)
    try:
        with LiveViewer(url) as viewer:
            signal.setitimer(signal.ITIMER_REAL, 0.2)
            with pytest.raises(KeyboardInterrupt):
                viewer.request(b"held", timeout=DEADLINE)
            release.set()
            assert viewer.request(b"next") == b"ok"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        release.set()
        thread.join(timeout=DEADLINE)
        server.close(linger=0)


def test_play_streams_at_the_requested_speed(arm, run, viewer):
    """0.3 s of motion at speed 0.5 takes at least 0.6 s of wall time (not faster); how
    many frames it shows depends on the machine's load, but never fewer than the first
    and the last."""
    lines: list[str] = []
    start = time.monotonic()
    play(arm, run, viewer=viewer, wait=False, speed=0.5, record=False, log=lines.append)
    elapsed = time.monotonic() - start
    assert elapsed >= 0.6
    assert lines[0] == f"meshcat: open {viewer.url}" and len(lines) == 2
    match = re.fullmatch(r"played 0.3 s of motion in ([0-9.]+) s \((\d+) frames, \d+ per second\)", lines[1])
    assert match and 0.6 <= float(match.group(1)) < DEADLINE and int(match.group(2)) >= 2
    with pytest.raises(TrajectoryMismatchError, match=r"joints \['joint1', 'joint2'\] do not match the arm erd:ur5"):
        play(load_arm("erd:ur5"), run, viewer=viewer, wait=False)


def test_cli_view_html_and_live(arm, run, viewer, tmp_path, capsys):
    saved = tmp_path / "run.npz"
    run.save(saved)
    out = tmp_path / "run.html"
    assert main(["view", str(saved), "--html", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"wrote {out}" in printed and f"({out.stat().st_size} bytes;" in printed
    assert main(["view", str(saved), "--zmq-url", viewer.zmq_url, "--no-wait", "--speed", "4"]) == 0
    assert "played" in capsys.readouterr().out


def test_cli_view_refuses_another_arms_run(run, tmp_path):
    saved = tmp_path / "run.npz"
    run.save(saved)
    # -W: ur5's load warning (its limits are not enforced) is told elsewhere; this is the error line alone
    result = subprocess.run([sys.executable, "-W", "ignore::UserWarning", "-m", "twolink_pin.cli", "view", str(saved),
                             "--source", "erd:ur5",
                             "--html", str(tmp_path / "x.html")],
                            capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 1
    assert result.stderr.count("\n") == 1 and "joints" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "x.html").exists()
    result = subprocess.run([sys.executable, "-m", "twolink_pin.cli", "view", str(saved), "--speed", "0"],
                            capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 1 and "--speed must be > 0" in result.stderr


def test_cli_view_embedded_server_exits(run, tmp_path):
    """--exit plays on an embedded server and stops it (Ctrl-C and SIGTERM in every phase,
    --loop included: test_cli_stop.py)."""
    saved = tmp_path / "run.npz"
    run.save(saved)
    port = free_port()  # not meshcat's first free from 7000, which a test run beside this one may take
    done = subprocess.run([sys.executable, "-m", "twolink_pin.cli", "view", str(saved), "--no-wait", "--exit",
                           "--port", str(port)], capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert f"meshcat: open http://127.0.0.1:{port}/static/" in done.stdout and "played" in done.stdout
    assert listening(port) == []  # the embedded server is gone


def test_static_html_is_the_servers_page_of_the_scene_just_played(arm, run):
    with LiveViewer() as fresh:
        empty = fresh.static_html()
        play(arm, run, viewer=fresh, wait=False, record=False, log=lambda line: None)
        page = fresh.static_html()
    assert "<!DOCTYPE html>" in page[:200] and len(empty) > 100_000  # meshcat's viewer code travels with it
    assert len(page) > len(empty) + 1_000  # and now the arm's scene (its commands, embedded) as well
