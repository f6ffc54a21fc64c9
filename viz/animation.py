r"""Keyframes of a recorded motion, and the meshcat animation that replays them.

The trajectory's samples are resampled at ``fps`` frames per second by cubic Hermite
interpolation of ``q`` with its derivative ``v`` (exact for cubic motion, error
``O(h^4)`` in the sample spacing ``h``):

.. math::

    q(t) = h_{00}(s) q_k + h_{10}(s) \Delta t\, v_k + h_{01}(s) q_{k+1} + h_{11}(s) \Delta t\, v_{k+1},
    \quad s = (t - t_k) / \Delta t

Each frame keeps only what moves: the joint nodes' local rotations (and translations,
for prismatic joints), the tip position, and the coil colours.  Between frames the
browser interpolates (slerp of a rotation about a fixed axis is linear in the angle).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import umsgpack

from twolink_pin.checks import FloatArray
from twolink_pin.errors import VizError, VizWarning
from twolink_pin.simulation.trajectory import Trajectory

from .scene import ArmScene, Command, coil_colour

DEFAULT_FPS = 60.0  # [frames/s]: the browser's own refresh rate, so no frame is invented
MAX_FPS = 1000.0
MAX_STEP = 1.5  # [rad] largest joint step between frames without a warning (slerp goes wrong beyond pi)
FLOAT32_EXT = 0x17  # meshcat's msgpack extension code for a Float32Array


def frame_times(t_start: float, t_end: float, fps: float) -> FloatArray:
    """Frame times [s] from ``t_start`` every ``1/fps`` s, ``t_end`` always last: ``(M,)``."""
    if not (np.isfinite(fps) and 0.0 < fps <= MAX_FPS):
        raise VizError(f"fps must be in (0, {MAX_FPS:g}] frames/s, got {fps!r}")
    n = int(np.floor((t_end - t_start) * fps + 1e-9))
    times = t_start + np.arange(n + 1) / fps
    if t_end - times[-1] > 1e-9 / fps:
        times = np.append(times, t_end)
    return times


def hermite(t: FloatArray, q: FloatArray, v: FloatArray, times: FloatArray) -> FloatArray:
    """Cubic Hermite interpolation of samples ``(t (N,), q (N, n), v (N, n))`` at ``times (M,)``: ``(M, n)``."""
    t = np.asarray(t, dtype=float)
    times = np.clip(np.asarray(times, dtype=float), t[0], t[-1])
    if t.shape[0] == 1:
        return np.repeat(q[:1], len(times), axis=0)
    k = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 2)
    dt = (t[k + 1] - t[k])[:, None]
    s = ((times - t[k])[:, None]) / dt
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * q[k] + h10 * dt * v[k] + h01 * q[k + 1] + h11 * dt * v[k + 1]


def quaternion_xyzw(rotation: FloatArray) -> FloatArray:
    """Unit quaternions (x, y, z, w) of rotation matrices ``(..., 3, 3)``, sign chosen
    continuous along the first axis (so that interpolation never takes the long way)."""
    r = np.asarray(rotation, dtype=float)
    flat = r.reshape(-1, 3, 3)
    out = np.empty((flat.shape[0], 4))
    for i, m in enumerate(flat):
        tr = np.trace(m)
        if tr > 0:
            s = 2.0 * np.sqrt(tr + 1.0)
            out[i] = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
        else:
            a = int(np.argmax(np.diag(m)))
            b, c = (a + 1) % 3, (a + 2) % 3
            s = 2.0 * np.sqrt(1.0 + m[a, a] - m[b, b] - m[c, c])
            qv = np.empty(4)
            qv[a] = 0.25 * s
            qv[b] = (m[b, a] + m[a, b]) / s
            qv[c] = (m[c, a] + m[a, c]) / s
            qv[3] = (m[c, b] - m[b, c]) / s
            out[i] = qv
    shaped: FloatArray = out.reshape((*r.shape[:-2], 4))
    if shaped.ndim >= 2:
        for i in range(1, shaped.shape[0]):
            flip = np.sum(shaped[i] * shaped[i - 1], axis=-1) < 0
            shaped[i][flip] *= -1.0
    return shaped


@dataclass(frozen=True)
class Frames:
    """A motion resampled for display.

    Attributes:
        times: Frame times [s], ``(M,)``, starting at the trajectory's first time.
        q: Joint coordinates at those times [rad], ``(M, nv)``.
        local: ``liMi`` of each moving joint, ``(M, njoints-1, 4, 4)``.
        tip: World tip positions [m], ``(M, 3)``.
        spring_torque: ``-k (q - q0)`` [N m], ``(M, nv)``.
        torque_scale: |torque| drawn at full colour [N m] (the largest of the run).
    """

    times: FloatArray
    q: FloatArray
    local: FloatArray
    tip: FloatArray
    spring_torque: FloatArray
    torque_scale: float


def check_trajectory(scene: ArmScene, trajectory: Trajectory) -> None:
    """Refuse a trajectory that is not of this arm, or has non-finite or unordered samples."""
    if trajectory.q.ndim != 2:
        raise VizError(f"trajectory q must be (N, nv), got shape {trajectory.q.shape}")
    scene.check_trajectory(trajectory.metadata.joint_names, trajectory.q.shape[1])
    if len(trajectory.t) == 0:
        raise VizError("the trajectory has no samples")
    if not all(np.all(np.isfinite(x)) for x in (trajectory.q, trajectory.v, trajectory.t)):
        raise VizError("the trajectory has non-finite samples (t, q or v); cannot draw it")
    if np.any(np.diff(trajectory.t) <= 0):
        raise VizError("the trajectory's times must be strictly increasing")


def make_frames(scene: ArmScene, trajectory: Trajectory, fps: float = DEFAULT_FPS,
                times: FloatArray | None = None) -> Frames:
    """Resample ``trajectory`` at ``fps`` [frames/s] (or at explicit ``times`` [s]) and
    compute what each frame shows."""
    check_trajectory(scene, trajectory)
    t = trajectory.t
    if times is None:
        times = frame_times(float(t[0]), float(t[-1]), fps)
    q = hermite(t, trajectory.q, trajectory.v, times)
    if len(q) > 1:
        step = np.max(np.abs(np.diff(q, axis=0)), axis=0)
        worst = int(np.argmax(step))
        if step[worst] > MAX_STEP:
            warnings.warn(
                f"joint {scene.arm.joint_names[worst]} turns up to {step[worst]:.3g} rad between frames at "
                f"{fps:g} fps; the browser interpolates the shorter way round beyond pi rad, so raise fps "
                f"(to about {fps * step[worst] / MAX_STEP:.0f})", VizWarning, stacklevel=2)
    torque = scene.spring_torques(q)
    return Frames(
        times=np.asarray(times, dtype=float),
        q=q,
        local=scene.local_transforms(q),
        tip=scene.tip_positions(q),
        spring_torque=torque,
        torque_scale=scene.torque_scale(trajectory.q),
    )


def _f32(x: FloatArray) -> umsgpack.Ext:
    return umsgpack.Ext(FLOAT32_EXT, np.ascontiguousarray(x, dtype="<f4").tobytes())


def animation_clips(scene: ArmScene, frames: Frames) -> list[dict]:
    """The clips of a meshcat ``set_animation``: per joint node its quaternion track (and
    position track when the joint translates), per coil its colour track.  Times are in
    seconds from the first frame (clip ``fps`` 1), values float32."""
    times = _f32(frames.times - frames.times[0])
    clips = []
    for j, path in enumerate(scene.joint_paths):
        local = frames.local[:, j]
        tracks = [{"name": ".quaternion", "type": "quaternion", "times": times,
                   "values": _f32(quaternion_xyzw(local[:, :3, :3]).ravel())}]
        translation = local[:, :3, 3]
        if np.ptp(translation, axis=0).max() > 1e-12:
            tracks.append({"name": ".position", "type": "vector3", "times": times, "values": _f32(translation.ravel())})
        clips.append({"path": path, "clip": {"fps": 1, "name": "default", "tracks": tracks}})
    for i, path in scene.coil_paths.items():
        rgb = coil_colour(frames.spring_torque[:, i], frames.torque_scale)
        clips.append({"path": path, "clip": {"fps": 1, "name": "default", "tracks": [
            {"name": ".material.color", "type": "color", "times": times, "values": _f32(rgb.ravel())}]}})
    return clips


def animation_command(scene: ArmScene, frames: Frames, *, play: bool = True, repetitions: int = 1) -> Command:
    """The meshcat ``set_animation`` command of ``frames``; the browser's Animations panel
    then plays, pauses and scrubs it."""
    data = {"type": "set_animation", "path": "", "animations": animation_clips(scene, frames),
            "options": {"play": bool(play), "repetitions": int(repetitions)}}
    return Command("set_animation", "", data)


def pack(command: Command) -> bytes:
    """msgpack bytes of a command, as meshcat's browser side decodes them."""
    return umsgpack.packb(command.data)
