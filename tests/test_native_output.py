"""capture_stderr catches what urdfdom prints (the very text it would have put on the
terminal), leaves file descriptor 2 and other threads' output alone, restores
console_bridge's handler on every path, and keeps concurrent captures apart."""

from __future__ import annotations

import os
import sys
import threading

import pinocchio as pin
import pytest

from twolink_pin import TwoLinkParameters
from twolink_pin.urdf_io import _native_output
from twolink_pin.urdf_io._native_output import capture_stderr
from twolink_pin.urdf_io.writer import twolink_urdf


def _bad_urdf(joint: str = "joint1") -> str:
    """A URDF urdfdom refuses, printing why: a revolute limit without an effort."""
    good = twolink_urdf(TwoLinkParameters.paper())
    bad = good.replace('<joint name="joint1" type="continuous">',
                       '<joint name="joint1" type="revolute"><limit lower="-1" upper="1"/>', 1)
    assert bad != good
    return bad.replace('name="joint1"', f'name="{joint}"')


BAD = _bad_urdf()


def _build(text: str = BAD) -> None:
    with pytest.raises(ValueError, match="does not contain a valid URDF model"):
        pin.buildModelFromXML(text)


def _uncaptured_report(capfd: pytest.CaptureFixture) -> str:
    """What urdfdom prints on fd 2 for BAD when nothing catches it."""
    capfd.readouterr()
    _build()
    return capfd.readouterr().err.strip()


def _fd2_identity() -> tuple[int, int]:
    stat = os.fstat(2)
    return stat.st_dev, stat.st_ino


def test_console_bridge_is_reached_on_linux() -> None:
    if not sys.platform.startswith("linux"):
        pytest.skip("the console_bridge route is checked where its library is found by RTLD_NOLOAD")
    assert _native_output._console_bridge() is not None  # else every capture takes the fd 2 fallback


def test_the_caught_text_is_what_urdfdom_would_have_printed(capfd: pytest.CaptureFixture) -> None:
    report = _uncaptured_report(capfd)
    assert "joint [joint1]: limit has no effort" in report
    with capture_stderr() as printed:
        _build()
    assert printed.text == report
    assert capfd.readouterr().err == ""


def test_other_threads_output_on_fd2_is_not_hidden(capfd: pytest.CaptureFixture) -> None:
    before = _fd2_identity()

    def other_thread() -> None:
        os.write(2, b"another thread's line\n")

    with capture_stderr() as printed:
        assert _fd2_identity() == before  # fd 2 is not redirected during the block
        writer = threading.Thread(target=other_thread)
        writer.start()
        writer.join()
        _build()
    err = capfd.readouterr().err
    assert err == "another thread's line\n"
    assert "limit has no effort" in printed.text and "another thread" not in printed.text


def test_handler_and_fd2_are_restored_when_the_block_raises(capfd: pytest.CaptureFixture) -> None:
    report = _uncaptured_report(capfd)
    before = _fd2_identity()
    with pytest.raises(RuntimeError, match="inside"), capture_stderr() as printed:
        _build()
        raise RuntimeError("inside")
    assert printed.text == report  # the text is there although the block raised
    assert _fd2_identity() == before
    assert _uncaptured_report(capfd) == report  # urdfdom prints to the terminal again


def test_concurrent_captures_see_only_their_own_messages() -> None:
    names = ("alpha", "beta", "gamma")
    texts: dict[str, list[str]] = {name: [] for name in names}
    start = threading.Barrier(len(names))

    def worker(name: str) -> None:
        text = _bad_urdf(name)
        start.wait()
        for _ in range(30):
            with capture_stderr() as printed, pytest.raises(ValueError):
                pin.buildModelFromXML(text)
            texts[name].append(printed.text)

    threads = [threading.Thread(target=worker, args=(name,)) for name in names]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for name, seen in texts.items():
        assert len(seen) == 30
        for text in seen:
            assert f"joint [{name}]: limit has no effort" in text
            assert not any(f"[{other}]" in text for other in names if other != name), text


def test_fd2_fallback_catches_the_same_text_and_restores_fd2(monkeypatch, capfd: pytest.CaptureFixture) -> None:
    report = _uncaptured_report(capfd)
    before = _fd2_identity()
    monkeypatch.setattr(_native_output, "_console_bridge", lambda: None)
    with capture_stderr() as printed:
        _build()
    assert printed.text == report and _fd2_identity() == before
    with pytest.raises(RuntimeError), capture_stderr() as printed:
        _build()
        raise RuntimeError("inside")
    assert printed.text == report and _fd2_identity() == before
    monkeypatch.setattr(sys, "stderr", None)  # pythonw, or a daemon without a stderr
    with capture_stderr() as printed:
        _build()
    assert printed.text == report and _fd2_identity() == before
    monkeypatch.undo()
    assert capfd.readouterr().err == ""
