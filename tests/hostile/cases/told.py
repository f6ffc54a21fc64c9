"""Browsers that vanish from the live viewer, and what must be told rather than
silently ignored (issue 24).

Live server: a WebSocket client that completes the handshake and then resets the TCP
connection (SO_LINGER 0), closes it without a close frame, half-closes it, or resets it
mid-handshake.  The viewer must go on serving: the next scene is sent and answered, and
the vanished browsers are not counted.

Told: a URDF's revolute limits are not enforced (a URDFWarning at load, seen in ``info``
and ``simulate``); a Lyapunov horizon is never negative (an initial error past the
tolerance has no horizon, and says so); an identified URDF carries no gravity, and
``identify`` says how to load it with the arm's.
"""

from __future__ import annotations

import base64
import math
import os
import socket
import struct
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tests.hostile.corpus import Accepted, CliCall, Warned, case
from tests.urdf_edits import revolute
from twolink_pin.errors import URDFWarning

_DEADLINE = 10.0  # [s] for one raw client's handshake


def _handshake(port: int, *, complete: bool = True) -> socket.socket:
    """A raw client of the viewer's web server, its WebSocket handshake sent (and its
    answer read when ``complete``)."""
    s = socket.create_connection(("127.0.0.1", port), timeout=_DEADLINE)
    key = base64.b64encode(os.urandom(16)).decode()
    request = (f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
               f"Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: {key}\r\n\r\n").encode()
    if not complete:
        s.sendall(request[: len(request) // 2])
        return s
    s.sendall(request)
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = s.recv(4096)
        if not chunk:
            break
        data += chunk
    if not data.startswith(b"HTTP/1.1 101"):
        raise AssertionError(f"no WebSocket handshake: {data[:80]!r}")
    return s


def _reset(s: socket.socket) -> None:
    s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))  # close sends RST
    s.close()


#: How a browser vanishes: a function of the port.
VANISH: dict[str, Callable[[int], None]] = {
    "handshake-then-reset": lambda port: _reset(_handshake(port)),
    "handshake-then-close-without-frame": lambda port: _handshake(port).close(),
    "handshake-then-half-close": lambda port: _handshake(port).shutdown(socket.SHUT_WR),
    "half-a-handshake-then-reset": lambda port: _reset(_handshake(port, complete=False)),
    "handshake-garbage-frame-reset": lambda port: (lambda s: (s.sendall(b"\x82\xff" + os.urandom(12)), _reset(s)))(
        _handshake(port)),
}


def _survives(vanish: Callable[[int], None], count: int) -> Callable[[], Any]:
    def action() -> Any:
        import numpy as np

        from twolink_pin import TwoLinkParameters, load_arm, simulate
        from twolink_pin.viz import LiveViewer, play

        arm = load_arm(TwoLinkParameters.paper())
        run = simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 0.1, samples=11)
        with LiveViewer() as viewer:
            play(arm, run, viewer=viewer, wait=False, record=False, log=lambda line: None)
            port = int(viewer.url.split(":")[2].split("/")[0])
            for _ in range(count):
                vanish(port)
            for _ in range(3):  # the scene again, streamed to every browser the server holds
                play(arm, run, viewer=viewer, wait=False, record=False, log=lambda line: None)
            time.sleep(0.5)
            viewer.check_server()
            return viewer.browsers()

    return action


def _none_left(browsers: Any) -> None:
    assert browsers in (0, None), f"{browsers} vanished browsers still counted"


for _how, _vanish in VANISH.items():
    for _count in (1, 3, 20):
        case(f"live/{_how}-x{_count}", 34, Accepted(_none_left),
             time_ceiling=120.0)(lambda tmp, v=_vanish, n=_count: _survives(v, n))


# ---------------------------------------------------------------------- told: revolute limits
LIMITS = {"pm1": ("-1", "1"), "zero": ("0", "0"), "pm-pi": ("-3.14159", "3.14159"), "huge": ("-1e9", "1e9"),
          "one-sided": ("0", "2")}


def _load(text: str) -> Callable[[], Any]:
    def action() -> Any:
        from twolink_pin import load_arm

        return load_arm(text)

    return action


for _name, (_lo, _hi) in LIMITS.items():
    case(f"told/revolute-limits-{_name}-load", 36, Warned(URDFWarning, ("joint2", "not enforced")))(
        lambda tmp, lo=_lo, hi=_hi: _load(revolute(lo, hi)))


def _chain(n: int) -> str:
    inertial = ('<inertial><origin xyz="0.5 0 0"/><mass value="1"/>'
                '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>')
    links = "".join(f'<link name="l{i}">{inertial if i else ""}</link>' for i in range(n + 1))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
                     f'<origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" '
                     f'velocity="1"/></joint>' for i in range(1, n + 1))
    return f'<robot name="chain">{links}{joints}</robot>'


for _n in (3, 12):
    _more = () if _n <= 4 else (f"and {_n - 4} more",)
    case(f"told/revolute-limits-chain-of-{_n}", 36, Warned(URDFWarning, ("'j1' [-1, 1] rad", *_more)))(
        lambda tmp, n=_n: _load(_chain(n)))


for _cmd in ("info", "simulate"):
    def _cli(tmp: Path, cmd: str = _cmd) -> CliCall:
        (tmp / "rev.urdf").write_text(revolute("-1", "1"), encoding="utf-8")
        argv = ("info", "rev.urdf") if cmd == "info" else ("simulate", "rev.urdf", "--t-final", "0.2", "--out",
                                                           "r.npz")
        return CliCall(argv, ok=True, says=("joint2", "not enforced"))

    case(f"told/revolute-limits-{_cmd}-says-so", 36, produces=("rev.urdf", "r.npz"))(_cli)


# ---------------------------------------------------------------------- told: Lyapunov horizon
HORIZONS = {  # (lambda [1/s], initial error [rad], tolerated [rad]) -> expected horizon [s]
    "error-above-tolerance": ((0.104, 0.055, 0.01), 0.0),
    "error-equal-tolerance": ((1.0, 0.1, 0.1), 0.0),
    "error-far-above": ((5.0, 1.0, 1e-6), 0.0),
    "not-chaotic": ((-0.3, 1e-9, 0.1), math.inf),
    "zero-exponent": ((0.0, 1e-9, 0.1), math.inf),
    "ordinary": ((2.0, 1e-9, 0.1), math.log(0.1 / 1e-9) / 2.0),
}


def _horizon(args: tuple[float, float, float]) -> Callable[[], Any]:
    def action() -> Any:
        from twolink_pin.analysis.lyapunov import horizon

        return horizon(*args)

    return action


def _equals(expected: float) -> Callable[[Any], None]:
    def check(value: Any) -> None:
        assert value == expected or math.isclose(value, expected, rel_tol=1e-12), (value, expected)

    return check


for _name, (_args, _expected) in HORIZONS.items():
    case(f"told/lyapunov-horizon-{_name}", 36, Accepted(_equals(_expected)))(lambda tmp, a=_args: _horizon(a))


def _log(tmp: Path, gravity: float | None = None) -> str:
    """A log of the paper's arm with springs and dampers (so that every estimate is
    physical: a zero damping comes out slightly negative, rightly refused), recorded at
    ``gravity`` (the paper's when None), the gravity the identification is told."""
    from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate

    arm = load_arm(TwoLinkParameters.paper(), springs=[Spring(40.0, 0.0), Spring(15.0, 0.0)], damping=[0.3, 0.2],
                   gravity=gravity)
    simulate(arm, [0.4, 0.2], [0.0, 0.0], 6.0, samples=1201).save(tmp / "log.npz")
    return "log.npz"


@case("told/identify-noise-above-tolerance-has-no-horizon", 36, produces=("log.npz", "id.urdf"),
      time_ceiling=180.0)
def _no_horizon(tmp: Path) -> CliCall:
    return CliCall(("identify", "paper", _log(tmp), "--inertia", "source", "--noise", "0.05", "--tolerance", "0.01",
                    "--out", "id.urdf"), ok=True, says=("stays within 0.01 rad for 0 s of",))  # 0 s, never < 0


# ---------------------------------------------------------------------- told: gravity of an identified URDF
for _g in ("paper", "3.71", "24.79"):
    def _gravity(tmp: Path, g: str = _g) -> CliCall:
        extra = () if g == "paper" else ("--gravity", g)
        shown = "9.8" if g == "paper" else g
        log = _log(tmp, None if g == "paper" else float(g))
        return CliCall(("identify", "paper", log, "--inertia", "source", "--holdout", "0", *extra,
                        "--out", "id.urdf"), ok=True, says=("carries no gravity", f"--gravity {shown}"))

    case(f"told/identified-urdf-gravity-{_g}", 36, produces=("log.npz", "id.urdf"), time_ceiling=180.0)(_gravity)
