"""The spring explorer: one self-contained offline page in which the springs, dampers
and start of a planar two-link arm are sliders, and the motion is recomputed in the
page on every change.

The page is given the arm's constants of the general planar two-link form
(:attr:`~twolink_pin.model.arm.Arm.planar`, :mod:`twolink_pin.model.planar`;
``explorer_dynamics.js`` holds the equations, an adaptive
Dormand-Prince 5(4) integrator with dense output, the energies and the ledger, the
static equilibria and the natural frequencies), meshcat's scene of the arm (moved by
``liMi = placement R(axis, q)`` of its two joints) and the sliders' ranges.  Like the
pages of :mod:`.html`, it inlines everything and fetches nothing.
"""

from __future__ import annotations

import base64
import math
import os
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from twolink_pin.checks import joint_vector
from twolink_pin.errors import VizError
from twolink_pin.model.arm import Arm
from twolink_pin.model.parameters import Spring
from twolink_pin.model.planar import FIELDS

from .animation import pack
from .html import PALETTE, document, write_page
from .scene import NEGATIVE_COIL, NEUTRAL_COIL, POSITIVE_COIL, ArmScene

RTOL = 1e-9  # the page's integrator: relative tolerance
ATOL = 1e-12  # and absolute tolerance [rad, rad/s]
#: Angles [rad] that differ by more than this between the page's tolerance and one 100x
#: tighter mark the setting as sensitive (chaotic or close to it) in the page.
CHAOS_THRESHOLD = 1e-3
MAX_DURATION = 600.0  # [s]: 60 001 samples at the page's 10 ms, a few MB of arrays
MAX_SAMPLES = 1_000_000  # of window.twolinkExplorer.simulate
PLOT_POINTS = 600  # per series at most: every plot is redrawn on each change


def explorer_constants(arm: Arm) -> dict[str, float]:
    """The constants of the planar two-link form of ``arm`` (``arm.planar``, in the
    kernels' order :data:`twolink_pin.model.planar.FIELDS`), with its springs and damping.

    Raises:
        VizError: the arm is not on the compiled two-link path (``arm.fast_path`` says why).
    """
    if arm.planar is None:
        raise VizError(f"the spring explorer needs a planar two-link arm on the compiled path; {arm.source} is not "
                       f"({arm.fast_path})")
    return {name: float(getattr(arm.planar, name)) for name in FIELDS}


def joint_nodes(scene: ArmScene) -> list[dict]:
    """Each moving joint's scene node, its placement in its parent (4x4, rows) and unit
    axis, and its index in ``q``: the page sets the node to ``placement R(axis, q)``."""
    model, arm = scene.arm.model, scene.arm
    out = []
    for j in range(1, model.njoints):
        name = model.names[j]
        i = arm.joint_names.index(name)
        axis = np.asarray(arm.joint_axes[i], dtype=float)
        out.append({"path": scene.joint_paths[j - 1], "index": i,
                    "placement": np.asarray(model.jointPlacements[j].homogeneous).tolist(),
                    "axis": (axis / np.linalg.norm(axis)).tolist()})
    return out


def slider_ranges(c: dict[str, float], t_final: float) -> dict[str, list[float]]:
    """The sliders' ranges (the number fields take any value): stiffness up to 4x the
    gravity torque scale ``|g1| + |g2|`` [N m/rad], damping up to twice the critical
    damping of that stiffness on the arm's largest inertia, and at least twice the arm's
    own values; angles in [-pi, pi], velocities in [-10, 10] rad/s."""
    load = abs(c["g1"]) + abs(c["g2"])
    k_max = max(4.0 * load, 2.0 * c["k1"], 2.0 * c["k2"], 1.0)
    inertia = c["m11_0"] + 2.0 * abs(c["a"])
    d_max = max(4.0 * math.sqrt(k_max * inertia), 2.0 * c["d1"], 2.0 * c["d2"])
    return {"k": [0.0, float(f"{k_max:.3g}")], "d": [0.0, float(f"{d_max:.3g}")], "angle": [-math.pi, math.pi],
            "v": [-10.0, 10.0], "t": [0.5, max(30.0, t_final)]}


def explorer_data(arm: Arm, q: ArrayLike, v: ArrayLike, t_final: float) -> dict:
    """Everything the page is given (JSON-ready)."""
    c = explorer_constants(arm)
    q0 = joint_vector(q, "q", arm.joint_names)
    v0 = joint_vector(v, "v", arm.joint_names)
    if not (math.isfinite(t_final) and 0 < t_final <= MAX_DURATION):
        raise VizError(f"the explorer's duration must be in (0, {MAX_DURATION:g}] s, got {t_final!r}")
    # A coil on both joints (hidden in the page while a stiffness is 0).
    drawn = arm.replace(springs=[Spring(1.0, float(r)) for r in arm.rest_angles])
    scene = ArmScene(drawn)
    return {
        "constants": c,
        "start": {"k": [c["k1"], c["k2"]], "q0": [c["r1"], c["r2"]], "d": [c["d1"], c["d2"]],
                  "q": q0.tolist(), "v": v0.tolist(), "t_final": float(t_final)},
        "ranges": slider_ranges(c, t_final),
        "joint_names": list(arm.joint_names),
        "joints": joint_nodes(scene),
        "coils": {str(i): path for i, path in scene.coil_paths.items()},
        "colours": {"neutral": NEUTRAL_COIL.tolist(), "positive": POSITIVE_COIL.tolist(),
                    "negative": NEGATIVE_COIL.tolist()},
        "commands": [base64.b64encode(pack(cmd)).decode("ascii") for cmd in [*scene.commands, *scene.view_commands()]],
        "palette": list(PALETTE), "max_plot_points": PLOT_POINTS, "rtol": RTOL, "atol": ATOL,
        "chaos_threshold": CHAOS_THRESHOLD, "max_duration": MAX_DURATION, "max_samples": MAX_SAMPLES,
    }


CHAOS_NOTE = (
    "A chaotic setting (an undamped arm swinging over its top, say) is still computed, to the tolerance shown; "
    "but nearby starts part exponentially, so the details of its motion after a few seconds depend on that "
    "tolerance (and on rounding): the tolerance check below says how much. Its energy ledger, equilibria and "
    "frequencies do not depend on it."
)


def explorer_html(arm: Arm, *, q: ArrayLike, v: ArrayLike | None = None, t_final: float = 10.0,
                  title: str | None = None) -> str:
    """The text of the explorer page (see :func:`export_explorer`)."""
    import html

    data = explorer_data(arm, q, np.zeros(arm.nv) if v is None else v, t_final)
    title = title or f"twolink-pin spring explorer: {arm.source}"
    e = html.escape
    body = (
        "<div id=\"layout\">\n<div id=\"scene-pane\"><div id=\"scene-view\"></div>"
        "<div id=\"time-readout\">t = 0.00 s</div></div>\n"
        f"<div id=\"side\"><h1>{e(title)}</h1>"
        "<p class=\"meta\">Move a slider or type a number: the motion is recomputed in this page (the arm's "
        "planar two-link equations, adaptive Dormand-Prince 5(4)); the link in the address bar keeps the "
        "setting.</p>"
        "<div id=\"controls\"><button id=\"play-button\" type=\"button\">pause</button>"
        "<input id=\"time-slider\" type=\"range\" min=\"0\" max=\"1\" step=\"0.001\" value=\"0\" "
        "aria-label=\"animation time\"><button id=\"reset-button\" type=\"button\">reset</button></div>"
        "<div id=\"settings\"></div>"
        "<p id=\"status\" class=\"meta\"></p>"
        "<h2>Static equilibria of these springs</h2><ul id=\"equilibria\"></ul>"
        f"<p class=\"meta\">{e(CHAOS_NOTE)}</p><p id=\"tolerance\" class=\"meta\"></p>"
        "<div id=\"plots\"></div></div>\n</div>\n"
    )
    return document(title, body, data, ("scene.js", "plots.js", "explorer_dynamics.js", "explorer.js"),
                    styles=("page.css", "explorer.css"))


def export_explorer(arm: Arm, path: str | os.PathLike, *, q: ArrayLike, v: ArrayLike | None = None,
                    t_final: float = 10.0, title: str | None = None) -> int:
    """Write the spring explorer of ``arm`` as one self-contained, offline page; return its size [bytes].

    The page starts at the arm's own springs and damping, the initial angles ``q`` [rad]
    and velocities ``v`` [rad/s] (default zero) and the duration ``t_final`` [s]; its
    sliders and number fields change them, a reset returns to them, and the URL fragment
    holds the current setting.  ``window.twolinkExplorer.simulate({k, q0, d, q, v,
    t_final, samples})`` returns ``{t, q, v}`` from the page's own integrator.

    Raises:
        VizError: the arm is not a planar two-link arm on the compiled path, a bad
            duration, or the file cannot be written.
        StateError: ``q`` or ``v`` is not one finite value per joint.
    """
    return write_page(explorer_html(arm, q=q, v=v, t_final=t_final, title=title), path)


__all__: Sequence[str] = ("explorer_constants", "explorer_html", "export_explorer")
