"""Every way a URDF or an arm description can be bad gets the library's error, quickly,
naming the file and the element, with nothing printed by the native parser."""

from __future__ import annotations

import math
import os
import time

import numpy as np
import pytest

from twolink_pin import ParameterError, StateError, TwoLinkError, TwoLinkParameters, URDFError, load_arm
from twolink_pin.urdf_io.writer import twolink_urdf

GOOD = twolink_urdf(TwoLinkParameters.paper("printed"))

BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
<!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
<!ENTITY lol9 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">]>
<robot name="&lol9;"><link name="a"/></robot>"""

EXTERNAL_ENTITY = """<?xml version="1.0"?>
<!DOCTYPE robot [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>
<robot name="x"><link name="&xxe;"/></robot>"""

NETWORK_ENTITY = """<?xml version="1.0"?>
<!DOCTYPE robot SYSTEM "http://127.0.0.1:9/robot.dtd">
<robot name="x"><link name="a"/></robot>"""


def _swap(old: str, new: str, text: str = GOOD) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


CASES = {
    "empty": ("", r"URDF is empty"),
    "whitespace": ("   \n ", r"URDF is empty"),
    "truncated": (GOOD[: len(GOOD) // 2], r"not well-formed XML"),
    "billion laughs": (BILLION_LAUGHS, r"document type declaration .*refused"),
    "external entity": (EXTERNAL_ENTITY, r"document type declaration .*refused"),
    "external DTD": (NETWORK_ENTITY, r"document type declaration .*refused"),
    "wrong root": ("<robots/>", r"root element is <robots>, expected <robot>"),
    "unknown parent": (_swap('<parent link="link1" />', '<parent link="link7" />'),
                       r"joint 'joint2' names unknown parent link 'link7'"),
    "unknown child": (_swap('<child link="link2" />', '<child link="lnk2" />'),
                      r"joint 'joint2' names unknown child link 'lnk2'"),
    "negative mass": (_swap('<mass value="1.0" />', '<mass value="-1.0" />'),
                      r"link 'link1' has mass -1.0 kg; a mass must be >= 0"),
    "non-finite mass": (_swap('<mass value="1.0" />', '<mass value="nan" />'),
                        r"link 'link1' mass value='nan' is not finite"),
    "non-numeric origin": (_swap('<origin xyz="1.0 0.0 0.0"', '<origin xyz="1.0 zero 0.0"'),
                           r"joint 'joint2' origin xyz='zero' is not a number"),
    "infinite origin": (_swap('<origin xyz="1.0 0.0 0.0"', '<origin xyz="inf 0.0 0.0"'),
                        r"joint 'joint2' origin xyz='inf' is not finite"),
    "short vector": (_swap('<origin xyz="1.0 0.0 0.0"', '<origin xyz="1.0 0.0"'),
                     r"joint 'joint2' origin xyz='1.0 0.0' must have 3 numbers"),
    "inertia not PSD": (_swap('ixx="0.0" ixy="0.0" ixz="0.0" iyy="1.0"', 'ixx="0.0" ixy="2.0" ixz="0.0" iyy="1.0"'),
                        r"link 'link1' inertia is not positive semi-definite \(eigenvalues"),
    "prismatic joint": (_swap('<joint name="joint2" type="continuous">', '<joint name="joint2" type="prismatic">'),
                        r"joint 'joint2' has type 'prismatic'; supported types are revolute, continuous, fixed"),
    "floating joint": (_swap('<joint name="joint1" type="continuous">', '<joint name="joint1" type="floating">'),
                       r"joint 'joint1' has type 'floating'"),
    "revolute without limit": (_swap('<joint name="joint1" type="continuous">',
                                     '<joint name="joint1" type="revolute">'),
                               r"joint 'joint1' is revolute but has no <limit>"),
    "zero axis": (_swap('<axis xyz="0.0 0.0 1.0" />', '<axis xyz="0 0 0" />'), r"joint 'joint1' has a zero axis"),
    "negative damping": (twolink_urdf(TwoLinkParameters.paper("printed"), damping=[0.1, 0.2]).replace('damping="0.2"',
                                                                                               'damping="-0.2"'),
                         r"joint 'joint2' damping -0.2 N m s/rad is negative"),
    "duplicate link": (_swap('<link name="tip">', '<link name="link1">'), r"link 'link1' is defined twice"),
    "no moving joint": ('<robot name="r"><link name="a"/></robot>', r"no revolute or continuous joint"),
    "two roots": (_swap('<link name="shoulder" />', '<link name="shoulder" /><link name="stray" />'),
                  r"expected one root link, found 2"),
    "spring on unknown joint": (
        _swap("</robot>", '<gazebo reference="elbow"><springStiffness>3</springStiffness></gazebo></robot>'),
        r"<gazebo reference='elbow'> carries spring tags but names no moving joint"),
    "negative spring": (
        _swap("</robot>", '<gazebo reference="joint1"><springStiffness>-3</springStiffness></gazebo></robot>'),
        r"joint 'joint1' spring stiffness -3.0 N m/rad is negative"),
    "non-numeric spring": (
        _swap("</robot>", '<gazebo reference="joint1"><springReference>up</springReference></gazebo></robot>'),
        r"joint 'joint1' spring springReference='up' is not a number"),
    "massless second link": (_swap('<mass value="1.0" />\n      '
                                   '<inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0" />\n'
                                   '    </inertial>\n    <visual name="link2_bar">',
                                   '<mass value="0.0" />\n      '
                                   '<inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0" />\n'
                                   '    </inertial>\n    <visual name="link2_bar">'),
                             r"joint 'joint2' moves no mass or inertia"),
    "native parser error": (_swap('<robot name="twolink">', "<robot>"),
                            r"Pinocchio could not build the model \(.*No name given for the robot"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_urdf_text_gets_a_clear_error_quickly(case: str, capfd: pytest.CaptureFixture) -> None:
    text, pattern = CASES[case]
    start = time.perf_counter()
    with pytest.raises(TwoLinkError, match=pattern) as info:
        load_arm(text) if text.strip() else load_arm_from_text(text)
    assert time.perf_counter() - start < 60.0  # returned rather than hung: generous, not a speed test
    assert isinstance(info.value, (URDFError, ParameterError))
    captured = capfd.readouterr()
    assert captured.err == "" and captured.out == "", "the native parser printed to the terminal"


def load_arm_from_text(text: str):
    """Empty text is not recognisable as URDF text, so pass it as a file."""
    import tempfile

    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(text)
    return load_arm(f.name)


def test_errors_name_the_file(tmp_path) -> None:
    path = tmp_path / "broken.urdf"
    path.write_text(GOOD.replace('<mass value="1.0" />', '<mass value="-2" />', 1))
    with pytest.raises(URDFError, match=rf"^{path}: link 'link1' has mass -2.0 kg") as info:
        load_arm(path)
    assert info.value.source == str(path) and info.value.element == "link1"


def test_missing_file(tmp_path) -> None:
    with pytest.raises(URDFError, match=r"nothere.urdf: no such file"):
        load_arm(tmp_path / "nothere.urdf")


def test_directory_instead_of_file(tmp_path) -> None:
    with pytest.raises(URDFError, match=r"is a directory, expected a URDF file"):
        load_arm(tmp_path)


def test_binary_file(tmp_path) -> None:
    path = tmp_path / "robot.urdf"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(URDFError, match=r"is not UTF-8 text"):
        load_arm(path)


def test_unknown_erd_robot_suggests_names() -> None:
    with pytest.raises(URDFError,
                       match=r"erd:double_pend: no such robot in example-robot-data; similar: double_pendulum"):
        load_arm("erd:double_pend")


def test_wrong_source_type() -> None:
    with pytest.raises(URDFError,
                       match=r"source must be a URDF path, URDF text, TwoLinkParameters or 'erd:NAME', got int"):
        load_arm(42)  # type: ignore[arg-type]


def test_a_loop_of_joints_is_refused() -> None:
    loop = """<robot name="r"><link name="base"/><link name="a"/><link name="b"/>
    <joint name="j0" type="continuous"><parent link="base"/><child link="base"/></joint>
    </robot>"""
    with pytest.raises(URDFError, match=r"expected one root link, found 2|cannot be reached"):
        load_arm(loop)
    cycle = """<robot name="r"><link name="base"/><link name="a"/><link name="b"/>
    <joint name="ja" type="continuous"><parent link="b"/><child link="a"/></joint>
    <joint name="jb" type="continuous"><parent link="a"/><child link="b"/></joint>
    </robot>"""
    with pytest.raises(URDFError, match=r"link\(s\) a, b cannot be reached from the root link 'base'"):
        load_arm(cycle)


@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda arm: arm.forward_dynamics([0.0], [0.0, 0.0]),
         r"q must have shape \(2,\) \(joints joint1, joint2\), got shape \(1,\)"),
        (lambda arm: arm.forward_dynamics([0.0, 0.0], [[0.0, 0.0]]), r"v must have shape \(2,\)"),
        (lambda arm: arm.mass_matrix([0.0, math.nan]), r"q has non-finite entries at joint\(s\) joint2"),
        (lambda arm: arm.forward_dynamics([0.0, 0.0], [0.0, 0.0], [1.0, math.inf]), r"tau has non-finite entries"),
        (lambda arm: arm.energy("up", [0.0, 0.0]), r"q must be a vector of 2 numbers"),
        (lambda arm: arm.inverse_dynamics(np.zeros(3), np.zeros(2), np.zeros(2)), r"q must have shape \(2,\)"),
    ],
)
def test_wrong_state_shapes_and_values_are_errors_not_broadcasts(call, pattern: str) -> None:
    arm = load_arm(TwoLinkParameters.paper("printed"))
    with pytest.raises(StateError, match=pattern):
        call(arm)


@pytest.mark.parametrize("source", ["erd:*", "erd:**", "erd:ur[5]", "erd:../ur5", "erd:", "erd:ur5 "])
def test_robot_names_are_taken_literally(source):
    with pytest.raises(URDFError, match="robot name|no such robot"):
        load_arm(source)


@pytest.mark.parametrize("source", ["<robot name='a'>\0</robot>", "some\0path.urdf"])
def test_a_nul_character_is_refused_by_name(source):
    with pytest.raises(URDFError, match="NUL character"):
        load_arm(source)


def test_files_are_checked_before_they_are_read(tmp_path):
    fifo = tmp_path / "arm.urdf"
    os.mkfifo(fifo)  # reading would block forever
    with pytest.raises(URDFError, match="not a regular file"):
        load_arm(fifo)
    with pytest.raises(URDFError, match="not a regular file"):
        load_arm("/dev/zero")  # reading would never end
    big = tmp_path / "big.urdf"
    with big.open("wb") as fh:
        fh.truncate(50_000_001)  # sparse: nothing is written, nothing must be read
    with pytest.raises(URDFError, match="larger than the 50000000 bytes"):
        load_arm(big)
    with pytest.raises(URDFError, match="is a directory"):
        load_arm(tmp_path)


@pytest.mark.parametrize("mass, inertia, links", [("1e308", "1.0", 1), ("1e308", "1.0", 2), ("1.0", "1e308", 2)])
def test_masses_and_inertias_that_overflow_are_refused(mass, inertia, links):
    # each value is finite, but the total mass, the mass matrix or the gravity torque is not
    text = twolink_urdf(TwoLinkParameters.paper("printed"))
    text = text.replace('<mass value="1.0"', f'<mass value="{mass}"', links)
    text = text.replace('iyy="1.0" iyz="0.0" izz="1.0"', f'iyy="{inertia}" iyz="0.0" izz="{inertia}"', links)
    with pytest.raises(URDFError, match="overflow"):
        load_arm(text)


def _chain(n: int, joint_type: str = "continuous") -> str:
    """A URDF chain of ``n`` joints, generated (not a committed file)."""
    inertial = '<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>'
    parts = ['<robot name="chain">', f'<link name="l0">{inertial}</link>']
    for i in range(1, n + 1):
        parts.append(f'<link name="l{i}">{inertial}</link>')
        parts.append(f'<joint name="j{i}" type="{joint_type}"><parent link="l{i - 1}"/><child link="l{i}"/>'
                     '<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>')
    return "".join(parts) + "</robot>"


@pytest.mark.parametrize("n", [129, 300, 5000])
def test_long_chains_are_refused_before_pinocchio_sees_them(n):
    start = time.monotonic()
    with pytest.raises(URDFError, match=rf"{n} moving joints, more than max_joints = 128"):
        load_arm(_chain(n))
    assert time.monotonic() - start < 60.0  # no model is built: no crash, no gigabytes


def test_max_joints_can_be_raised():
    assert load_arm(_chain(130), max_joints=130).nv == 130


@pytest.mark.parametrize("depth", [65, 1100, 5000])
def test_deep_nesting_is_refused(depth):
    text = _chain(2).replace("</robot>", "<x>" * depth + "</x>" * depth + "</robot>")
    with pytest.raises(URDFError, match="elements nest"):
        load_arm(text)


def test_many_fixed_leaf_links_are_read_in_bounded_time():
    # 19 000 fixed leaves under the tip: once quadratic (order.index inside max)
    inertial = '<inertial><mass value="0.1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>'
    leaves = "".join(f'<link name="f{i}">{inertial}</link><joint name="fj{i}" type="fixed"><parent link="l2"/>'
                     f'<child link="f{i}"/></joint>' for i in range(9_000))
    start = time.monotonic()
    arm = load_arm(_chain(2).replace("</robot>", leaves + "</robot>"))
    assert arm.nv == 2 and time.monotonic() - start < 60.0
    too_many = "".join(f'<link name="g{i}"/><joint name="gj{i}" type="fixed"><parent link="l2"/>'
                       f'<child link="g{i}"/></joint>' for i in range(10_001))
    with pytest.raises(URDFError, match="more than the 20000 accepted"):
        load_arm(_chain(2).replace("</robot>", too_many + "</robot>"))
