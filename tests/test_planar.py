"""The planar two-link chain recognised from the Pinocchio model (twolink_pin.model.planar):
which arms take the compiled path, and that its equations are Pinocchio's ABA.

The independent truth is Pinocchio: its ABA and energies of the same model, at random
states, against the compiled kernels and the readable form (twolink_pin.model.planar)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import Spring, TwoLinkParameters, load_arm
from twolink_pin.model import planar
from twolink_pin.reproduce.shipped import shipped_urdf_path
from twolink_pin.simulation.compiled.batch import batch_accelerations, batch_energies
from twolink_pin.simulation.compiled.two_link import derivative, packed_arm

SPRINGS = [Spring(40.0, math.pi / 2), Spring(15.0, 0.0)]


def _link(name: str, mass: float, com: str, inertia: str) -> str:
    return (f'<link name="{name}"><inertial><origin xyz="{com}" rpy="0 0 0"/><mass value="{mass}"/>'
            f'<inertia {inertia}/></inertial></link>')


def _joint(name: str, kind: str, parent: str, child: str, xyz: str = "0 0 0", rpy: str = "0 0 0",
           axis: str = "0 0 1") -> str:
    tail = f'<axis xyz="{axis}"/>' if kind != "fixed" else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/>{tail}</joint>')


INERTIA = 'ixx="0.02" ixy="0.001" ixz="0.002" iyy="0.03" iyz="-0.001" izz="0.04"'


def chain(*, root: str = "base", axis2: str = "0 0 1", rpy1: str = "1.2 0.3 0.4", rpy2: str = "0 0 0.7",
          com1: str = "0.3 0.1 0.05", com2: str = "0.25 -0.12 0.03", motor: bool = True,
          extra: str = "") -> str:
    """A two-link chain about z with offset centres of mass, joint-zero offsets (origin
    rotations about the axis), a tilted mount (gravity partly along the axes) and a motor
    merged into link 1 through a fixed joint."""
    parts = [f'<robot name="chain"><link name="{root}"/>',
             _link("link1", 1.3, com1, INERTIA), _link("link2", 0.7, com2, INERTIA),
             _joint("joint1", "continuous", root, "link1", xyz="0.1 -0.2 0.3", rpy=rpy1),
             _joint("joint2", "revolute", "link1", "link2", xyz="0.8 0.15 0.02", rpy=rpy2, axis=axis2)
             .replace("</joint>", '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'), extra]
    if motor:
        parts += [_link("motor", 0.4, "0 0 0", 'ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.002"'),
                  _joint("motor_mount", "fixed", "link1", "motor", xyz="0.8 0.1 0")]
    return "".join(parts) + "</robot>"


def _pinocchio_holds(arm, rng, states: int = 20) -> None:
    """The compiled derivative (under a torque) and energies equal Pinocchio's at random states."""
    q = rng.uniform(-math.pi, math.pi, (states, 2))
    v = rng.uniform(-3.0, 3.0, (states, 2))
    tau = rng.uniform(-2.0, 2.0, (states, 2))
    fast = batch_accelerations(packed_arm(arm), q, v, tau)
    energies = batch_energies(packed_arm(arm), q, v)
    for i in range(states):
        ref = arm.forward_dynamics(q[i], v[i], tau[i])
        np.testing.assert_allclose(fast[i], ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))
        e = arm.energy(q[i], v[i])
        scale = abs(e.kinetic) + abs(e.gravity) + abs(e.spring)
        np.testing.assert_allclose(energies[:, i], [e.kinetic, e.gravity, e.spring, e.total], rtol=0,
                                   atol=1e-12 * scale)


@pytest.mark.parametrize("source", [
    "twolink_springs.urdf", "twolink.urdf", "offset", "antiparallel", "world", "undeclared world", "flat",
    "erd:double_pendulum", "erd:double_pendulum_continuous", "erd:double_pendulum_simple",
])
def test_planar_chains_take_the_compiled_path(source, rng):
    if source.startswith("erd:"):
        pytest.importorskip("example_robot_data")
        arm = load_arm(source)
    elif source.endswith(".urdf"):
        arm = load_arm(shipped_urdf_path(source))
    else:
        text = {"offset": chain(), "antiparallel": chain(axis2="0 0 -1"),
                "world": chain(root="world"),
                "undeclared world": chain(root="world").replace('<link name="world"/>', ""),
                "flat": chain(rpy1="0 0 0.4", com1="0.3 0.1 0", com2="0.25 0 0")}
        arm = load_arm(text[source], springs=SPRINGS, damping=[0.3, 0.2])
    assert arm.fast_path == planar.COMPILED
    assert arm.is_planar_two_link and arm.planar is not None
    _pinocchio_holds(arm, rng)


def test_the_offsets_are_read_from_the_model():
    arm = load_arm(chain(axis2="0 0 -1"))
    c = arm.planar
    assert c.s == -1.0 and c.delta != 0.0 and c.phi1 != c.phi2 and c.V0 != 0.0
    assert load_arm(chain()).planar.s == 1.0


@pytest.mark.parametrize("text, reason", [
    (chain(axis2="0 1 0"), "pinocchio: joint 'joint2''s axis is not parallel to joint 'joint1''s"),
    (chain(axis2="0 0.001 1"), "pinocchio: joint 'joint2''s axis is not parallel to joint 'joint1''s"),
    (chain(extra=_link("link3", 0.5, "0.1 0 0", INERTIA) + _joint("joint3", "continuous", "link2", "link3",
                                                                   xyz="0.5 0 0")),
     "pinocchio: 3 moving joints, not two"),
    (chain().replace('<parent link="link1"/><child link="link2"/>', '<parent link="base"/><child link="link2"/>'),
     "pinocchio: joint 'joint2' is not carried by joint 'joint1'"),
])
def test_other_arms_take_pinocchio_and_say_why(text, reason):
    arm = load_arm(text)
    assert arm.fast_path == reason
    assert arm.planar is None and not arm.is_planar_two_link


def test_a_spatial_arm_takes_pinocchio():
    pytest.importorskip("example_robot_data")
    arm = load_arm("erd:ur5")
    assert arm.fast_path == "pinocchio: 6 moving joints, not two" and arm.planar is None


def test_the_urdf_arm_is_the_parameter_built_arm(rng):
    """urdf/twolink_springs.urdf and TwoLinkParameters.paper("printed") (the reading the
    shipped URDFs hold) with its springs at g 9.81: the same path, the same constants and
    accelerations equal to 1e-12."""
    from_urdf = load_arm(shipped_urdf_path("twolink_springs.urdf"))
    from_parameters = load_arm(TwoLinkParameters.paper("printed"), springs=SPRINGS, gravity=9.81)
    assert from_urdf.fast_path == from_parameters.fast_path == planar.COMPILED
    assert from_urdf.planar == from_parameters.planar
    q = rng.uniform(-math.pi, math.pi, (16, 2))
    v = rng.uniform(-3.0, 3.0, (16, 2))
    a_urdf = batch_accelerations(packed_arm(from_urdf), q, v)
    a_params = batch_accelerations(packed_arm(from_parameters), q, v)
    np.testing.assert_allclose(a_urdf, a_params, rtol=1e-12, atol=0)
    for i in range(q.shape[0]):
        np.testing.assert_allclose(from_urdf.forward_dynamics(q[i], v[i]), a_params[i], rtol=1e-12, atol=1e-12)


def test_the_paper_arm_keeps_its_constants():
    """From the model, the paper's formulas' floats: the kernels keep the paper arm's bits."""
    p = TwoLinkParameters.paper()
    arm = load_arm(p, springs=SPRINGS, damping=[0.1, 0.2])
    assert arm.planar == planar.PlanarTwoLink.from_parameters(p, stiffness=arm.stiffness,
                                                              rest_angle=arm.rest_angles, damping=arm.damping)


def test_the_kernel_is_the_readable_form_bit_for_bit(rng):
    """The compiled derivative does the operations of planar.accelerations (offsets and s = -1 included)."""
    arm = load_arm(chain(axis2="0 0 -1"), springs=SPRINGS, damping=[0.3, 0.2])
    c, packed = arm.planar, packed_arm(arm)
    out = np.empty(4)
    for _ in range(20):
        x = rng.uniform(-3.0, 3.0, 4)
        derivative(packed, x, out)
        assert tuple(out[2:]) == planar.accelerations(c, *x)
        tau = rng.uniform(-1.0, 1.0, 2)
        assert tuple(batch_accelerations(packed, x[None, :2], x[None, 2:], tau[None])[0]) == \
            planar.accelerations(c, *x, *tau)


def test_the_proof_refuses_a_wrong_constant(monkeypatch):
    derive = planar.planar_chain

    def wrong(*args, **kwargs):
        c, reason = derive(*args, **kwargs)
        return c.__class__(**{**c.__dict__, "a": c.a * (1.0 + 1e-9)}), reason

    monkeypatch.setattr(planar, "planar_chain", wrong)
    arm = load_arm(shipped_urdf_path("twolink_springs.urdf"))
    assert arm.fast_path.startswith("pinocchio: the planar two-link form differs from Pinocchio's ABA by ")
    assert arm.planar is None and not arm.is_planar_two_link
    # and every consumer then takes Pinocchio
    from twolink_pin.simulation.batch.backends import make_backend

    assert make_backend(arm, "auto", 1).name == "pinocchio"


def test_replace_recognises_again():
    arm = load_arm(shipped_urdf_path("twolink_springs.urdf"))
    other = arm.replace(springs=[Spring(1.0, 0.2), None], damping=[0.5, 0.0], gravity=3.0)
    assert other.planar.k1 == 1.0 and other.planar.k2 == 0.0 and other.planar.d1 == 0.5
    assert other.planar.g1 == pytest.approx(arm.planar.g1 * 3.0 / 9.81, rel=1e-15)
