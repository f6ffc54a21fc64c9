"""The URDF writer, the shipped files, spring and damping tags, overrides, and robots of
example-robot-data."""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from twolink_pin import ParameterError, Spring, TwoLinkParameters, URDFWarning, load_arm
from twolink_pin.reference import closed_form as cf
from twolink_pin.reproduce.shipped import PAPER_SPRINGS, SHIPPED, shipped_urdf_path
from twolink_pin.urdf_io.loading import example_robot_data_dir, example_robot_names
from twolink_pin.urdf_io.writer import twolink_urdf

from .conftest import random_parameters


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_urdf_is_what_the_generator_writes(name: str) -> None:
    assert shipped_urdf_path(name).read_text(encoding="utf-8") == SHIPPED[name]()


def test_shipped_springs_urdf_carries_the_paper_springs() -> None:
    arm = load_arm(shipped_urdf_path("twolink_springs.urdf"))
    assert arm.springs == PAPER_SPRINGS
    assert arm.rest_angles[0] == math.pi / 2


def test_written_urdf_has_inertials_visuals_and_continuous_joints(rng) -> None:
    p = random_parameters(rng)
    root = ET.fromstring(twolink_urdf(p, damping=[0.1, 0.2]))
    joints = {j.get("name"): j for j in root.findall("joint")}
    assert joints["joint1"].get("type") == joints["joint2"].get("type") == "continuous"
    assert joints["mount"].find("origin").get("rpy").split()[0] == repr(math.pi / 2)
    assert float(joints["joint2"].find("origin").get("xyz").split()[0]) == p.l1
    assert float(joints["joint2"].find("dynamics").get("damping")) == 0.2
    links = {link.get("name"): link for link in root.findall("link")}
    for name, mass, lc, inertia, length in (("link1", p.m1, p.lc1, p.I1, p.l1), ("link2", p.m2, p.lc2, p.I2, p.l2)):
        inertial = links[name].find("inertial")
        assert float(inertial.find("mass").get("value")) == mass
        assert float(inertial.find("origin").get("xyz").split()[0]) == lc
        assert float(inertial.find("inertia").get("izz")) == inertia
        geometries = [v.find("geometry")[0].tag for v in links[name].findall("visual")]
        assert geometries == ["box", "cylinder"]
        bar = links[name].find("visual").find("geometry").find("box")
        assert float(bar.get("size").split()[0]) == length
        assert links[name].find("visual").find("material").find("color") is not None


def test_parameters_round_trip_through_the_urdf_exactly(rng) -> None:
    for _ in range(10):
        p = random_parameters(rng)
        from_params = load_arm(p)
        from_text = load_arm(twolink_urdf(p), gravity=p.g)
        q, v = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        np.testing.assert_array_equal(from_params.mass_matrix(q), from_text.mass_matrix(q))
        np.testing.assert_array_equal(from_params.forward_dynamics(q, v), from_text.forward_dynamics(q, v))
        np.testing.assert_allclose(from_text.mass_matrix(q), cf.mass_matrix(p, q), rtol=1e-13)


def test_springs_and_damping_are_read_from_urdf_tags() -> None:
    text = twolink_urdf(TwoLinkParameters.paper("printed"), springs=[Spring(3.5, 0.25), None], damping=[None, 0.75])
    arm = load_arm(text)
    assert arm.springs == (Spring(3.5, 0.25), Spring(0.0, 0.0))
    np.testing.assert_array_equal(arm.damping, [0.0, 0.75])
    q, v = np.array([0.6, -0.3]), np.array([0.2, 1.0])
    np.testing.assert_allclose(arm.spring_torque(q), [-3.5 * (0.6 - 0.25), 0.0])
    np.testing.assert_allclose(arm.damping_torque(v), [0.0, -0.75])


def test_overrides_replace_urdf_values_by_name_or_sequence() -> None:
    path = shipped_urdf_path("twolink_springs.urdf")
    arm = load_arm(path, springs={"joint2": Spring(1.0, 0.5)}, damping={"joint1": 0.3})
    assert arm.springs == (PAPER_SPRINGS[0], Spring(1.0, 0.5))
    np.testing.assert_array_equal(arm.damping, [0.3, 0.0])
    arm = load_arm(path, springs=[None, Spring(2.0)], damping=[0.1, 0.2], gravity=3.0)
    assert arm.springs == (Spring(0.0), Spring(2.0))
    assert arm.gravity == 3.0
    expected = cf.gravity_torque(TwoLinkParameters.paper("printed").replace(g=3.0), [0, 0])
    np.testing.assert_allclose(arm.gravity_torque([0.0, 0.0]), expected)


def test_override_errors_name_the_joint() -> None:
    with pytest.raises(ParameterError, match="springs names unknown joint 'elbow'; joints are joint1, joint2"):
        load_arm(TwoLinkParameters.paper("printed"), springs={"elbow": Spring(1.0)})
    with pytest.raises(ParameterError, match=r"damping must give 2 values \(joints joint1, joint2\), got 3"):
        load_arm(TwoLinkParameters.paper("printed"), damping=[0.1, 0.2, 0.3])
    with pytest.raises(ParameterError, match=r"damping\[joint2\] must be finite and >= 0"):
        load_arm(TwoLinkParameters.paper("printed"), damping={"joint2": -1.0})
    with pytest.raises(ParameterError, match=r"gravity must be finite m/s\^2, got nan"):
        load_arm(TwoLinkParameters.paper("printed"), gravity=float("nan"))


def test_parameters_bring_their_own_gravity() -> None:
    assert load_arm(TwoLinkParameters.paper("printed")).gravity == 9.8
    assert load_arm(shipped_urdf_path("twolink.urdf")).gravity == 9.81


def test_continuous_joints_have_one_plain_angle_that_winds_up() -> None:
    arm = load_arm(shipped_urdf_path("twolink_springs.urdf"))
    assert arm.model.nq == arm.model.nv == 2
    assert np.all(np.isinf(arm.model.upperPositionLimit))
    # A wound-up spring: q1 = q0 + 4 pi stores 1/2 k (4 pi)^2, not zero.
    e = arm.energy([math.pi / 2 + 4 * math.pi, 0.0], [0.0, 0.0])
    assert e.spring == pytest.approx(0.5 * 40.0 * (4 * math.pi) ** 2, rel=1e-14)


def test_friction_is_reported_with_a_warning() -> None:
    text = twolink_urdf(TwoLinkParameters.paper("printed")).replace(
        '<joint name="joint1" type="continuous">',
        '<joint name="joint1" type="continuous"><dynamics damping="0.1" friction="0.4" />',
    )
    with pytest.warns(URDFWarning,
                      match=r"joint 'joint1' has friction 0.4 N m, which a smooth simulation cannot honour"):
        arm = load_arm(text)
    assert arm.damping[0] == 0.1


def test_example_robot_data_is_found_through_the_installed_package() -> None:
    folder = example_robot_data_dir()
    assert folder.is_dir() and (folder / "double_pendulum_description").is_dir()
    names = example_robot_names()
    assert "double_pendulum_simple" in names and "ur5_robot" in names


def test_erd_ur5_loads_with_six_joints() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", URDFWarning)
        warnings.filterwarnings("ignore", message=".*are not enforced", category=URDFWarning)  # told, tested elsewhere
        arm = load_arm("erd:ur5")
    assert arm.nv == 6 and arm.joint_names[0] == "shoulder_pan_joint"
    q = np.linspace(-1, 1, 6)
    np.testing.assert_allclose(arm.inverse_dynamics(q, q, arm.forward_dynamics(q, q)), 0.0, atol=1e-9)


def test_erd_double_pendulum_simple_behaves_like_the_closed_form(rng) -> None:
    # The erd arm swings about +x with links along +z (q = 0 points up), joint 2 at
    # z = 0.1 m; COMs at 0.05 and 0.1 m; masses 0.2 and 0.3 kg; ixx 0.000177083 and
    # 0.001015625 kg m^2; damping 0.05 N m s/rad. In the closed form's convention
    # (angle from the horizontal -y axis), q_cf = (pi/2 - q1, -q2) and torques flip sign.
    arm = load_arm("erd:double_pendulum_simple")
    p = TwoLinkParameters(l1=0.1, l2=0.2, m1=0.2, m2=0.3, lc1=0.05, lc2=0.1, I1=0.000177083, I2=0.001015625, g=9.81)
    np.testing.assert_array_equal(arm.damping, [0.05, 0.05])
    for _ in range(20):
        q, v, tau = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-0.2, 0.2, 2)
        q_cf, v_cf = np.array([np.pi / 2 - q[0], -q[1]]), -v
        a_cf = cf.forward_dynamics(p, q_cf, v_cf, -tau, damping=[0.05, 0.05])
        np.testing.assert_allclose(arm.forward_dynamics(q, v, tau), -a_cf, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(arm.mass_matrix(q), cf.mass_matrix(p, q_cf), rtol=1e-12)
        e, e_cf = arm.energy(q, v), cf.energy(p, q_cf, v_cf)
        assert e.kinetic == pytest.approx(float(e_cf.kinetic), rel=1e-12)
        # Pinocchio's potential is zero at the world origin; the base joint sits there in z.
        assert e.gravity == pytest.approx(float(e_cf.gravity), rel=1e-12, abs=1e-14)


def test_shipped_urdfs_are_package_data() -> None:
    from importlib.resources import files

    names = {p.name for p in files("twolink_pin.resources").iterdir()}
    assert {"twolink.urdf", "twolink_springs.urdf"} <= names


def test_arm_keeps_its_urdf_text_to_be_rebuilt() -> None:
    arm = load_arm(TwoLinkParameters.paper("printed"), springs=[Spring(2.0, 0.1), None])
    rebuilt = load_arm(arm.urdf, springs=arm.springs, damping=arm.damping, gravity=arm.gravity)
    q, v = np.array([0.3, 0.2]), np.array([1.0, -1.0])
    np.testing.assert_array_equal(rebuilt.forward_dynamics(q, v), arm.forward_dynamics(q, v))
