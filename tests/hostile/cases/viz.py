"""Hostile names in the offline page, and hostile options of the live viewer (issue 12
items 16 and 17).

Class 16: joint, link and robot names and page titles made of the characters that end
or confuse a ``<script>`` element (``<!--<script>``, ``</script>``, ``<``, ``&``, ``]]>``)
and of unicode the JavaScript side handles differently (U+2028, astral characters,
bidirectional controls), given as XML entities, character references or raw UTF-8.  The
page must carry them exactly: its data script holds no ``<`` at all (so the HTML parser
has nothing to react to there), decodes as JSON to the same names, and the ``<title>``
reads back the same title.  (A browser run with such names, checking that no script of
theirs runs: tests/test_viz_names.py.)

Class 17: impossible ports, timeouts, speeds and frame rates, and option combinations
where one option would be silently ignored, for ``twolink view`` and the library's
:class:`~twolink_pin.viz.LiveViewer` and :func:`~twolink_pin.viz.play`: each refused
before a server starts.  (A server that outlives its parent and a foreign ``Host``
header need a live process: tests/test_viz_server_hardening.py.)
"""

from __future__ import annotations

import html
import html.parser
import json
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tests.hostile.corpus import Accepted, CliCall, Refused, case
from twolink_pin.errors import StateError, ViewerServerError, VizError

PAGE = "page.html"
DATA_OPEN = '<script id="twolink-data" type="application/json">'


def _hostile_urdf(tmp: Path, names: dict[str, str], *, encode: Callable[[str], str] | None = None,
                  file_name: str = "arm.urdf") -> Path:
    """The shipped two-link URDF with the elements named in ``names`` renamed (its
    joints' and links' ``name=`` and the ``link=`` references to them), each new name
    written by ``encode`` (default: XML entities for ``&<>"'``)."""
    from twolink_pin.reproduce.shipped import shipped_urdf_path

    write = encode or (lambda text: html.escape(text, quote=True))
    text = Path(shipped_urdf_path("twolink.urdf")).read_text(encoding="utf-8")
    for old, new in names.items():
        text = re.sub(rf'\b(name|link)="{re.escape(old)}"', lambda m, n=new: f'{m.group(1)}="{write(n)}"', text)
    path = tmp / file_name
    path.write_text(text, encoding="utf-8")
    return path


def _char_refs(text: str) -> str:
    """Every character as a numeric character reference (``&#x3c;``)."""
    return "".join(f"&#x{ord(c):x};" for c in text)


class _Title(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.inside, self.text = False, ""

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.inside = tag == "title"

    def handle_endtag(self, tag: str) -> None:
        self.inside = False

    def handle_data(self, data: str) -> None:
        if self.inside:
            self.text += data


def _head_title(page: str) -> str:
    head = page.split("<style>", 1)[0]  # the <title> comes before the inlined style and scripts
    parser = _Title()
    parser.feed(head)
    parser.close()
    return parser.text


def _page_carries(joints: tuple[str, ...], title: str | None = None,
                  title_has: tuple[str, ...] = ()) -> Callable[[Any], None]:
    """A check of the page text returned by the action: the data script has no ``<``,
    decodes to the joint names (the angle and velocity plots' labels) and the title."""

    def check(page: Any) -> None:
        assert isinstance(page, str), type(page)
        start = page.index(DATA_OPEN) + len(DATA_OPEN)
        body = page[start:page.index("</script>", start)]  # where the HTML parser ends the element
        assert "<" not in body, f"a '<' reaches the HTML parser inside the data script at {body.index('<')}"
        data = json.loads(body)
        for plot in data["plots"][:2]:
            labels = tuple(s["label"] for s in plot["series"])
            assert labels == joints, f"plot labels {labels!r}, expected {joints!r}"
        if title is not None:
            assert data["title"] == title, f"data title {data['title']!r}, expected {title!r}"
            assert _head_title(page) == title, f"<title> reads {_head_title(page)!r}, expected {title!r}"
        for part in title_has:
            assert part in data["title"], f"title {data['title']!r} lacks {part!r}"

    return check


def _export(urdf: Path, tmp: Path, title: str | None = None) -> Callable[[], str]:
    def action() -> str:
        from twolink_pin import load_arm, simulate
        from twolink_pin.viz import export_html

        arm = load_arm(str(urdf))
        run = simulate(arm, [0.3, 0.2], [0.0, 0.0], 0.2, samples=11)
        export_html(arm, run, tmp / PAGE, fps=20.0, title=title)
        return (tmp / PAGE).read_text(encoding="utf-8")

    return action


SCRIPT_JOINTS = ("<!--<script>", "</script><script>window.pwned = 1</script>")


@case("html/joint-names-comment-and-end-script", 16, Accepted(_page_carries(SCRIPT_JOINTS)), produces=(PAGE,))
def _comment_script(tmp: Path):  # noqa: ANN202
    return _export(_hostile_urdf(tmp, dict(zip(("joint1", "joint2"), SCRIPT_JOINTS))), tmp)


LT_AMP = ("a < b && c > d", "&amp; &lt;!-- ]]> &#60;")


@case("html/joint-names-lt-amp-cdata", 16, Accepted(_page_carries(LT_AMP)), produces=(PAGE,))
def _lt_amp(tmp: Path):  # noqa: ANN202
    return _export(_hostile_urdf(tmp, dict(zip(("joint1", "joint2"), LT_AMP))), tmp)


@case("html/joint-names-as-character-references", 16, Accepted(_page_carries(SCRIPT_JOINTS)), produces=(PAGE,))
def _char_references(tmp: Path):  # noqa: ANN202
    return _export(_hostile_urdf(tmp, dict(zip(("joint1", "joint2"), SCRIPT_JOINTS)), encode=_char_refs), tmp)


UNICODE = ("\u00e9paule \u4e2d \u2028 \u2029 \U0001F916", "\u202e<script>\u202c \u00a0\ufeff\u0301")


@case("html/joint-names-unicode-separators-astral-bidi", 16, Accepted(_page_carries(UNICODE)), produces=(PAGE,))
def _unicode(tmp: Path):  # noqa: ANN202
    return _export(_hostile_urdf(tmp, dict(zip(("joint1", "joint2"), UNICODE))), tmp)


@case("html/link-and-robot-names", 16, Accepted(_page_carries(("joint1", "joint2"))), produces=(PAGE,))
def _link_names(tmp: Path):  # noqa: ANN202
    names = {"link1": "</script><!--", "link2": "<img src=x onerror=alert(1)>", "tip": "&<>\"'",
             "twolink": "<!--<script>robot"}
    return _export(_hostile_urdf(tmp, names), tmp)


TITLE = "</title><script>window.pwned = 1</script><!--<script> & \"quotes\" 'too' \u2028 \U0001F916"


@case("html/title-breaking-head-and-script", 16, Accepted(_page_carries(("joint1", "joint2"), TITLE)),
      produces=(PAGE,))
def _title(tmp: Path):  # noqa: ANN202
    return _export(_hostile_urdf(tmp, {}), tmp, title=TITLE)


@case("html/default-title-from-a-file-name", 16,
      Accepted(_page_carries(SCRIPT_JOINTS, title_has=("<!--<script>&amp;.urdf",))), produces=(PAGE,))
def _file_name(tmp: Path):  # noqa: ANN202
    # The default title is the run's source: a URDF whose file name is markup.
    urdf = _hostile_urdf(tmp, dict(zip(("joint1", "joint2"), SCRIPT_JOINTS)), file_name="<!--<script>&amp;.urdf")
    return _export(urdf, tmp)


@case("html/long-hostile-names", 16, Accepted(_page_carries(("</script>" * 500, "<!--" * 1000))),
      produces=(PAGE,))
def _long_names(tmp: Path):  # noqa: ANN202
    return _export(_hostile_urdf(tmp, {"joint1": "</script>" * 500, "joint2": "<!--" * 1000}), tmp)


# -------------------------------------------------------------- class 17: options
def _saved_run(tmp: Path) -> str:
    from twolink_pin import TwoLinkParameters, load_arm, simulate

    arm = load_arm(TwoLinkParameters.paper("printed"))
    simulate(arm, [0.3, 0.2], [0.0, 0.0], 0.2, samples=11).save(tmp / "run.npz")
    return "run.npz"


VIEW_REFUSALS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    # case name: (options after `twolink view run.npz`, what the one stderr line names)
    "port-99999": (("--port", "99999"), ("--port", "99999", "65535")),
    "port-65536": (("--port", "65536"), ("--port", "65536")),
    "port-0": (("--port", "0"), ("--port", "got 0")),
    "port-negative": (("--port", "-7000"), ("--port", "-7000")),
    "port-huge": (("--port", str(2**64 + 7000)), ("--port", str(2**64 + 7000))),
    "port-not-a-number": (("--port", "70o0"), ("--port", "70o0")),
    "zmq-url-port-99999": (("--zmq-url", "tcp://127.0.0.1:99999"), ("tcp://127.0.0.1:99999", "65535")),
    "zmq-url-port-0": (("--zmq-url", "tcp://127.0.0.1:0"), ("tcp://127.0.0.1:0",)),
    "zmq-url-no-port": (("--zmq-url", "tcp://127.0.0.1"), ("tcp://127.0.0.1", "tcp://HOST:PORT")),
    "zmq-url-wildcard-port": (("--zmq-url", "tcp://127.0.0.1:*"), ("tcp://127.0.0.1:*",)),
    "zmq-url-wildcard-host": (("--zmq-url", "tcp://*:6000"), ("tcp://*:6000", "bind")),
    "zmq-url-host-with-space": (("--zmq-url", "tcp://a b:6000"), ("tcp://a b:6000", "cannot connect")),
    "zmq-url-ipc-name-too-long": (("--zmq-url", "ipc://" + "x" * 300), ("ipc://xxx", "cannot connect")),
    "timeout-nan": (("--timeout", "nan"), ("--timeout", "nan")),
    "timeout-inf": (("--timeout", "inf"), ("--timeout", "inf")),
    "timeout-negative": (("--timeout", "-5"), ("--timeout", "-5")),
    "timeout-zero": (("--timeout", "0"), ("--timeout", "0")),
    "speed-inf": (("--speed", "inf"), ("--speed", "inf")),
    "speed-nan": (("--speed", "nan"), ("--speed", "nan")),
    "fps-nan": (("--fps", "nan"), ("--fps", "nan")),
    "fps-negative": (("--fps", "-60"), ("--fps", "-60")),
    "html-with-port": (("--html", "out.html", "--port", "7000"), ("--port", "--html")),
    "html-with-zmq-url": (("--html", "out.html", "--zmq-url", "tcp://127.0.0.1:6000"), ("--zmq-url", "--html")),
    "html-with-loop-speed-exit": (("--html", "out.html", "--loop", "--speed", "2", "--exit"),
                                  ("--loop", "--speed", "--exit", "--html")),
    "html-with-no-wait-timeout": (("--html", "out.html", "--no-wait", "--timeout", "5"),
                                  ("--no-wait", "--timeout", "--html")),
    "zmq-url-with-port": (("--zmq-url", "tcp://127.0.0.1:6000", "--port", "7001"), ("--port", "--zmq-url")),
    "no-wait-with-timeout": (("--no-wait", "--timeout", "30"), ("--timeout", "--no-wait")),
    "loop-with-exit": (("--loop", "--exit"), ("--loop", "--exit")),
}


def _view_case(options: tuple[str, ...], names: tuple[str, ...]) -> Callable[[Path], CliCall]:
    def make(tmp: Path) -> CliCall:
        return CliCall(("view", _saved_run(tmp), *options), names)

    return make


for _name, (_options, _names) in VIEW_REFUSALS.items():
    case(f"view/{_name}", 17, produces=("run.npz",), time_ceiling=120.0)(_view_case(_options, _names))


def _viewer(**kwargs: Any) -> Callable[[], Any]:
    def action() -> Any:
        from twolink_pin.viz import LiveViewer

        with LiveViewer(**kwargs) as viewer:  # refused before a server starts, or closed
            return viewer

    return action


@case("viewer/port-99999", 17, Refused(VizError, ("port", "99999", "65535")))
def _viewer_port(tmp: Path):  # noqa: ANN202
    return _viewer(port=99999)


@case("viewer/zmq-port-zero", 17, Refused(VizError, ("zmq_port", "got 0")))
def _viewer_zmq_port(tmp: Path):  # noqa: ANN202
    return _viewer(zmq_port=0)


@case("viewer/port-bool", 17, Refused(VizError, ("port", "True")))
def _viewer_port_bool(tmp: Path):  # noqa: ANN202
    return _viewer(port=True)


@case("viewer/port-float", 17, Refused(VizError, ("port", "7000.5")))
def _viewer_port_float(tmp: Path):  # noqa: ANN202
    return _viewer(port=7000.5)


@case("viewer/zmq-url-port-70000", 17, Refused(ViewerServerError, ("tcp://127.0.0.1:70000", "65535")))
def _viewer_zmq_url(tmp: Path):  # noqa: ANN202
    return _viewer(zmq_url="tcp://127.0.0.1:70000")


@case("viewer/request-timeout-nan", 17, Refused(StateError, ("timeout", "nan")))
def _viewer_timeout_nan(tmp: Path):  # noqa: ANN202
    return _viewer(timeout=math.nan)


@case("viewer/request-timeout-inf", 17, Refused(StateError, ("timeout", "inf")))
def _viewer_timeout_inf(tmp: Path):  # noqa: ANN202
    return _viewer(timeout=math.inf)


def _play(**kwargs: Any) -> Callable[[], Any]:
    def action() -> Any:
        from twolink_pin import TwoLinkParameters, load_arm, simulate
        from twolink_pin.viz import play

        arm = load_arm(TwoLinkParameters.paper("printed"))
        run = simulate(arm, [0.3, 0.2], [0.0, 0.0], 0.2, samples=11)
        return play(arm, run, log=lambda line: None, **kwargs)  # refused before a server starts

    return action


@case("play/browser-timeout-nan", 17, Refused(StateError, ("timeout", "nan")))
def _play_timeout_nan(tmp: Path):  # noqa: ANN202
    return _play(timeout=math.nan)


@case("play/browser-timeout-negative", 17, Refused(StateError, ("timeout", "-1")))
def _play_timeout_negative(tmp: Path):  # noqa: ANN202
    return _play(timeout=-1.0)


@case("play/port-99999", 17, Refused(VizError, ("port", "99999")))
def _play_port(tmp: Path):  # noqa: ANN202
    return _play(port=99999)
