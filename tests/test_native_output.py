"""capture_stderr catches what urdfdom prints (the very text it would have put on the
terminal), puts file descriptor 2 back on every path, and keeps concurrent captures apart;
load_arm puts that text into its URDFError and none of it reaches the terminal."""

from __future__ import annotations

import os
import sys
import threading

import pinocchio as pin
import pytest

from twolink_pin import TwoLinkParameters, URDFError, load_arm
from twolink_pin.urdf_io._native_output import capture_stderr
from twolink_pin.urdf_io.writer import twolink_urdf


def _bad_urdf(joint: str = "joint1") -> str:
    """A URDF urdfdom refuses, printing why: a revolute limit without an effort."""
    good = twolink_urdf(TwoLinkParameters.paper("printed"))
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


def test_the_caught_text_is_what_urdfdom_would_have_printed(capfd: pytest.CaptureFixture) -> None:
    report = _uncaptured_report(capfd)
    assert "joint [joint1]: limit has no effort" in report
    with capture_stderr() as printed:
        _build()
    assert printed.text == report
    assert capfd.readouterr().err == ""


def test_fd2_is_restored_when_the_block_raises(capfd: pytest.CaptureFixture) -> None:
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


def test_without_a_python_stderr_the_text_is_still_caught(monkeypatch, capfd: pytest.CaptureFixture) -> None:
    report = _uncaptured_report(capfd)
    before = _fd2_identity()
    monkeypatch.setattr(sys, "stderr", None)  # pythonw, or a daemon without a stderr
    with capture_stderr() as printed:
        _build()
    assert printed.text == report and _fd2_identity() == before
    monkeypatch.undo()
    assert capfd.readouterr().err == ""


def test_load_arm_puts_the_parser_report_in_its_error_and_nothing_on_the_terminal(capfd: pytest.CaptureFixture) -> None:
    nameless = twolink_urdf(TwoLinkParameters.paper()).replace('<robot name="twolink">', "<robot>", 1)
    capfd.readouterr()
    with pytest.raises(ValueError):
        pin.buildModelFromXML(nameless)
    report = capfd.readouterr().err  # what urdfdom prints when nothing catches it
    assert "No name given for the robot" in report
    with pytest.raises(URDFError, match=r"Pinocchio could not build the model \(.*No name given for the robot"):
        load_arm(nameless)
    assert capfd.readouterr().err == ""
