"""The recorded animation of the HTML page against the closed-form kinematics, and the
viewer's input checks.  The page's embedded commands are decoded here and composed
independently of the code that wrote them."""

from __future__ import annotations

import base64
import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import umsgpack

from twolink_pin import Spring, TwoLinkParameters, load_arm
from twolink_pin.reference import closed_form
from twolink_pin.simulation.motion import simulate
from twolink_pin.viz import TrajectoryMismatchError, VizError, VizWarning, export_html
from twolink_pin.viz.animation import frame_times, make_frames
from twolink_pin.viz.html import page_html
from twolink_pin.viz.scene import ArmScene

PAPER = TwoLinkParameters.paper("printed")


@pytest.fixture(scope="module")
def paper_arm():
    return load_arm(PAPER)


@pytest.fixture(scope="module")
def short_run(paper_arm):
    return simulate(paper_arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 1.0, samples=101)


def _page_commands(path: Path) -> list[dict]:
    text = path.read_text(encoding="utf-8")
    payload = re.search(r'<script id="twolink-data" type="application/json">(.*?)</script>', text, re.DOTALL).group(1)
    data = json.loads(payload.replace("<\\/", "</"))
    return [umsgpack.unpackb(base64.b64decode(c)) for c in data["commands"]], data


def _f32(ext) -> np.ndarray:
    assert ext.type == 0x17
    return np.frombuffer(ext.data, dtype="<f4").astype(float)


def _rotation(q_xyzw: np.ndarray) -> np.ndarray:
    x, y, z, w = q_xyzw / np.linalg.norm(q_xyzw)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _static(commands: list[dict]) -> dict[str, np.ndarray]:
    return {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in commands if c["type"] == "set_transform"}


def test_page_link_transforms_equal_closed_form_kinematics(paper_arm, short_run, tmp_path):
    """Frames at the sample times: joint 2 and the tip placed as closed_form.joint_positions."""
    page = tmp_path / "run.html"
    export_html(paper_arm, short_run, page, fps=100.0)
    commands, _ = _page_commands(page)
    static = _static(commands)
    anim = next(c for c in commands if c["type"] == "set_animation")
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    j1, j2 = "/meshcat/arm/joint1", "/meshcat/arm/joint1/joint2"
    times = _f32(clips[j1]["tracks"][0]["times"])
    np.testing.assert_allclose(times, short_run.t, atol=1e-6)

    def node(path: str, k: int) -> np.ndarray:
        m = static[path].copy()
        track = next(t for t in clips[path]["tracks"] if t["name"] == ".quaternion")
        m[:3, :3] = _rotation(_f32(track["values"]).reshape(-1, 4)[k])
        return m

    tip_visual = static["/meshcat/arm/joint1/joint2/visuals/tip_0"]
    bar1 = static["/meshcat/arm/joint1/visuals/link1_0"]
    expected = closed_form.joint_positions(PAPER, short_run.q)  # (N, 3, 2): (x, z) of joint1, joint2, tip
    for k in range(len(short_run.t)):
        w1 = node(j1, k)
        w2 = w1 @ node(j2, k)
        tip = (w2 @ tip_visual)[:3, 3]
        np.testing.assert_allclose(w2[[0, 2], 3], expected[k, 1], atol=2e-6)
        np.testing.assert_allclose(tip[[0, 2]], expected[k, 2], atol=2e-6)
        assert abs(w2[1, 3]) < 1e-6 and abs(tip[1]) < 1e-6  # the arm stays in the x-z plane
        np.testing.assert_allclose((w1 @ bar1)[[0, 2], 3], expected[k, 1] / 2, atol=2e-6)  # bar centre


def test_resampled_frames_match_the_dense_solution(paper_arm, short_run):
    """Hermite resampling at 37 fps equals the integrator evaluated at those times."""
    scene = ArmScene(paper_arm)
    frames = make_frames(scene, short_run, fps=37.0)
    assert frames.times[0] == 0.0 and frames.times[-1] == pytest.approx(1.0)
    direct = simulate(paper_arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 1.0, t_eval=frames.times)
    np.testing.assert_allclose(frames.q, direct.q, atol=1e-7)
    np.testing.assert_allclose(frames.tip[:, [0, 2]], closed_form.joint_positions(PAPER, direct.q)[:, 2], atol=1e-6)


def test_frame_times_cover_the_run_at_the_frame_rate():
    times = frame_times(0.0, 10.0, 30.0)
    assert len(times) == 301 and np.allclose(np.diff(times), 1 / 30)
    odd = frame_times(0.5, 1.23, 10.0)
    assert odd[0] == 0.5 and odd[-1] == 1.23 and np.all(np.diff(odd) > 0)


def test_coil_colour_follows_the_spring_torque(tmp_path):
    """Red where -k (q - q0) is largest, blue where negative, grey near zero; one coil per spring."""
    arm = load_arm(PAPER, springs={"joint1": Spring(30.0, 0.2)})
    run = simulate(arm, [np.pi / 3, np.pi / 4], [0.0, 0.0], 1.0, samples=101)
    page = tmp_path / "spring.html"
    export_html(arm, run, page, fps=100.0)
    commands, _ = _page_commands(page)
    anim = next(c for c in commands if c["type"] == "set_animation")
    coils = [a for a in anim["animations"] if a["clip"]["tracks"][0]["name"] == ".material.color"]
    assert [a["path"] for a in coils] == ["/meshcat/arm/springs/joint1/<object>"]
    rgb = _f32(coils[0]["clip"]["tracks"][0]["values"]).reshape(-1, 3)
    torque = -30.0 * (run.q[:, 0] - 0.2)
    hi, lo = int(np.argmax(torque)), int(np.argmin(torque))
    assert torque[hi] > 0 > torque[lo]
    zero = int(np.argmin(np.abs(torque)))
    assert rgb[hi, 0] > 0.8 and rgb[hi, 2] < 0.2  # the largest |torque| is drawn fully red
    assert rgb[lo, 2] > rgb[lo, 0] + 0.2  # negative: blue
    assert abs(rgb[zero, 0] - rgb[zero, 2]) < 0.1  # about zero: grey


def test_erd_meshes_are_embedded():
    """erd:double_pendulum's STL links go into the scene byte for byte; ur5's DAE too."""
    arm = load_arm("erd:double_pendulum")
    meshes = [c.data["object"]["geometries"][0] for c in ArmScene(arm).commands if c.type == "set_object"]
    stl = [g for g in meshes if g.get("format") == "stl"]
    assert len(stl) == 3
    link1 = next(Path(d) / "example-robot-data/robots/double_pendulum_description/meshes/link1.stl"
                 for d in arm.package_dirs)
    assert any(g["data"].data == link1.read_bytes() for g in stl)
    ur5 = [c.data["object"]["geometries"][0] for c in ArmScene(load_arm("erd:ur5")).commands if c.type == "set_object"]
    assert sum(g.get("format") == "dae" for g in ur5) == 7


def test_mismatched_trajectory_is_refused(short_run, tmp_path):
    with pytest.raises(TrajectoryMismatchError, match=r"do not match the arm erd:ur5"):
        export_html(load_arm("erd:ur5"), short_run, tmp_path / "x.html")
    assert not list(tmp_path.iterdir())


def test_export_is_atomic_and_reports_its_size(paper_arm, short_run, tmp_path):
    out = tmp_path / "page.html"
    size = export_html(paper_arm, short_run, out, fps=30.0, title="a <title>")
    assert size == out.stat().st_size and [p.name for p in tmp_path.iterdir()] == ["page.html"]
    text = out.read_text(encoding="utf-8")
    assert "<title>a &lt;title&gt;</title>" in text
    assert not re.search(r"(src|href)\s*=\s*[\"']?(https?:)?//", text)  # nothing fetched from elsewhere
    with pytest.raises(VizError, match=r"folder .* does not exist"):
        export_html(paper_arm, short_run, tmp_path / "missing" / "page.html")
    with pytest.raises(VizError, match=r"fps must be in \(0, 1000\]"):
        export_html(paper_arm, short_run, out, fps=0.0)


def test_too_low_a_frame_rate_for_fast_joints_is_warned(paper_arm, short_run):
    """Beyond 1.5 rad between frames the browser's slerp may turn the wrong way: warn."""
    scene = ArmScene(paper_arm)
    assert float(np.max(np.abs(short_run.v))) / 2.0 > 1.5  # [rad] per frame at 2 fps
    with pytest.warns(VizWarning, match=r"joint joint\d turns up to .* rad between frames at 2 fps"):
        make_frames(scene, short_run, fps=2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make_frames(scene, short_run, fps=60.0)


def test_any_serial_arm_exports_one_track_per_joint(tmp_path):
    """erd:ur5 (6 joints, DAE meshes): a quaternion track per joint whose rotations are
    the arm's own joint placements, and six series in the angle and velocity plots."""
    arm = load_arm("erd:ur5")
    run = simulate(arm, np.full(6, 0.3), np.zeros(6), 0.2, samples=21)
    page = tmp_path / "ur5.html"
    export_html(arm, run, page, fps=100.0)
    commands, data = _page_commands(page)
    anim = next(c for c in commands if c["type"] == "set_animation")
    assert len(anim["animations"]) == 6
    assert [len(p["series"]) for p in data["plots"]] == [6, 6, 3]
    # Compose the page's nested joint nodes and compare with Pinocchio's oMi (frame_placements).
    static = _static(commands)
    k = 20
    world = np.eye(4)
    for clip in anim["animations"]:
        local = static[clip["path"]].copy()
        local[:3, :3] = _rotation(_f32(clip["clip"]["tracks"][0]["values"]).reshape(-1, 4)[k])
        world = world @ local
        joint = clip["path"].rsplit("/", 1)[1]
        np.testing.assert_allclose(world, arm.frame_placements(run.q[k])[joint], atol=2e-6)


@pytest.mark.parametrize("title", ["<!--<script>", "</script><script>alert(1)</script>", "a & b > c"])
def test_markup_in_names_cannot_reach_the_html_parser(paper_arm, short_run, title):
    page = page_html(paper_arm, short_run, title=title)
    data = page.split('<script id="twolink-data" type="application/json">', 1)[1].split("</script>", 1)[0]
    assert "<" not in data and ">" not in data and "&" not in data
    assert json.loads(data)["title"] == title  # the text itself survives
    assert page.count("<script") == 5  # the meshcat code, the data, and scene.js, plots.js and page.js
