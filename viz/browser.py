"""Headless Chromium driven over the DevTools protocol on a pipe (no port, no extra
package): open a page, record every network request it makes, evaluate JavaScript,
take screenshots.  Used by the tests and to make screenshots of an exported page::

    python -m twolink_pin.viz.browser run.html --at 1.0 --at 4.0 --out shots/

The browser runs with the flags an offline, root, GPU-less machine needs (software
WebGL through SwiftShader) and a fresh profile directory that is deleted afterwards.
"""

from __future__ import annotations

import argparse
import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from twolink_pin._atomic import write_bytes
from twolink_pin.errors import VizError

if TYPE_CHECKING:
    from typing_extensions import Self  # typing.Self from Python 3.11

FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
    "--disable-default-apps", "--mute-audio", "--hide-scrollbars",
)


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome executable on PATH, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


@dataclass
class Request:
    """One request the page made: its URL, HTTP method and resource type (``Document``, ``Image`` ...)."""

    url: str
    method: str
    resource_type: str


@dataclass
class Browser:
    """One headless Chromium with one page, driven over ``--remote-debugging-pipe``.

    Use as a context manager.  ``requests`` lists every request the page made since it
    was opened (``Network.requestWillBeSent``), data: and blob: URLs included.
    """

    width: int = 1400
    height: int = 800
    timeout: float = 30.0  # [s] for any one protocol call
    requests: list[Request] = field(default_factory=list)
    console: list[str] = field(default_factory=list)

    def __enter__(self) -> Self:
        exe = find_chromium()
        if exe is None:
            raise VizError("no chromium on PATH (install Debian's 'chromium')")
        self._profile = tempfile.mkdtemp(prefix="twolink-chromium-")
        bash = shutil.which("bash")
        if bash is None:
            raise VizError("bash is needed to hand chromium its DevTools pipe")
        read_end, self._to_child = os.pipe()
        self._from_child, write_end = os.pipe()
        # The protocol reads fd 3 and writes fd 4 of the browser.  bash moves the pipe
        # ends there (from fds >= 10, so that no move clobbers the other); no Python
        # code runs between fork and exec, which keeps this safe with threads.
        low = (read_end, write_end)
        read_end, write_end = (fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10) for fd in low)
        for fd in low:
            os.close(fd)
        script = f'exec "$@" 3<&{read_end} 4>&{write_end} {read_end}<&- {write_end}>&-'
        args = [exe, *FLAGS, f"--user-data-dir={self._profile}", f"--window-size={self.width},{self.height}",
                "--remote-debugging-pipe", "about:blank"]
        self._proc = subprocess.Popen([bash, "-c", script, "chromium", *args], stdin=subprocess.DEVNULL,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      pass_fds=(read_end, write_end))
        os.close(read_end)
        os.close(write_end)
        self._buffer = b""
        self._next_id = 0
        self._events: list[dict] = []
        try:
            targets = self.call("Target.getTargets")["targetInfos"]
            page = next(t for t in targets if t["type"] == "page")
            self._session = self.call("Target.attachToTarget", targetId=page["targetId"], flatten=True)["sessionId"]
            for domain in ("Page", "Network", "Runtime"):
                self.call(f"{domain}.enable", session=True)
            self.call("Emulation.setDeviceMetricsOverride", session=True, width=self.width, height=self.height,
                      deviceScaleFactor=1, mobile=False)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            if self._proc.poll() is None:
                try:
                    self._send({"id": -1, "method": "Browser.close"})
                    self._proc.wait(timeout=5)
                except (OSError, subprocess.TimeoutExpired):
                    self._proc.kill()
                    self._proc.wait()
        finally:
            for fd in (self._to_child, self._from_child):
                try:
                    os.close(fd)
                except OSError:
                    pass
            shutil.rmtree(self._profile, ignore_errors=True)

    # ------------------------------------------------------------------ protocol
    def _send(self, message: dict) -> None:
        os.write(self._to_child, json.dumps(message).encode() + b"\0")

    def _read(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or self._proc.poll() is not None:
                raise VizError("chromium did not answer over the DevTools pipe in time")
            ready, _, _ = select.select([self._from_child], [], [], min(left, 0.5))
            if ready:
                chunk = os.read(self._from_child, 1 << 20)
                if not chunk:
                    raise VizError("chromium closed the DevTools pipe")
                self._buffer += chunk
        raw, _, self._buffer = self._buffer.partition(b"\0")
        message = json.loads(raw)
        if message.get("method") == "Network.requestWillBeSent":
            r = message["params"]["request"]
            self.requests.append(Request(r["url"], r["method"], message["params"].get("type", "")))
        elif message.get("method") == "Runtime.consoleAPICalled":
            args = message["params"]["args"]
            self.console.append(" ".join(str(a.get("value", a.get("description", ""))) for a in args))
        elif message.get("method") == "Runtime.exceptionThrown":
            self.console.append("exception: " + json.dumps(message["params"]["exceptionDetails"])[:2000])
        return message

    def call(self, method: str, *, session: bool = False, **params: Any) -> dict:
        """Send one protocol command and return its result (events are recorded meanwhile)."""
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = self._session
        self._send(message)
        deadline = time.monotonic() + self.timeout
        while True:
            reply = self._read(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise VizError(f"DevTools {method} failed: {reply['error']}")
                return reply.get("result", {})
            if "method" in reply:
                self._events.append(reply)

    def wait_event(self, method: str, timeout: float | None = None) -> dict:
        """Wait for the next event ``method`` (e.g. ``"Page.loadEventFired"``)."""
        for i, event in enumerate(self._events):
            if event["method"] == method:
                return self._events.pop(i)
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        while True:
            message = self._read(deadline)
            if message.get("method") == method:
                return message
            if "method" in message:
                self._events.append(message)

    # ------------------------------------------------------------------ page
    def open(self, url: str) -> None:
        """Navigate to ``url`` and wait for its load event."""
        self._events.clear()
        self.call("Page.navigate", session=True, url=url)
        self.wait_event("Page.loadEventFired")

    def evaluate(self, expression: str) -> Any:
        """Evaluate JavaScript in the page (promises awaited) and return its JSON value."""
        result = self.call("Runtime.evaluate", session=True, expression=expression, awaitPromise=True,
                           returnByValue=True)
        if "exceptionDetails" in result:
            details = result["exceptionDetails"]
            raise VizError(f"page script failed: {details.get('exception', details)}")
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 20.0) -> Any:
        """Poll ``expression`` until it is truthy; return its value."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(0.1)
        raise VizError(f"timed out after {timeout:g} s waiting for {expression!r}")

    def screenshot(self, clip: dict | None = None) -> bytes:
        """PNG bytes of the viewport, or of ``clip`` = {x, y, width, height} [CSS px]."""
        params: dict[str, Any] = {"format": "png"}
        if clip is not None:
            params["clip"] = {**clip, "scale": 1}
        return base64.b64decode(self.call("Page.captureScreenshot", session=True, **params)["data"])


def screenshots(page: Path, times: list[float], out: Path) -> list[Path]:
    """Screenshots of an exported page at each animation time [s]; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    with Browser() as browser:
        browser.open(page.resolve().as_uri())
        browser.wait_for("window.twolink !== undefined")
        for t in times:
            browser.evaluate(f"window.twolink.seek({float(t)!r}); window.twolink.drawn()")
            path = out / f"{page.stem}_t{t:g}.png"
            write_bytes(path, browser.screenshot())
            paths.append(path)
        own = ("data:", "blob:", page.resolve().as_uri())
        external = [r.url for r in browser.requests if not r.url.startswith(own)]
    if external:
        print(f"warning: the page made requests: {external}", file=sys.stderr)
    return paths


def main(argv: list[str] | None = None) -> int:
    """``python -m twolink_pin.viz.browser PAGE [--at T ...]``: print the screenshots' paths; exit status 1 on error."""
    parser = argparse.ArgumentParser(prog="python -m twolink_pin.viz.browser",
                                     description="Screenshots of an exported twolink page in headless Chromium.")
    parser.add_argument("page", type=Path)
    parser.add_argument("--at", type=float, action="append", default=[], metavar="T",
                        help="time [s] on the trajectory's clock (repeatable; default 0 and 1)")
    parser.add_argument("--out", type=Path, default=Path("."))
    args = parser.parse_args(argv)
    try:
        for path in screenshots(args.page, args.at or [0.0, 1.0], args.out):
            print(path)
    except VizError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
