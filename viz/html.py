"""One self-contained HTML page of a recorded motion: the meshcat view with its own
play/pause/scrub controls, and the paper's plots (angles, velocities, energies) beside
it with a cursor that follows the animation's time.

Everything is inlined (meshcat's viewer script, the scene as base64 msgpack commands,
the plot data as JSON, this package's ``page.js`` and ``page.css``), so the file opens
offline and makes no network request.  Per frame it stores only the joint rotations
(and the coil colours), as float32.
"""

from __future__ import annotations

import base64
import html
import json
import os
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import meshcat
import numpy as np

from twolink_pin._atomic import write_bytes
from twolink_pin.errors import VizError
from twolink_pin.model.arm import Arm
from twolink_pin.simulation.trajectory import Trajectory

from .animation import DEFAULT_FPS, Frames, animation_command, make_frames, pack
from .scene import TRAIL_PATH, ArmScene, Command, set_object, trail_object

#: The plots' line colours: matplotlib's, without its red, which is the time cursor's alone.
CURSOR_COLOUR = "#d00"
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")
#: The energy lines, each its own colour whatever terms a run has (the total dark, as in
#: the report's figures).
ENERGY_COLOURS = {"T kinetic": "#1f77b4", "V gravity": "#2ca02c", "U spring": "#9467bd", "E total": "#222222"}
MAX_PLOT_POINTS = 2000  # per series; longer runs are decimated (every k-th sample, the last kept)
TRAIL_SECONDS = 1.5  # [s] of tip path shown behind the tip


def _meshcat_script() -> str:
    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise VizError(f"meshcat's viewer script {path} is missing: {err}") from err
    return text.replace("</script", "<\\/script")


def _asset(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


def _decimate(n: int) -> np.ndarray:
    if n <= MAX_PLOT_POINTS:
        return np.arange(n)
    idx = np.arange(0, n, int(np.ceil(n / MAX_PLOT_POINTS)))
    return idx if idx[-1] == n - 1 else np.append(idx, n - 1)


def _round(x: np.ndarray) -> list[float]:
    return [float(f"{v:.5g}") for v in np.asarray(x, dtype=float)]


def plot_data(trajectory: Trajectory) -> dict:
    """The plots of the page: joint angles [rad], velocities [rad/s], energies [J] and, for
    a run driven by a torque (a controller, an optimal motion), the motor torques [N m]
    against time, at most :data:`MAX_PLOT_POINTS` points per series."""
    idx = _decimate(len(trajectory.t))
    names = trajectory.metadata.joint_names or tuple(f"q{i + 1}" for i in range(trajectory.nv))

    def series(values: np.ndarray, labels: Sequence[str]) -> list[dict]:
        return [{"label": lab, "colour": PALETTE[i % len(PALETTE)], "values": _round(values[idx, i])}
                for i, lab in enumerate(labels)]

    e = trajectory.energy
    energies = [("T kinetic", e.kinetic), ("V gravity", e.gravity)]
    if np.any(np.asarray(trajectory.metadata.stiffness) > 0) or np.any(np.asarray(e.spring) != 0):
        energies.append(("U spring", e.spring))
    energies.append(("E total", e.total))
    energy_series = [{"label": lab, "colour": ENERGY_COLOURS[lab], "values": _round(np.asarray(v)[idx])}
                     for lab, v in energies]
    plots = [
        {"title": "Joint angles q", "unit": "rad", "series": series(trajectory.q, names)},
        {"title": "Joint velocities q'", "unit": "rad/s", "series": series(trajectory.v, names)},
        {"title": "Energies", "unit": "J", "series": energy_series},
    ]
    if trajectory.metadata.has_torque:  # a controlled or optimal run: the motor torques alongside
        plots.append({"title": "Motor torques tau", "unit": "N m", "series": series(trajectory.tau, names)})
    return {"plot_t": _round(trajectory.t[idx]), "plots": plots}


def scene_commands(scene: ArmScene, frames: Frames, *, play: bool = True) -> list[Command]:
    """Everything the page's viewer is told: the arm, the view, the tip trail, the animation."""
    return [*scene.commands, *scene.view_commands(), set_object(TRAIL_PATH, trail_object(frames.tip)),
            animation_command(scene, frames, play=play)]


def page_html(arm: Arm, trajectory: Trajectory, *, fps: float = DEFAULT_FPS, title: str | None = None) -> str:
    """The text of the page (see :func:`export_html`)."""
    scene = ArmScene(arm)
    frames = make_frames(scene, trajectory, fps)
    meta = trajectory.metadata
    title = title or f"twolink-pin: {meta.source or arm.source}"
    data = {
        "title": title,
        "t0": float(trajectory.t[0]),
        "duration": float(trajectory.t[-1] - trajectory.t[0]),
        "fps": float(fps),
        "commands": [base64.b64encode(pack(c)).decode("ascii") for c in scene_commands(scene, frames)],
        "trail": {"path": TRAIL_PATH, "fps": float(fps), "seconds": TRAIL_SECONDS},
        **plot_data(trajectory),
    }
    drift = trajectory.energy_drift() if len(trajectory.t) > 1 else 0.0
    details = (f"{len(trajectory.t)} samples over {float(trajectory.t[-1] - trajectory.t[0]):.4g} s, "
               f"{meta.method} rtol {meta.rtol:g}; relative energy drift {drift:.2e}; "
               f"animation {len(frames.times)} frames at {fps:g} fps. "
               "Play and scrub with the bar below (or meshcat's Animations panel), or click a plot.")
    body = ("<div id=\"layout\">\n<div id=\"scene-pane\"><div id=\"scene-view\"></div>"
            "<div id=\"time-readout\">t = 0.00 s</div></div>\n"
            f"<div id=\"side\"><h1>{html.escape(title)}</h1><p class=\"meta\">{html.escape(details)}</p>"
            "<div id=\"controls\"><button id=\"play-button\" type=\"button\">play</button>"
            "<input id=\"time-slider\" type=\"range\" min=\"0\" max=\"1\" step=\"0.001\" value=\"0\" "
            "aria-label=\"animation time\"></div>"
            "<div id=\"plots\"></div></div>\n</div>\n")
    return document(title, body, data, ("scene.js", "plots.js", "page.js"))


def document(title: str, body: str, data: dict, scripts: Sequence[str], styles: Sequence[str] = ("page.css",)) -> str:
    """A self-contained page: ``styles`` and ``scripts`` (files of this package) inlined,
    after meshcat's viewer script and ``data`` as the JSON of ``<script id="twolink-data">``."""
    # Inside <script> the HTML parser reacts to "<!--", "<script" and "</script": no "<",
    # ">" or "&" may reach it. JSON allows them only inside strings, where \u escapes
    # stand for them exactly (JSON.parse restores the text).
    payload = (json.dumps(data, separators=(",", ":"))
               .replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026"))
    css = "".join(_asset(name) for name in styles)
    js = "".join(f"<script>\n{_asset(name)}</script>\n" for name in scripts)
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{html.escape(title)}</title>\n<style>\n{css}</style>\n</head>\n<body>\n{body}"
        f"<script>\n{_meshcat_script()}\n</script>\n"
        f"<script id=\"twolink-data\" type=\"application/json\">{payload}</script>\n"
        f"{js}</body>\n</html>\n"
    )


def write_page(text: str, path: str | os.PathLike) -> int:
    """Write the page ``text`` atomically (temporary file, then rename); return its size [bytes].

    Raises:
        VizError: the folder does not exist.
        OutputPathError: the file cannot be written (full disk, read-only folder).
    """
    raw = text.encode("utf-8")
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise VizError(f"cannot write {target}: the folder {folder} does not exist")
    write_bytes(target, raw)  # an OSError (full disk, read-only) is an OutputPathError naming the path
    return len(raw)


def export_html(arm: Arm, trajectory: Trajectory, path: str | os.PathLike, *, fps: float = DEFAULT_FPS,
                title: str | None = None) -> int:
    """Write the motion as one self-contained, offline HTML page; return its size [bytes].

    The page shows the arm (its URDF visuals, meshes included; a coil on each spring
    coloured by its torque; the tip's recent path; the time) replayed by meshcat's
    animation controls, and beside it the joint angles, velocities and energies (and the
    motor torques of a driven run) against time with a cursor at the animation's time.
    ``page.html#t=2.5`` opens paused at t = 2.5 s; a click on a plot seeks there.

    Args:
        arm: The arm the trajectory was recorded on (its joints must match).
        trajectory: The motion; samples are resampled at ``fps`` by cubic Hermite
            interpolation of (q, v).
        path: Output file; written atomically (temporary file, then rename).
        fps: Animation frame rate [frames/s].
        title: Page title (default: from the trajectory's source).

    Raises:
        TrajectoryMismatchError: the trajectory's joints are not the arm's.
        VizError: bad fps, a geometry that cannot be drawn, or a missing folder.
        OutputPathError: the file cannot be written (full disk, read-only folder).
    """
    return write_page(page_html(arm, trajectory, fps=fps, title=title), path)
