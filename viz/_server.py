"""The embedded meshcat server: ``python -m twolink_pin.viz._server``, or this file run
by path as :class:`~twolink_pin.viz.LiveViewer` does (that imports no twolink_pin, so
the server is up, and watching its parent, within a fraction of a second).

meshcat's own bridge, with three changes:

* its web server listens on 127.0.0.1 only (the stock one listens on every interface);
* it serves only requests whose ``Host`` header names the loopback interface at the
  server's port (``127.0.0.1:PORT``, ``localhost:PORT``, ``[::1]:PORT``): any other
  host, as a page of another site gets after a DNS rebinding, is answered 403 before
  meshcat's handlers (the viewer page, the scene's WebSocket) see the request;
* it answers ``browsers`` with the number of connected browsers, so that a client can
  poll for one without blocking the server.

It prints one JSON line, ``{"zmq_url": ..., "web_url": ...}`` or ``{"error": ...}``.

It goes with the process that started it, however that ends (Ctrl-C, SIGTERM, SIGKILL):

* ``--stop-at-eof``: it exits when its standard input closes, even while it is still
  starting (the viewer holds the other end of that pipe; the kernel closes it);
* ``--parent-pid PID``: it exits when its parent is no longer ``PID`` (polled every
  :data:`PARENT_PERIOD`), which holds even where a process forked from the parent
  still holds the pipe's other end;
* ``--pdeathsig`` (Linux): the kernel kills it when the thread that started it ends
  (``prctl(PR_SET_PDEATHSIG)``); the viewer asks for it only from its main thread,
  whose end is the process's end.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import threading
import time
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import tornado.httputil
    import tornado.web

HOST = "127.0.0.1"
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")  # the Host names served
PARENT_PERIOD = 0.2  # [s] between two looks at the parent's pid
_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


def allowed_hosts(port: int) -> frozenset[str]:
    """The ``Host`` header values served by a web server on ``port``: the loopback names
    with the port (and without it for port 80, where browsers leave it out)."""
    hosts = {f"{name}:{port}" for name in LOOPBACK_NAMES}
    if port == 80:
        hosts.update(LOOPBACK_NAMES)
    return frozenset(hosts)


def host_allowed(host: str | None, port: int) -> bool:
    """Whether a request with ``Host: host`` is served on ``port`` (names compare
    case-insensitively; a missing header is refused)."""
    return host is not None and host.strip().lower() in allowed_hosts(port)


def _loopback_router(app: tornado.web.Application, port: int) -> Any:
    """A router sending requests with a loopback ``Host`` to ``app`` and every other
    request to a handler that answers 403 Forbidden."""
    import tornado.routing
    import tornado.web

    class LoopbackHost(tornado.routing.Matcher):
        def match(self, request: tornado.httputil.HTTPServerRequest) -> dict[str, Any] | None:
            return {} if host_allowed(request.headers.get("Host"), port) else None

    class Forbidden(tornado.web.RequestHandler):
        SUPPORTED_METHODS = ("GET", "HEAD", "POST", "DELETE", "PATCH", "PUT", "OPTIONS")

        def prepare(self) -> None:
            self.set_status(403)
            self.set_header("Content-Type", "text/plain; charset=utf-8")
            self.finish(f"403: this server answers only Host {HOST}:{port} or localhost:{port}\n")

    refuse = tornado.web.Application([(r".*", Forbidden)])
    return tornado.routing.RuleRouter([tornado.routing.Rule(LoopbackHost(), app),
                                       tornado.routing.Rule(tornado.routing.AnyMatches(), refuse)])


def _bridge_class() -> type[Any]:
    """meshcat's ZMQWebSocketBridge, listening on :data:`HOST` only, serving loopback
    ``Host`` names only, and answering ``browsers``."""
    import tornado.httpserver
    from meshcat.servers.tree import walk
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LocalBridge(ZMQWebSocketBridge):  # an Any to mypy: meshcat has no type information
        def make_app(self) -> tornado.web.Application:
            app = super().make_app()

            def listen(port: int, **kwargs: Any) -> tornado.httpserver.HTTPServer:
                # meshcat calls app.listen(port) (for each port it tries); the server
                # it starts routes through the Host check, on 127.0.0.1 only.
                server = tornado.httpserver.HTTPServer(_loopback_router(app, port), **kwargs)
                server.listen(port, address=HOST)
                return server

            app.listen = listen
            return app

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.websocket_pool = _Pool()

        def handle_zmq(self, frames: list[bytes]) -> None:
            if frames and frames[0] == b"browsers":
                self.zmq_socket.send(str(len(self.websocket_pool)).encode())
                return
            super().handle_zmq(frames)

        # meshcat writes to every browser with write_message, which raises for a browser
        # whose connection is already gone (a tab that handshook and reset the TCP
        # connection): raised inside handle_zmq, that left the ZMQ request unanswered and
        # the viewer ended ("did not answer").  A browser that is gone is dropped instead.
        def forward_to_websockets(self, frames: list[bytes]) -> None:
            _cmd, _path, data = frames
            for websocket in list(self.websocket_pool):
                _write(self.websocket_pool, websocket, data)

        def send_scene(self, websocket: Any) -> None:
            for node in walk(self.tree):
                for data in (node.object, *node.properties, node.transform, node.animation):
                    if data is not None and not _write(self.websocket_pool, websocket, data):
                        return

    return LocalBridge


class _Pool(set):
    """meshcat's set of connected browsers, from which a browser may already have been
    dropped (:func:`_write`) when its handler's ``on_close`` removes it."""

    def remove(self, item: Any) -> None:
        self.discard(item)


def _write(pool: set, websocket: Any, data: bytes) -> bool:
    """Send ``data`` to one browser; a browser whose connection is gone is dropped from
    ``pool`` and closed (returns False), never an error for the others."""
    import tornado.iostream
    import tornado.websocket

    try:
        websocket.write_message(data, binary=True)
    except (tornado.websocket.WebSocketClosedError, tornado.iostream.StreamClosedError):
        pool.discard(websocket)
        websocket.close()
        return False
    return True


def _exit_at_eof() -> None:
    """Start a thread that ends the process at once when standard input reaches its end
    (or fails): the server holds no state worth a cleaner exit, and the kernel closes
    its ports."""

    def watch() -> None:
        try:
            while os.read(0, 4096):
                pass
        except OSError:
            pass
        os._exit(0)

    threading.Thread(target=watch, name="exit-at-eof", daemon=True).start()


def _set_pdeathsig() -> None:
    """Ask Linux to SIGKILL this process when the thread that started it ends (nothing
    elsewhere, or if the call is not available)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):
        pass


def _follow_parent(pid: int) -> None:
    """Exit now if the parent is no longer ``pid`` (it died before this line), and start
    a thread that exits as soon as it is no longer (the process was re-parented)."""
    if os.getppid() != pid:
        os._exit(0)

    def watch() -> None:
        while os.getppid() == pid:
            time.sleep(PARENT_PERIOD)
        os._exit(0)

    threading.Thread(target=watch, name="follow-parent", daemon=True).start()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--port", type=int, default=None, help="web port (default: first free from 7000)")
    parser.add_argument("--zmq-port", type=int, default=None, help="ZMQ port (default: first free from 6000)")
    parser.add_argument("--stop-at-eof", action="store_true",
                        help="exit when standard input closes (the process that started the server is gone)")
    parser.add_argument("--parent-pid", type=int, default=None,
                        help="exit when the parent process is no longer this one")
    parser.add_argument("--pdeathsig", action="store_true",
                        help="Linux: be killed when the thread that started the server ends")
    args = parser.parse_args(argv)
    # All before the imports of meshcat, tornado and zmq (a second or more when loaded).
    if args.pdeathsig:
        _set_pdeathsig()
    if args.parent_pid is not None:
        _follow_parent(args.parent_pid)  # after the prctl: a parent gone meanwhile is seen here
    if args.stop_at_eof:
        _exit_at_eof()
    for name, port in (("web", args.port), ("zmq", args.zmq_port)):
        if port is not None and not 1 <= port <= 65535:
            print(json.dumps({"error": f"port {port} is not in 1..65535", "which": name}), flush=True)
            return 3
    import zmq

    try:
        bridge = _bridge_class()(
            zmq_url=None if args.zmq_port is None else f"tcp://{HOST}:{args.zmq_port}", host=HOST, port=args.port
        )
    except (OSError, zmq.error.ZMQError) as err:
        which = "zmq" if isinstance(err, zmq.error.ZMQError) else "web"
        print(json.dumps({"error": str(err), "which": which, "errno": getattr(err, "errno", None)}), flush=True)
        return 3
    print(json.dumps({"zmq_url": bridge.zmq_url, "web_url": bridge.web_url}), flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
