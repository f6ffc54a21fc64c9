"""The embedded meshcat server, run as ``python -m twolink_pin.viz._server``.

meshcat's own bridge, with two changes: its web server listens on 127.0.0.1 only (the
stock one listens on every interface), and it answers ``browsers`` with the number of
connected browsers, so that a client can poll for one without blocking the server.
It prints one JSON line, ``{"zmq_url": ..., "web_url": ...}`` or ``{"error": ...}``.
"""

from __future__ import annotations

import argparse
import json
import sys

HOST = "127.0.0.1"


def _bridge_class():
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LocalBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kwargs: listen(port, address=HOST, **kwargs)
            return app

        def handle_zmq(self, frames):
            if frames and frames[0] == b"browsers":
                self.zmq_socket.send(str(len(self.websocket_pool)).encode())
                return
            super().handle_zmq(frames)

    return LocalBridge


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--port", type=int, default=None, help="web port (default: first free from 7000)")
    parser.add_argument("--zmq-port", type=int, default=None, help="ZMQ port (default: first free from 6000)")
    args = parser.parse_args(argv)
    import zmq

    try:
        bridge = _bridge_class()(
            zmq_url=None if args.zmq_port is None else f"tcp://{HOST}:{args.zmq_port}", host=HOST, port=args.port
        )
    except (OSError, zmq.error.ZMQError) as err:
        which = "zmq" if isinstance(err, zmq.error.ZMQError) else "web"
        print(json.dumps({"error": str(err), "which": which}), flush=True)
        return 3
    print(json.dumps({"zmq_url": bridge.zmq_url, "web_url": bridge.web_url}), flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
