"""The live viewer's server handling: loopback only, clear errors instead of hangs, and
the `twolink view` command."""

from __future__ import annotations

import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from twolink_pin.viz import (
    BrowserTimeoutError,
    LiveViewer,
    TrajectoryMismatchError,
    ViewerServerError,
    play,
)

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.cli import main
from twolink_pin.simulation import simulate


@pytest.fixture(scope="module")
def arm():
    return load_arm(TwoLinkParameters.paper())


@pytest.fixture(scope="module")
def run(arm):
    return simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 0.3, samples=31)


@pytest.fixture(scope="module")
def viewer():
    with LiveViewer() as v:
        yield v


def _listening(port: int) -> list[str]:
    """Local addresses (hex, as in /proc/net/tcp*) listening on ``port``."""
    out = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            address, port_hex = fields[1].rsplit(":", 1)
            if fields[3] == "0A" and int(port_hex, 16) == port:
                out.append(address)
    return out


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="reads Linux's /proc/net/tcp")
def test_embedded_server_listens_on_loopback_only(viewer):
    web_port = int(viewer.url.split(":")[2].split("/")[0])
    zmq_port = int(viewer.zmq_url.rsplit(":", 1)[1])
    for port in (web_port, zmq_port):
        assert _listening(port) == ["0100007F"]  # 127.0.0.1, and nothing on tcp6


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
    port = _free_port()
    start = time.monotonic()
    with pytest.raises(ViewerServerError, match=rf"tcp://127.0.0.1:{port} did not answer within 0.5 s"):
        LiveViewer(f"tcp://127.0.0.1:{port}", timeout=0.5)
    assert time.monotonic() - start < 5
    with pytest.raises(ViewerServerError, match=r"bad ZMQ URL 'localhost:6000'"):
        LiveViewer("localhost:6000")


def test_no_browser_is_a_timeout_error(arm, run, viewer):
    with pytest.raises(BrowserTimeoutError, match=r"no browser opened http://127.0.0.1:\d+/static/ within 0.3 s"):
        play(arm, run, viewer=viewer, timeout=0.3, log=lambda s: None)


def test_play_streams_at_the_requested_speed(arm, run, viewer):
    """0.3 s of motion at speed 0.5 takes about 0.6 s of wall time (not faster)."""
    lines: list[str] = []
    start = time.monotonic()
    play(arm, run, viewer=viewer, wait=False, speed=0.5, record=False, log=lines.append)
    elapsed = time.monotonic() - start
    assert elapsed >= 0.6
    assert lines[0] == f"meshcat: open {viewer.url}" and len(lines) == 2
    match = re.fullmatch(r"played 0.3 s of motion in ([0-9.]+) s \((\d+) frames, \d+ per second\)", lines[1])
    assert match and 0.6 <= float(match.group(1)) < 5 and int(match.group(2)) >= 10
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
    result = subprocess.run([sys.executable, "-m", "twolink_pin.cli", "view", str(saved), "--source", "erd:ur5",
                             "--html", str(tmp_path / "x.html")], capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 1
    assert result.stderr.count("\n") == 1 and "joints" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "x.html").exists()
    result = subprocess.run([sys.executable, "-m", "twolink_pin.cli", "view", str(saved), "--speed", "0"],
                            capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 1 and "--speed must be > 0" in result.stderr


def test_cli_view_embedded_server_and_loop(run, viewer, tmp_path):
    """--exit plays on an embedded server and stops it; --loop keeps replaying until Ctrl-C."""
    saved = tmp_path / "run.npz"
    run.save(saved)
    done = subprocess.run([sys.executable, "-m", "twolink_pin.cli", "view", str(saved), "--no-wait", "--exit"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    url = re.search(r"meshcat: open (http://127\.0\.0\.1:(\d+)/static/)", done.stdout)
    assert url and "played" in done.stdout
    assert _listening(int(url.group(2))) == []  # the embedded server is gone
    looping = subprocess.Popen([sys.executable, "-m", "twolink_pin.cli", "view", str(saved), "--zmq-url",
                                viewer.zmq_url, "--no-wait", "--loop"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        assert looping.stdout.readline().startswith("meshcat: open")
        time.sleep(1.5)  # five passes of the 0.3 s run
        assert looping.poll() is None
        looping.send_signal(signal.SIGINT)
        out, err = looping.communicate(timeout=30)
    finally:
        if looping.poll() is None:
            looping.kill()
            looping.wait()
    assert looping.returncode == 130 and "interrupted" in err and "Traceback" not in err
    assert "played" not in out
