"""What a URDF says twice, says impossibly or says that cannot be honoured is refused or
warned about by name, never silently dropped (issue 12 item 8).

Refused (contradictory or physically impossible): two spring blocks for one joint, a
tag twice in a block, a joint child twice, a limit whose lower is above its upper, a
non-finite origin anywhere, a body the joints move whose inertia breaks the triangle
inequality.  Warned (read, not honoured): ``<mimic>``, a link whose own inertia breaks the
triangle inequality while the body Pinocchio simulates does not."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from tests.urdf_edits import JOINT2_END, gazebo, paper, revolute, swap
from twolink_pin import URDFError, URDFWarning, load_arm
from twolink_pin.urdf_io.reader import read_urdf, triangle_violation

GOOD = paper()


REFUSED = {
    "two spring blocks": (gazebo('<gazebo reference="joint1"><springStiffness>5</springStiffness></gazebo>',
                                  '<gazebo reference="joint1"><springStiffness>7</springStiffness></gazebo>'),
                          r"joint 'joint1' spring: two <gazebo reference='joint1'> blocks carry spring tags"),
    "stiffness then reference blocks": (
        gazebo('<gazebo reference="joint2"><springStiffness>5</springStiffness></gazebo>',
                '<gazebo reference="joint2"><springReference>0.3</springReference></gazebo>'),
        r"two <gazebo reference='joint2'> blocks"),
    "two stiffness tags": (gazebo('<gazebo reference="joint1"><springStiffness>5</springStiffness>'
                                   "<springStiffness>-99</springStiffness></gazebo>"),
                           r"joint 'joint1' spring has 2 <springStiffness> elements; it may have one"),
    "two reference tags": (gazebo('<gazebo reference="joint2"><springReference>0</springReference>'
                                   "<springReference>1</springReference></gazebo>"),
                           r"joint 'joint2' spring has 2 <springReference> elements"),
    "two limits": (swap('<limit lower="-1" upper="1" effort="1" velocity="1"/>',
                         '<limit lower="-1" upper="1" effort="1" velocity="1"/><limit lower="-2" upper="2"/>',
                         revolute("-1", "1")),
                   r"joint 'joint2' has 2 <limit> elements"),
    "two axes": (swap(JOINT2_END, '<axis xyz="0.0 0.0 1.0" /><axis xyz="1 0 0"/>\n  </joint>\n  <joint '
                                   'name="tip_joint"'), r"joint 'joint2' has 2 <axis> elements"),
    "two origins": (swap('<origin xyz="1.0 0.0 0.0" rpy="0.0 0.0 0.0" />\n    <axis',
                          '<origin xyz="1.0 0.0 0.0" /><origin xyz="2 0 0"/>\n    <axis'),
                    r"joint 'joint2' has 2 <origin> elements"),
    "two masses": (swap('<mass value="1.0" />', '<mass value="1.0" /><mass value="0"/>'),
                   r"link 'link1' inertial has 2 <mass> elements"),
    "two inertials": (swap("</inertial>", "</inertial><inertial><mass value='3'/></inertial>"),
                      r"link 'link1' has 2 <inertial> elements"),
    "two shapes in a geometry": (swap('<box size="0.2 0.2 0.1" />', '<box size="0.2 0.2 0.1" /><sphere radius="1"/>'),
                                 r"link 'base_link' visual 1 'base_block' geometry has 2 shapes"),
    "lower above upper": (revolute("1.5", "-1.5"),
                          r"joint 'joint2' limit lower='1.5' is above upper='-1.5' \(1.5 > -1.5 rad\)"),
    "lower above upper, tiny": (revolute("1e-9", "0"), r"joint 'joint2' limit lower='1e-9' is above upper='0'"),
    "nan visual origin": (swap('<origin xyz="0.0 0.0 -0.05"', '<origin xyz="0.0 nan -0.05"'),
                          r"link 'base_link' visual 1 'base_block' origin xyz='nan' is not finite"),
    "inf visual rpy": (swap('<origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0" />\n      <material name="link2',
                             '<origin xyz="0.5 0.0 0.0" rpy="0.0 -inf 0.0" />\n      <material name="link2'),
                       r"link 'link2' visual 1 'link2_bar' origin rpy='-inf' is not finite"),
    "nan collision origin": (swap("</link>\n  <link name=\"link2\">",
                                   '<collision><origin xyz="0 0 0" rpy="NaN 0 0"/><geometry><sphere radius="0.1"/>'
                                   "</geometry></collision></link>\n  <link name=\"link2\">"),
                             r"link 'link1' collision 1 origin rpy='NaN' is not finite"),
    "nan inertial origin": (swap('<origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0" />\n      <mass',
                                  '<origin xyz="0.5 nan 0.0" rpy="0.0 0.0 0.0" />\n      <mass'),
                            r"link 'link1' inertial origin xyz='nan' is not finite"),
    "inf joint rpy": (swap('rpy="1.5707963267948966 0.0 0.0"', 'rpy="1.5707963267948966 inf 0.0"'),
                      r"joint 'mount' origin rpy='inf' is not finite"),
    "nan box size": (swap('<box size="0.2 0.2 0.1" />', '<box size="0.2 nan 0.1" />'),
                     r"link 'base_link' visual 1 'base_block' box size='nan' is not finite"),
    "2_000 mimic multiplier": (swap(JOINT2_END, '<axis xyz="0.0 0.0 1.0" /><mimic joint="joint1" multiplier="2_0"/>'
                                              '\n  </joint>\n  <joint name="tip_joint"'),
                               r"joint 'joint2' mimic multiplier='2_0' is not a number"),
    "bad safety controller": (swap(JOINT2_END, '<axis xyz="0.0 0.0 1.0" /><safety_controller k_velocity="1 "/>'
                                                '\n  </joint>\n  <joint name="tip_joint"'),
                              r"joint 'joint2' safety_controller k_velocity='1 ' is not a number"),
    "inertial without mass": (swap('<mass value="1.0" />', ""), r"link 'link1' inertial has no <mass>"),
    "mass without value": (swap('<mass value="1.0" />', "<mass/>"), r"link 'link1' mass has no 'value' value"),
    "inertial without inertia": (swap('<inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0" />', ""),
                                 r"link 'link1' inertial has no <inertia>"),
    "inertia without izz": (swap(' izz="1.0" />', " />"), r"link 'link1' inertia has no 'izz' value"),
    "revolute limit without effort": (swap('effort="1" velocity="1"/>', 'velocity="1"/>', revolute("-1", "1")),
                                      r"joint 'joint2' limit has no 'effort' value"),
    "cylinder without length": (swap('<cylinder radius="0.06" length="0.08" />', '<cylinder radius="0.06" />'),
                                r"link 'link1' visual 2 'link1_joint_marker' cylinder has no 'length' value"),
    "box without size": (swap('<box size="0.2 0.2 0.1" />', "<box/>"), r"box has no 'size' value"),
    "empty geometry": (swap('<box size="0.2 0.2 0.1" />', ""), r"visual 1 'base_block' geometry has no shape"),
    "mesh without filename": (swap('<box size="0.2 0.2 0.1" />', "<mesh/>"), r"mesh has no filename"),
    "2_000 colour": (swap('<color rgba="0.5 0.5 0.5 1.0" />', '<color rgba="0.5 0.5 0.5 1_0" />'),
                     r"material color rgba='1_0' is not a number"),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_contradictions_and_impossibilities_are_refused_by_name(case: str) -> None:
    text, pattern = REFUSED[case]
    with pytest.raises(URDFError, match=pattern):
        load_arm(text)


def test_one_block_with_both_tags_and_a_block_for_each_joint_is_fine() -> None:
    arm = load_arm(gazebo('<gazebo reference="joint1"><springStiffness>5</springStiffness>'
                           "<springReference>0.3</springReference></gazebo>",
                           '<gazebo reference="joint2"><springStiffness>7</springStiffness></gazebo>',
                           '<gazebo reference="link1"><material>Gazebo/Blue</material></gazebo>'))
    assert arm.stiffness.tolist() == [5.0, 7.0] and arm.rest_angles.tolist() == [0.3, 0.0]


def test_equal_limits_are_a_joint_that_cannot_move_by_its_limits() -> None:
    assert load_arm(revolute("0.5", "0.5")).model.nq == 2


def test_mimic_is_warned_about_and_the_joint_moves_on_its_own() -> None:
    text = swap(JOINT2_END, '<axis xyz="0.0 0.0 1.0" /><mimic joint="joint1" multiplier="-1"/>\n  </joint>\n'
                             '  <joint name="tip_joint"')
    with pytest.warns(URDFWarning, match=r"joint 'joint2' has <mimic joint='joint1'>, which is ignored"):
        arm = load_arm(text)
    assert arm.nv == 2  # independent: the coupling is not modelled


def _link_inertia(ixx: float, iyy: float, izz: float) -> str:
    return swap('<inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0" />',
                 f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}" />')


@pytest.mark.filterwarnings("ignore::twolink_pin.errors.URDFWarning")  # link1's own inertia, warned first
def test_a_moved_body_that_breaks_the_triangle_inequality_is_refused() -> None:
    # link1 alone is joint1's body: 0.1 + 0.2 < 1 is no rigid body.
    with pytest.raises(URDFError, match=r"the body joint 'joint1' moves .* 0\.1 \+ 0\.2 < 1: no rigid body"):
        load_arm(_link_inertia(0.1, 0.2, 1.0))


def test_a_part_that_breaks_it_inside_a_physical_body_is_warned_about() -> None:
    """A light sensor with an impossible inertia fixed to link1: the merged body is physical."""
    sensor = ('<link name="sensor"><inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" '
              'iyz="0" izz="1e-5"/></inertial></link><joint name="sensor_fix" type="fixed"><parent link="link1"/>'
              '<child link="sensor"/></joint></robot>')
    with pytest.warns(URDFWarning, match=r"link 'sensor' inertia violates the triangle inequality.*1e-06 \+ 1e-06"):
        arm = load_arm(swap("</robot>", sensor, _link_inertia(0.5, 1.0, 1.0)))
    assert arm.nv == 2


def test_triangle_inequality_holds_at_the_limits_of_real_bodies() -> None:
    """A thin rod (0, I, I) and a flat plate (a, b, a + b) are physical; rotating them changes nothing."""
    rng = np.random.default_rng(12)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    for moments in ([0.0, 1.0, 1.0], [0.2, 0.3, 0.5], [1.0, 1.0, 1.0]):
        assert triangle_violation(q @ np.diag(moments) @ q.T) is None
    violation = triangle_violation(q @ np.diag([0.2, 0.3, 0.51]) @ q.T)
    assert violation is not None and violation[2] == pytest.approx(0.51)


def test_a_good_urdf_gives_no_warning() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_urdf(GOOD, "good.urdf")
        load_arm(GOOD)


def test_every_refusal_names_the_source() -> None:
    text, _ = REFUSED["lower above upper"]
    with pytest.raises(URDFError, match=re.escape("bad.urdf: joint 'joint2'")):
        read_urdf(text, "bad.urdf")
