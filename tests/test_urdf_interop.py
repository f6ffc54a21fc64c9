"""URDFs the way Drake, Gazebo and ROS tutorials write them (issue 12 items 21, 22): an
undeclared parent link ``world`` is the fixed world frame, ``<robot xmlns=...>`` reads
as urdfdom reads it, and the gravity energy of bodies welded to the world is offered in
Drake's convention, checked against a hand computation."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from twolink_pin import URDFError, load_arm
from twolink_pin.cli import main
from twolink_pin.model.energy import Energy, welded_gravity_energy
from twolink_pin.urdf_io.reader import read_urdf

G = 9.81


def _inertial(mass: float, com: str, inertia: str = 'ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"') -> str:
    return f'<inertial><origin xyz="{com}"/><mass value="{mass}"/><inertia {inertia}/></inertial>'


# A Drake-style acrobot written for these tests: default namespace, a weld to an
# undeclared 'world' 2 m up, a 3 kg mount welded there, two continuous joints about y.
ACROBOT = f"""<?xml version="1.0"?>
<robot xmlns="https://drake.mit.edu" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" name="Acrobot">
  <link name="base_link">{_inertial(3.0, "0 0 0.25")}</link>
  <link name="upper_link">{_inertial(1.0, "0 0 -0.5", 'ixx="1" ixy="0" ixz="0" iyy="0.083" iyz="0" izz="1"')}</link>
  <link name="lower_link">{_inertial(1.0, "0 0 -1", 'ixx="1" ixy="0" ixz="0" iyy="0.33" iyz="0" izz="1"')}</link>
  <joint name="base_weld" type="fixed"><parent link="world"/><child link="base_link"/><origin xyz="0 0 2"/></joint>
  <joint name="shoulder" type="continuous"><parent link="base_link"/><child link="upper_link"/>
    <origin xyz="0 0.15 0"/><axis xyz="0 1 0"/><dynamics damping="0.1"/></joint>
  <joint name="elbow" type="continuous"><parent link="upper_link"/><child link="lower_link"/>
    <origin xyz="0 0.1 -1"/><axis xyz="0 1 0"/><dynamics damping="0.1"/></joint>
  <transmission type="SimpleTransmission" name="elbow_trans"><actuator name="elbow"/><joint name="elbow"/>
  </transmission>
</robot>
"""


def test_an_undeclared_world_parent_is_the_fixed_world_frame() -> None:
    desc = read_urdf(ACROBOT, "acrobot.urdf")
    assert desc.root_link == "world" and desc.implicit_world
    arm = load_arm(ACROBOT)
    assert arm.joint_names == ("shoulder", "elbow") and arm.total_mass() == pytest.approx(2.0)
    # The weld places the arm 2 m up: the shoulder at (0, 0.15, 2), the elbow 1 m below it.
    points = arm.joint_positions(np.zeros(2))
    assert np.allclose(points[0], [0.0, 0.15, 2.0]) and np.allclose(points[1], [0.0, 0.25, 1.0])
    assert arm.damping.tolist() == [0.1, 0.1]


def test_a_declared_world_is_an_ordinary_link() -> None:
    declared = ACROBOT.replace('<link name="base_link">', '<link name="world"/><link name="base_link">')
    desc = read_urdf(declared, "acrobot.urdf")
    assert desc.root_link == "world" and not desc.implicit_world


def test_world_as_a_child_is_not_taken_for_the_world_frame() -> None:
    wrong = ACROBOT.replace('<parent link="world"/><child link="base_link"/>',
                            '<parent link="base_link"/><child link="world"/>')
    with pytest.raises(URDFError, match=r"joint 'base_weld' names unknown child link 'world'"):
        read_urdf(wrong, "acrobot.urdf")


def test_other_namespaces_stay_unknown_elements() -> None:
    """A ``<drake:joint>`` is Drake's, not a URDF joint: urdfdom ignores it, so do we."""
    extended = ACROBOT.replace('name="Acrobot">', 'xmlns:drake="http://drake.mit.edu" name="Acrobot">').replace(
        "</robot>", '<drake:joint name="x" type="planar"><parent link="world"/><child link="nope"/></drake:joint>'
                    "</robot>")
    assert [j.name for j in read_urdf(extended, "acrobot.urdf").joints] == ["shoulder", "elbow"]


def test_info_says_the_world_is_undeclared(tmp_path, capsys) -> None:
    path = tmp_path / "Acrobot.urdf"
    path.write_text(ACROBOT)
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "root link   world (not declared in the URDF: taken as the fixed world frame)" in out
    assert main(["info", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["root_link"] == "world" and data["undeclared_world_link"] is True
    assert data["welded_mass"] == pytest.approx(3.0)


def test_info_of_a_declared_root(capsys) -> None:
    assert main(["info", "paper"]) == 0
    out = capsys.readouterr().out
    assert "root link   base_link (fixed to the world)" in out and "welded" not in out


# Hand computation: 3 kg with its centre 0.25 m above a weld 2 m up: z = 2.25 m; a
# 0.5 kg sensor fixed to the mount through a joint turned by rpy = (pi/2, 0, 0), its
# centre 0.2 m along its own y, which the turn sends to world +z: z = 2 + 0.3 + 0.2.
WELDED = ACROBOT.replace(
    '<link name="upper_link">',
    f'<link name="sensor">{_inertial(0.5, "0 0.2 0")}</link><link name="upper_link">').replace(
    '<joint name="shoulder"',
    '<joint name="sensor_mount" type="fixed"><parent link="base_link"/><child link="sensor"/>'
    f'<origin xyz="0 0 0.3" rpy="{math.pi / 2} 0 0"/></joint><joint name="shoulder"')


def test_welded_gravity_energy_is_the_hand_computation() -> None:
    arm = load_arm(WELDED)
    by_hand = G * (3.0 * 2.25 + 0.5 * (2.0 + 0.3 + 0.2))
    assert welded_gravity_energy(arm) == pytest.approx(by_hand, rel=1e-12)
    assert arm.total_mass() == pytest.approx(2.0)  # the welded bodies are not moved, not counted


def test_drakes_convention_adds_the_welded_bodies_to_gravity_and_total() -> None:
    arm = load_arm(WELDED)
    q, v = np.array([0.3, -0.7]), np.array([0.2, 0.1])
    ours = arm.energy(q, v)
    # Moving bodies by hand: each centre of mass, rotated about y (x-z plane), times m g z.
    z_shoulder = 2.0
    z_upper = z_shoulder - 0.5 * math.cos(q[0])
    z_elbow = z_shoulder - 1.0 * math.cos(q[0])
    z_lower = z_elbow - 1.0 * math.cos(q[0] + q[1])
    assert ours.gravity == pytest.approx(G * (z_upper + z_lower), rel=1e-12)
    drake = ours.with_welded_bodies(arm)
    offset = G * (3.0 * 2.25 + 0.5 * 2.5)
    assert drake.gravity == pytest.approx(ours.gravity + offset, rel=1e-12)
    assert drake.total == pytest.approx(ours.total + offset, rel=1e-12)
    assert drake.kinetic == ours.kinetic and drake.spring == ours.spring


def test_drakes_convention_on_a_trajectory_of_energies() -> None:
    arm = load_arm(WELDED)
    energies = Energy(np.zeros(3), np.array([1.0, 2.0, 3.0]), np.zeros(3), np.array([1.0, 2.0, 3.0]))
    shifted = energies.with_welded_bodies(arm)
    assert np.allclose(shifted.gravity - energies.gravity, welded_gravity_energy(arm))


def test_nothing_welded_adds_nothing() -> None:
    from twolink_pin import TwoLinkParameters

    arm = load_arm(TwoLinkParameters.paper("printed"))
    assert welded_gravity_energy(arm) == 0.0
