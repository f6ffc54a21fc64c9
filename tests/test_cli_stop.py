"""Ctrl-C (SIGINT) and SIGTERM stop ``twolink view`` and ``twolink modes --view`` in
every phase, and the embedded meshcat server goes with them.

Each case starts the command, waits for the phase (a line it prints, the server's
process started, a request reaching a stand-in server), signals it there, and waits
with a generous deadline for the exit.  The SIGINT cases are tried several times per
phase, one of them with SIGINT inherited ignored (as a background job of a shell script
starts), so that a lost signal fails every run, not one in ten.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading

import numpy as np
import pytest
import zmq

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.simulation.motion import simulate

from .cli_processes import DEADLINE, Cli, free_port, listening, wait_gone

pytestmark = pytest.mark.skipif(not os.path.exists("/proc/self/task"), reason="reads Linux's /proc")

#: (signal, started with SIGINT ignored) of the tries in each phase.
TRIES = [(signal.SIGINT, False), (signal.SIGINT, True), (signal.SIGINT, False), (signal.SIGTERM, False)]
STATUS = {signal.SIGINT: (130, "interrupted"), signal.SIGTERM: (143, "terminated")}


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A 0.3 s motion saved as .npz (its readout runs from t = 0.00 s to t = 0.30 s)."""
    arm = load_arm(TwoLinkParameters.paper("printed"))
    path = tmp_path_factory.mktemp("stop") / "run.npz"
    simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 0.3, samples=31).save(path)
    return str(path)


class FakeMeshcat:
    """A stand-in meshcat server for one process: a ZMQ REP socket on 127.0.0.1
    answered by a thread, which answers ``url`` and every scene command and signals the
    process once, at the phase ``when``:

    - ``"url"`` (connecting): on receipt of the first request, whose answer it holds;
    - ``"frame"``: on receipt of the first pose of the second frame of the stream (after
      the first ``t = 0.00 s`` readout), whose answer it holds;
    - ``"pass end"``: right after answering the end readout (``t = 0.30 s``) of the
      second pass of ``--loop``, as the third begins (each starts with ``t = 0.00 s``).

    A held answer is sent on :meth:`release` (its client is gone; ZMQ drops it).
    """

    def __init__(self, when: str, signum: int) -> None:
        self.when, self.signum = when, signum
        self._context = zmq.Context()
        self._socket = self._context.socket(zmq.REP)
        self._socket.setsockopt(zmq.LINGER, 0)
        self.zmq_url = f"tcp://127.0.0.1:{self._socket.bind_to_random_port('tcp://127.0.0.1')}"
        self.passes = 0
        self._pid: int | None = None
        self._aimed = threading.Event()
        self.fired = threading.Event()
        self._release = threading.Event()
        self._closed = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def aim(self, pid: int) -> None:
        """The process to signal."""
        self._pid = pid
        self._aimed.set()

    def release(self) -> None:
        self._release.set()

    def _fire(self) -> None:
        assert self._aimed.wait(DEADLINE)
        os.kill(self._pid, self.signum)
        self.fired.set()

    def _serve(self) -> None:
        while not self._closed.is_set():
            if not self._socket.poll(50):
                continue
            frames = self._socket.recv_multipart()
            body = b"".join(frames[1:])
            armed = not self.fired.is_set()
            hold = armed and (self.when == "url" or (self.when == "frame" and self.passes >= 1
                                                      and frames[0] == b"set_transform"))
            after = armed and self.when == "pass end" and self.passes >= 2 and b"t = 0.30 s" in body
            self.passes += b"t = 0.00 s" in body
            if hold:
                self._fire()
                self._release.wait(DEADLINE)
            self._socket.send(b"http://127.0.0.1:9/static/" if frames[0] == b"url" else b"ok")
            if after:
                self._fire()

    def close(self) -> None:
        self._closed.set()
        self._release.set()
        self._thread.join(timeout=DEADLINE)
        self._socket.close(linger=0)
        self._context.term()


def _check_stopped(cli: Cli, status: int, signum: int, command: str = "view") -> None:
    code, word = STATUS[signum]
    assert status == code, (status, cli.out, cli.stderr())
    assert cli.stderr() == f"twolink {command}: {word}\n"


def _start_tries(stack: contextlib.ExitStack, *args: str, tries: list[tuple[int, bool]] = TRIES) -> list[Cli]:
    """One process per try, all started at once (they load each other, which is a test
    in itself); killed at the end of ``stack`` if still running."""
    return [stack.enter_context(Cli(*args, sigint_ignored=ignored)) for _, ignored in tries]


@pytest.mark.parametrize("phase", ["url", "frame", "pass end"])
def test_view_stops_at_once_on_an_external_server(saved, phase):
    """Connecting (the server has the request and does not answer), during a frame (the
    same), and as one pass of --loop ends and the next begins."""
    with contextlib.ExitStack() as stack:
        fakes = [FakeMeshcat(phase, signum) for signum, _ in TRIES]
        for fake in fakes:
            stack.callback(fake.close)
        clis = [stack.enter_context(Cli("view", saved, "--zmq-url", fake.zmq_url, "--no-wait", "--loop",
                                        sigint_ignored=ignored)) for fake, (_, ignored) in zip(fakes, TRIES)]
        for fake, cli in zip(fakes, clis):
            fake.aim(cli.proc.pid)
        for fake, cli, (signum, _) in zip(fakes, clis, TRIES):
            assert fake.fired.wait(DEADLINE), f"no {phase} request reached the server; printed {cli.out}"
            status = cli.finish()
            fake.release()
            _check_stopped(cli, status, signum)
            assert not any(line.startswith("played") for line in cli.out)


@pytest.mark.parametrize("phase", ["start", "browser", "serving"])
def test_view_stops_its_embedded_server(saved, phase):
    """While the embedded server starts, while waiting for a browser, and while serving
    the recorded animation after playback: the command exits and the server is gone."""
    ports = [free_port() for _ in TRIES]  # see free_port: checked below, so not from 7000
    with contextlib.ExitStack() as stack:
        clis = [stack.enter_context(Cli("view", saved, "--port", str(port), *(["--no-wait"] * (phase == "serving")),
                                        sigint_ignored=ignored)) for port, (_, ignored) in zip(ports, TRIES)]
        servers = []
        for cli, (signum, _) in zip(clis, TRIES):
            if phase != "start":
                cli.wait_line("meshcat: open")
                cli.wait_line("waiting for a browser" if phase == "browser" else "played;")
            servers.append(cli.wait_child())
            cli.proc.send_signal(signum)
        for cli, server, (signum, _) in zip(clis, servers, TRIES):
            status = cli.finish()
            wait_gone(server)
            if phase == "serving" and signum == signal.SIGINT:  # Ctrl-C is how serving ends
                assert status == 0 and cli.stderr() == "", (status, cli.stderr())
            else:
                _check_stopped(cli, status, signum)
    for port in ports:
        assert listening(port) == []


@pytest.mark.parametrize("phase", ["browser", "playing"])
def test_modes_view_stops_its_embedded_server(phase):
    """``twolink modes --view`` while it waits for a browser and while it plays."""
    with contextlib.ExitStack() as stack:
        tries = TRIES[1::2]  # SIGINT inherited ignored, SIGTERM: the rest is view's code
        clis = _start_tries(stack, "modes", "paper", "--view", *(["--no-wait"] if phase == "playing" else []),
                            tries=tries)
        servers = []
        for cli, (signum, _) in zip(clis, tries):
            cli.wait_line("meshcat: open")
            if phase == "browser":
                cli.wait_line("waiting for a browser")
            servers.append(cli.wait_child())
            cli.proc.send_signal(signum)
        for cli, server, (signum, _) in zip(clis, servers, tries):
            status = cli.finish()
            wait_gone(server)
            _check_stopped(cli, status, signum, "modes")
