"""Hostile URDFs (issue 12 items 1-9 and 21), through the API (``load_arm``,
``read_urdf``) and the command line (``twolink info FILE``).

Every input is generated here: chains and trees of any size, nesting of any depth,
devices, FIFOs and sparse files made in the case's folder, numbers in the syntaxes
Python reads and the C++ parser does not, contradictions, meshes that point out of
their package, and Drake-style URDFs that weld to an undeclared ``world``.
"""

from __future__ import annotations

import base64
import json
import math
import os
import re
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tests.hostile.corpus import Accepted, CliCall, Refused, Warned, case
from tests.urdf_edits import JOINT2_END as _JOINT2_END
from tests.urdf_edits import gazebo as _gazebo
from tests.urdf_edits import paper as _paper
from tests.urdf_edits import revolute as _revolute
from tests.urdf_edits import swap as _swap
from twolink_pin.errors import URDFError, URDFWarning

Thunk = Callable[[], Any]

_INERTIAL = ('<inertial><origin xyz="0.5 0 0"/><mass value="1"/>'
             '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>')


def _chain(n: int, joint_type: str = "continuous") -> str:
    """A serial chain of ``n`` moving joints."""
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>' if joint_type == "revolute" else ""
    links = "".join(f'<link name="l{i}">{_INERTIAL if i else ""}</link>' for i in range(n + 1))
    joints = "".join(f'<joint name="j{i}" type="{joint_type}"><parent link="l{i - 1}"/><child link="l{i}"/>'
                     f'<origin xyz="1 0 0"/><axis xyz="0 0 1"/>{limit}</joint>' for i in range(1, n + 1))
    return f'<robot name="chain">{links}{joints}</robot>'


def _leaves(n: int, on: str = "l1") -> str:
    """A one-joint arm with ``n`` massless leaf links fixed to link ``on``."""
    leaves = "".join(f'<link name="leaf{i}"/><joint name="fix{i}" type="fixed"><parent link="{on}"/>'
                     f'<child link="leaf{i}"/></joint>' for i in range(n))
    return _chain(1).replace("</robot>", leaves + "</robot>")


def _write(tmp: Path, text: str | bytes, name: str = "arm.urdf") -> Path:
    path = tmp / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def _load(source: object, **kwargs: Any) -> Thunk:
    def run() -> Any:
        from twolink_pin import load_arm

        return load_arm(source, **kwargs)  # type: ignore[arg-type]

    return run


def _read(text: str, **kwargs: Any) -> Thunk:
    def run() -> Any:
        from twolink_pin.urdf_io.reader import read_urdf

        return read_urdf(text, "hostile.urdf", **kwargs)

    return run


def _info(tmp: Path, text: str | bytes, names: tuple[str, ...] = (), ok: bool = False) -> CliCall:
    _write(tmp, text)
    return CliCall(("info", "arm.urdf"), names, ok=ok)


def _nv(n: int) -> Callable[[Any], None]:
    def check(arm: Any) -> None:
        assert arm.nv == n, arm.nv

    return check


# ---------------------------------------------------------------- 1: long chains
for _n in (129, 300, 1000, 5000):
    @case(f"urdf/chain-{_n}-continuous", 1, Refused(URDFError, (f"{_n} moving joints", "max_joints")))
    def _long_chain(tmp: Path, n: int = _n) -> Thunk:
        return _load(_chain(n))


@case("urdf/chain-400-revolute-file", 1, Refused(URDFError, ("arm.urdf", "400 moving joints", "max_joints")))
def _long_revolute_chain(tmp: Path) -> Thunk:
    return _load(_write(tmp, _chain(400, "revolute")))


@case("urdf/chain-2000-read-urdf", 1, Refused(URDFError, ("2000 moving joints",)))
def _long_chain_read(tmp: Path) -> Thunk:
    return _read(_chain(2000))


@case("urdf/chain-160-max-joints-raised", 1, Accepted(_nv(160)))
def _raised_cap(tmp: Path) -> Thunk:
    return _load(_chain(160), max_joints=200)


@case("urdf/chain-128-at-the-cap", 1, Accepted(_nv(128)))
def _at_cap(tmp: Path) -> Thunk:
    return _load(_chain(128))


@case("urdf/chain-300-cap-raised-too-little", 1, Refused(URDFError, ("300 moving joints", "max_joints = 299")))
def _cap_short(tmp: Path) -> Thunk:
    return _load(_chain(300), max_joints=299)


@case("urdf/fixed-chain-25000-elements", 1, Refused(URDFError, ("20000",)))
def _fixed_chain(tmp: Path) -> Thunk:
    return _load(_chain(12_500, "fixed").replace('type="fixed"><parent link="l0"', 'type="continuous"><parent '
                                                                                      'link="l0"', 1))


@case("urdf/cli-chain-5000", 1)
def _cli_chain(tmp: Path) -> CliCall:
    return _info(tmp, _chain(5000), ("arm.urdf", "5000 moving joints", "max_joints"))


# ---------------------------------------------------------------- 2: nesting
def _nested(depth: int, inside: str = "robot") -> str:
    core = "<x>" * depth + "</x>" * depth
    if inside == "link":
        return _chain(1).replace('<link name="l1">', f'<link name="l1">{core}', 1)
    return _chain(1).replace("</robot>", core + "</robot>")


for _depth in (65, 1100, 20_000):
    @case(f"urdf/nesting-{_depth}", 2, Refused(URDFError, ("nest", "64")))
    def _deep(tmp: Path, depth: int = _depth) -> Thunk:
        return _load(_nested(depth))


@case("urdf/nesting-1100-inside-a-link", 2, Refused(URDFError, ("nest",)))
def _deep_link(tmp: Path) -> Thunk:
    return _read(_nested(1100, "link"))


@case("urdf/nesting-60-accepted", 2, Accepted(_nv(1)))
def _shallow(tmp: Path) -> Thunk:
    return _load(_nested(60))


@case("urdf/cli-nesting-5000", 2)
def _cli_deep(tmp: Path) -> CliCall:
    return _info(tmp, _nested(5000), ("arm.urdf", "nest"))


# ---------------------------------------------------------------- 3: reading before checking
@case("urdf/dev-zero", 3, Refused(URDFError, ("/dev/zero", "not a regular file")))
def _dev_zero(tmp: Path) -> Thunk:
    return _load("/dev/zero")


@case("urdf/fifo", 3, Refused(URDFError, ("pipe.urdf", "not a regular file")))
def _fifo(tmp: Path) -> Thunk:
    os.mkfifo(tmp / "pipe.urdf")
    return _load(str(tmp / "pipe.urdf"))


@case("urdf/symlink-to-dev-zero", 3, Refused(URDFError, ("zero.urdf", "not a regular file")))
def _zero_link(tmp: Path) -> Thunk:
    os.symlink("/dev/zero", tmp / "zero.urdf")
    return _load(tmp / "zero.urdf")


@case("urdf/directory", 3, Refused(URDFError, ("folder.urdf", "is a directory")))
def _directory(tmp: Path) -> Thunk:
    (tmp / "folder.urdf").mkdir()
    return _load(str(tmp / "folder.urdf"))


for _size in (50_000_001, 4 << 30):
    @case(f"urdf/sparse-{_size}", 3, Refused(URDFError, ("huge.urdf", f"is {_size} bytes")))
    def _sparse(tmp: Path, size: int = _size) -> Thunk:
        with open(tmp / "huge.urdf", "wb") as fh:
            fh.truncate(size)
        return _load(tmp / "huge.urdf")


@case("urdf/utf16-file", 3, Refused(URDFError, ("wide.urdf", "not UTF-8")))
def _utf16(tmp: Path) -> Thunk:
    return _load(_write(tmp, _paper().encode("utf-16"), "wide.urdf"))


@case("urdf/utf8-bom-accepted", 3, Accepted(_nv(2)))
def _bom(tmp: Path) -> Thunk:
    return _load(_write(tmp, b"\xef\xbb\xbf" + _paper().encode(), "bom.urdf"))


@case("urdf/cli-fifo", 3)
def _cli_fifo(tmp: Path) -> CliCall:
    os.mkfifo(tmp / "pipe.urdf")
    return CliCall(("info", "pipe.urdf"), ("pipe.urdf", "not a regular file"))


@case("urdf/cli-dev-zero", 3)
def _cli_zero(tmp: Path) -> CliCall:
    return CliCall(("info", "/dev/zero"), ("/dev/zero", "not a regular file"))


@case("urdf/cli-sparse-60mb", 3)
def _cli_sparse(tmp: Path) -> CliCall:
    with open(tmp / "arm.urdf", "wb") as fh:
        fh.truncate(60_000_000)
    return CliCall(("info", "arm.urdf"), ("arm.urdf", "60000000 bytes"))


# ---------------------------------------------------------------- 4: many leaf links
@case("urdf/leaves-100000", 4, Refused(URDFError, ("100002 links", "20000")), time_ceiling=60.0)
def _leaves_100k(tmp: Path) -> Thunk:
    return _load(_leaves(100_000))


@case("urdf/leaves-9990-on-the-tip", 4, Accepted(_nv(1)), time_ceiling=60.0)
def _leaves_10k(tmp: Path) -> Thunk:
    return _load(_leaves(9_990))


@case("urdf/leaves-9990-on-the-root", 4, Accepted(lambda d: None if len(d.joints) == 1
                                                  else (_ for _ in ()).throw(AssertionError(d.joints))),
      time_ceiling=60.0)
def _leaves_root(tmp: Path) -> Thunk:
    return _read(_leaves(9_990, on="l0"))


@case("urdf/cli-leaves-100000", 4)
def _cli_leaves(tmp: Path) -> CliCall:
    return _info(tmp, _leaves(100_000), ("arm.urdf", "20000"))


# ---------------------------------------------------------------- 5: number syntax
_MASS = '<mass value="1.0" />'
_NUMBERS = {
    "underscore": "2_000", "spaces-around": " 2 ", "fullwidth": "\uff12", "trailing-nbsp": "2\u00a0",
    "leading-nbsp": "\u00a02", "arabic-indic": "\u0662", "hex": "0x10", "inf": "inf", "nan": "nan",
    "overflow": "1e400", "comma": "1,5", "thin-space": "2\u2009", "trailing-tab": "2&#9;",
}
for _label, _text in _NUMBERS.items():
    @case(f"urdf/number-mass-{_label}", 5, Refused(URDFError, ("link 'link1' mass value=",)))
    def _bad_mass(tmp: Path, text: str = _text) -> Thunk:
        return _load(_swap(_MASS, f'<mass value="{text}" />'))

_ORIGIN = '<origin xyz="1.0 0.0 0.0" rpy="0.0 0.0 0.0" />\n    <axis'
for _label, _xyz in {"underscore": "1_0 0 0", "nbsp-separated": "1.0\u00a00.0 0.0",
                     "fullwidth": "\uff11 0 0", "nan": "nan 0 0", "four-numbers": "1 0 0 0"}.items():
    @case(f"urdf/number-origin-{_label}", 5, Refused(URDFError, ("joint 'joint2' origin xyz=",)))
    def _bad_origin(tmp: Path, xyz: str = _xyz) -> Thunk:
        return _read(_swap(_ORIGIN, f'<origin xyz="{xyz}" rpy="0.0 0.0 0.0" />\n    <axis'))


@case("urdf/number-inertial-com-underscore", 5, Refused(URDFError, ("link 'link2' inertial origin xyz='0_5'",)))
def _bad_com(tmp: Path) -> Thunk:
    text = _paper()
    second = text.index('<link name="link2">')
    return _load(text[:second] + text[second:].replace('<origin xyz="0.5 0.0', '<origin xyz="0_5 0.0', 1))


@case("urdf/number-spring-underscore", 5, Refused(URDFError, ("joint 'joint1' spring springStiffness='1_0'",)))
def _bad_spring(tmp: Path) -> Thunk:
    return _load(_swap("</robot>", '<gazebo reference="joint1"><springStiffness>1_0</springStiffness></gazebo>'
                                   "</robot>"))


@case("urdf/number-damping-trailing-space", 5, Refused(URDFError, ("joint 'joint1' dynamics damping='0.5 '",)))
def _bad_damping(tmp: Path) -> Thunk:
    return _load(_swap('<axis xyz="0.0 0.0 1.0" />', '<axis xyz="0.0 0.0 1.0" /><dynamics damping="0.5 "/>'))


@case("urdf/number-mimic-multiplier-underscore", 5, Refused(URDFError, ("joint 'joint2' mimic multiplier='2_0'",)))
def _bad_mimic(tmp: Path) -> Thunk:
    return _load(_swap('<axis xyz="0.0 0.0 1.0" />\n  </joint>\n  <joint name="tip_joint"',
                       '<axis xyz="0.0 0.0 1.0" /><mimic joint="joint1" multiplier="2_0"/>\n  </joint>\n'
                       '  <joint name="tip_joint"'))


def _mass_is(value: float) -> Callable[[Any], None]:
    def check(arm: Any) -> None:
        mass = arm.describe()[0].mass
        assert math.isclose(mass, value, rel_tol=1e-15), (mass, value)

    return check


for _label, _text, _value in (("plus", "+1", 1.0), ("leading-dot", ".5", 0.5), ("trailing-dot", "1.", 1.0),
                              ("exponent", "1e3", 1000.0), ("leading-space", " 2", 2.0),
                              ("leading-zeros", "0003", 3.0), ("capital-exponent", "2.5E-1", 0.25)):
    @case(f"urdf/number-mass-{_label}-accepted", 5, Accepted(_mass_is(_value)))
    def _good_mass(tmp: Path, text: str = _text) -> Thunk:
        return _load(_swap(_MASS, f'<mass value="{text}" />'))


@case("urdf/cli-number-underscore", 5)
def _cli_number(tmp: Path) -> CliCall:
    return _info(tmp, _swap(_MASS, '<mass value="2_000" />'), ("arm.urdf", "link 'link1' mass value='2_000'"))


@case("urdf/cli-number-fullwidth-utf8", 5)
def _cli_fullwidth(tmp: Path) -> CliCall:
    return _info(tmp, _swap(_MASS, '<mass value="\uff12" />').encode("utf-8"), ("arm.urdf", "mass value="))


# ---------------------------------------------------------------- 6: overflow
_INERTIA = '<inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0" />'


@case("urdf/overflow-mass-1e308", 6, Refused(URDFError, ("overflow",)))
def _huge_mass(tmp: Path) -> Thunk:
    return _load(_swap(_MASS, '<mass value="1e308" />'))


@case("urdf/overflow-two-masses-sum", 6, Refused(URDFError, ("overflow",)))
def _huge_masses(tmp: Path) -> Thunk:
    return _load(_paper().replace(_MASS, '<mass value="1.7e308" />'))


@case("urdf/overflow-inertias-sum", 6, Refused(URDFError, ("overflow",)))
def _huge_inertia(tmp: Path) -> Thunk:
    return _load(_paper().replace(_INERTIA, '<inertia ixx="0" ixy="0" ixz="0" iyy="1.7e308" iyz="0" izz="1.7e308" />'))


@case("urdf/overflow-inertia-1e308-is-an-arm", 6, Accepted(lambda arm: None if math.isfinite(arm.mass_matrix(
    [0.0, 0.0])[0, 0]) else (_ for _ in ()).throw(AssertionError("mass matrix not finite"))))
def _big_inertia(tmp: Path) -> Thunk:
    """One huge but finite inertia is an absurd arm, not an overflow: accepted, finite."""
    return _load(_swap(_INERTIA, '<inertia ixx="0" ixy="0" ixz="0" iyy="1e308" iyz="0" izz="1e308" />'))


@case("urdf/overflow-origin-1e308", 6, Refused(URDFError, ("overflow",)))
def _huge_origin(tmp: Path) -> Thunk:
    return _load(_swap(_ORIGIN, '<origin xyz="1e308 0.0 0.0" rpy="0.0 0.0 0.0" />\n    <axis'))


@case("urdf/cli-overflow-mass", 6)
def _cli_overflow(tmp: Path) -> CliCall:
    return _info(tmp, _swap(_MASS, '<mass value="1e308" />'), ("arm.urdf", "overflow"))


# ---------------------------------------------------------------- 7: odd sources
@case("urdf/nul-in-text", 7, Refused(URDFError, ("NUL",)))
def _nul_text(tmp: Path) -> Thunk:
    return _load(_paper().replace("<link", "<li\0nk", 1))


@case("urdf/nul-in-path", 7, Refused(URDFError, ("NUL",)))
def _nul_path(tmp: Path) -> Thunk:
    return _load("arm\0.urdf")


@case("urdf/nul-in-file", 7, Refused(URDFError, ("arm.urdf", "not well-formed")))
def _nul_file(tmp: Path) -> Thunk:
    return _load(_write(tmp, _paper().replace("<link", "<li\0nk", 1)))


for _pattern in ("**", "*", "../x", "ur?", "[u]r5", "ur5\0", "", "ur5/../../x"):
    @case(f"urdf/erd-{_pattern.encode('unicode_escape').decode() or 'empty'}", 7, Refused(URDFError, ("erd:",)))
    def _erd(tmp: Path, pattern: str = _pattern) -> Thunk:
        return _load(f"erd:{pattern}")


@case("urdf/cli-erd-star", 7)
def _cli_erd(tmp: Path) -> CliCall:
    return CliCall(("info", "erd:*"), ("erd:*", "literally"))


@case("urdf/cli-erd-starstar", 7)
def _cli_erd2(tmp: Path) -> CliCall:
    return CliCall(("info", "erd:**"), ("erd:**",))


# ---------------------------------------------------------------- 8: silently accepted


_SILENT: dict[str, tuple[Callable[[], str], tuple[str, ...]]] = {
    "two-spring-blocks": (lambda: _gazebo('<gazebo reference="joint1"><springStiffness>5</springStiffness></gazebo>',
                                          '<gazebo reference="joint1"><springStiffness>9</springStiffness></gazebo>'),
                          ("joint 'joint1'", "two <gazebo")),
    "two-blocks-split-tags": (lambda: _gazebo('<gazebo reference="joint2"><springReference>1</springReference>'
                                              '</gazebo><gazebo reference="joint2"><springStiffness>3'
                                              "</springStiffness></gazebo>"), ("joint 'joint2'", "two <gazebo")),
    "stiffness-then-minus-99": (lambda: _gazebo('<gazebo reference="joint1"><springStiffness>5</springStiffness>'
                                                "<springStiffness>-99</springStiffness></gazebo>"),
                                ("joint 'joint1'", "2 <springStiffness>")),
    "two-references": (lambda: _gazebo('<gazebo reference="joint2"><springReference>0</springReference>'
                                       "<springReference>3</springReference></gazebo>"),
                       ("joint 'joint2'", "2 <springReference>")),
    "two-dynamics": (lambda: _swap(_JOINT2_END, '<axis xyz="0.0 0.0 1.0" /><dynamics damping="1"/><dynamics '
                                                'damping="9"/>\n  </joint>\n  <joint name="tip_joint"'),
                     ("joint 'joint2'", "2 <dynamics>")),
    "lower-above-upper": (lambda: _revolute("2", "-2"), ("joint 'joint2'", "lower='2'", "upper='-2'")),
    "lower-above-upper-by-a-hair": (lambda: _revolute("0.5000001", "0.5"), ("joint 'joint2'", "lower=")),
    "triangle-moved-body": (lambda: _swap(_INERTIA, '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" '
                                                    'izz="1" />'), ("joint 'joint1'", "triangle inequality")),
    "triangle-rotated": (lambda: _swap(_INERTIA, '<inertia ixx="0.6" ixy="0.4" ixz="0" iyy="0.6" iyz="0" izz="1.3" '
                                                 '/>'), ("joint 'joint1'", "triangle inequality")),
    "nan-visual-origin": (lambda: _swap('<origin xyz="0.0 0.0 -0.05"', '<origin xyz="0.0 nan -0.05"'),
                          ("link 'base_link' visual", "origin xyz='nan'")),
    "inf-visual-rpy": (lambda: _swap('<origin xyz="0.0 0.0 -0.05" rpy="0.0 0.0 0.0"',
                                     '<origin xyz="0.0 0.0 -0.05" rpy="0.0 inf 0.0"'),
                       ("link 'base_link' visual", "rpy='inf'")),
    "nan-collision-origin": (lambda: _swap('<link name="shoulder" />', '<link name="shoulder"><collision><origin '
                                           'xyz="NaN 0 0"/><geometry><sphere radius="0.1"/></geometry></collision>'
                                           "</link>"), ("link 'shoulder' collision", "xyz='NaN'")),
    "nan-inertial-origin": (lambda: _swap('<origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0" />\n      <mass',
                                          '<origin xyz="0.5 0.0 0.0" rpy="nan 0.0 0.0" />\n      <mass'),
                            ("link 'link1' inertial origin", "rpy='nan'")),
    "inf-joint-origin": (lambda: _swap(_ORIGIN, '<origin xyz="1.0 0.0 -inf" rpy="0.0 0.0 0.0" />\n    <axis'),
                         ("joint 'joint2' origin", "xyz='-inf'")),
    "inertial-without-mass": (lambda: _swap(_MASS, ""), ("link 'link1'", "no <mass>")),
    "inertia-without-izz": (lambda: _swap(' izz="1.0" />', " />"), ("link 'link1' inertia", "'izz'")),
    "cylinder-without-length": (lambda: _swap('<cylinder radius="0.06" length="0.08" />', '<cylinder radius="0.06" '
                                              '/>'), ("link 'link1' visual", "'length'")),
    "revolute-limit-without-velocity": (lambda: _swap('effort="1" velocity="1"/>', 'effort="1"/>',
                                                      _revolute("-1", "1")), ("joint 'joint2' limit", "'velocity'")),
    "two-shapes": (lambda: _swap('<sphere radius="0.04" />', '<sphere radius="0.04" /><box size="1 1 1"/>'),
                   ("link 'tip' visual", "2 shapes")),
}
for _label, (_make, _names) in _SILENT.items():
    @case(f"urdf/silent-{_label}", 8, Refused(URDFError, _names))
    def _silent(tmp: Path, make: Callable[[], str] = _make) -> Thunk:
        return _load(make())


def _mimic() -> str:
    return _swap(_JOINT2_END, '<axis xyz="0.0 0.0 1.0" /><mimic joint="joint1" multiplier="2"/>\n  </joint>\n'
                              '  <joint name="tip_joint"')


@case("urdf/silent-mimic-warned", 8, Warned(URDFWarning, ("joint 'joint2'", "<mimic joint='joint1'>", "ignored")))
def _mimic_case(tmp: Path) -> Thunk:
    return _load(_mimic())


@case("urdf/silent-mimic-read-urdf", 8, Warned(URDFWarning, ("joint 'joint2'", "mimic")))
def _mimic_read(tmp: Path) -> Thunk:
    return _read(_mimic())


@case("urdf/silent-triangle-part-warned", 8, Warned(URDFWarning, ("link 'sensor'", "triangle inequality")))
def _triangle_part(tmp: Path) -> Thunk:
    sensor = ('<link name="sensor"><inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" '
              'iyz="0" izz="1e-5"/></inertial></link><joint name="sensor_fix" type="fixed"><parent link="link1"/>'
              '<child link="sensor"/></joint></robot>')
    body = _swap(_INERTIA, '<inertia ixx="0.5" ixy="0" ixz="0" iyy="1" iyz="0" izz="1" />')
    return _load(_swap("</robot>", sensor, body))


@case("urdf/cli-two-stiffness-tags", 8)
def _cli_two_tags(tmp: Path) -> CliCall:
    return _info(tmp, _SILENT["stiffness-then-minus-99"][0](), ("arm.urdf", "2 <springStiffness>"))


@case("urdf/cli-nan-visual-origin", 8)
def _cli_nan_visual(tmp: Path) -> CliCall:
    return _info(tmp, _SILENT["nan-visual-origin"][0](), ("arm.urdf", "visual", "nan"))


@case("urdf/cli-mimic-warns-and-runs", 8)
def _cli_mimic(tmp: Path) -> CliCall:
    return _info(tmp, _mimic(), ok=True)


# ---------------------------------------------------------------- 9: meshes out of the package
MARKER = "not-for-the-page-5b0e"
TRIANGLE = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n"


def _mesh_urdf(*filenames: str) -> str:
    visuals = "".join(f'<visual><geometry><mesh filename="{f}"/></geometry></visual>' for f in filenames)
    return _chain(1).replace(f'<link name="l1">{_INERTIAL}', f'<link name="l1">{_INERTIAL}{visuals}', 1)


def _package(tmp: Path, *filenames: str) -> Path:
    """tmp/robot/{arm.urdf, meshes/part.obj}, tmp/secret/key.obj; the URDF path."""
    (tmp / "robot" / "meshes").mkdir(parents=True)
    (tmp / "robot" / "meshes" / "part.obj").write_text(TRIANGLE)
    (tmp / "secret").mkdir()
    (tmp / "secret" / "key.obj").write_text(f"{TRIANGLE}# {MARKER}\n")
    return _write(tmp / "robot", _mesh_urdf("meshes/part.obj", *(f.format(tmp=tmp) for f in filenames)))


_OUTSIDE = {
    "package-dotdot": "package://../secret/key.obj",
    "package-deep-dotdot": "package://robot/../../secret/key.obj",
    "relative-dotdot": "meshes/../../secret/key.obj",
    "absolute": "{tmp}/secret/key.obj",
    "file-url": "file://{tmp}/secret/key.obj",
    "etc-passwd": "/etc/passwd",
    "http": "http://127.0.0.1:9/key.obj",
}
for _label, _filename in _OUTSIDE.items():
    @case(f"urdf/mesh-{_label}", 9, Warned(URDFWarning, ("mesh", "left out")))
    def _outside(tmp: Path, filename: str = _filename) -> Thunk:
        return _load(_package(tmp, filename))


@case("urdf/mesh-symlink-out", 9, Warned(URDFWarning, ("'meshes/link.obj'", "outside the package folders")))
def _symlink_out(tmp: Path) -> Thunk:
    path = _package(tmp, "meshes/link.obj")
    os.symlink(tmp / "secret" / "key.obj", tmp / "robot" / "meshes" / "link.obj")
    return _load(path)


@case("urdf/mesh-symlinked-folder-out", 9, Warned(URDFWarning, ("'package://robot/linked/key.obj'", "outside")))
def _folder_out(tmp: Path) -> Thunk:
    (tmp / "share").mkdir()
    path = _package(tmp, "package://robot/linked/key.obj")
    os.symlink(tmp / "robot", tmp / "share" / "robot")  # the package is share/robot
    os.symlink(tmp / "secret", tmp / "robot" / "linked")  # and a folder in it leads out
    return _load(path, package_dirs=[tmp / "share", tmp / "robot"])


@case("urdf/mesh-fifo", 9, Warned(URDFWarning, ("'meshes/pipe.obj'", "not a regular file")))
def _mesh_fifo(tmp: Path) -> Thunk:
    path = _package(tmp, "meshes/pipe.obj")
    os.mkfifo(tmp / "robot" / "meshes" / "pipe.obj")
    return _load(path)


def _page_without_secret(value: Any) -> None:
    page, messages = value
    payload = re.search(r'<script id="twolink-data" type="application/json">(.*?)</script>', page, re.DOTALL)
    assert payload is not None, "no data script in the page"
    blobs = [base64.b64decode(c) for c in json.loads(payload.group(1).replace("<\\/", "</"))["commands"]]
    assert not any(MARKER.encode() in b for b in blobs) and MARKER not in page, "the outside file is in the page"
    assert any(TRIANGLE.encode() in b for b in blobs), "the package's own mesh is missing"
    assert any("package://../secret/key.obj" in m for m in messages), messages


@case("urdf/mesh-export-html", 9, Accepted(_page_without_secret), produces=("page.html",))
def _export(tmp: Path) -> Thunk:
    path = _package(tmp, "package://../secret/key.obj")

    def run() -> tuple[str, list[str]]:
        from twolink_pin import load_arm, simulate
        from twolink_pin.viz import export_html

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            arm = load_arm(path)
        export_html(arm, simulate(arm, [0.3], [0.0], 0.2, samples=5), tmp / "page.html")
        return (tmp / "page.html").read_text(encoding="utf-8"), [str(w.message) for w in caught]

    return run


@case("urdf/mesh-inside-accepted", 9, Accepted(lambda arm: None if "part.obj" in arm.pinocchio_urdf
                                                else (_ for _ in ()).throw(AssertionError("mesh dropped"))))
def _inside(tmp: Path) -> Thunk:
    return _load(_package(tmp))


@case("urdf/cli-mesh-dotdot-warns-and-runs", 9)
def _cli_mesh(tmp: Path) -> CliCall:
    _package(tmp, "package://../secret/key.obj")
    return CliCall(("info", "robot/arm.urdf"), ok=True)


# ---------------------------------------------------------------- 21: an undeclared world
def _acrobot(xmlns: bool = True, declared: bool = False, child: bool = False) -> str:
    """A Drake-style acrobot written for the corpus: welded 2 m up to 'world'."""
    ns = ' xmlns="https://drake.mit.edu"' if xmlns else ""
    world = '<link name="world"/>' if declared else ""
    weld = ('<parent link="base_link"/><child link="world"/>' if child
            else '<parent link="world"/><child link="base_link"/>')
    upper = ('<inertial><origin xyz="0 0 -0.5"/><mass value="1"/>'
             '<inertia ixx="1" ixy="0" ixz="0" iyy="0.083" iyz="0" izz="1"/></inertial>')
    lower = upper.replace("-0.5", "-1").replace("0.083", "0.33")
    return (f'<?xml version="1.0"?><robot{ns} name="Acrobot">{world}<link name="base_link"/>'
            f'<link name="upper_link">{upper}</link><link name="lower_link">{lower}</link>'
            f'<joint name="base_weld" type="fixed">{weld}<origin xyz="0 0 2"/></joint>'
            '<joint name="shoulder" type="continuous"><parent link="base_link"/><child link="upper_link"/>'
            '<origin xyz="0 0.15 0"/><axis xyz="0 1 0"/><dynamics damping="0.1"/></joint>'
            '<joint name="elbow" type="continuous"><parent link="upper_link"/><child link="lower_link"/>'
            '<origin xyz="0 0.1 -1"/><axis xyz="0 1 0"/><dynamics damping="0.1"/></joint></robot>')


def _world_arm(arm: Any) -> None:
    assert arm.joint_names == ("shoulder", "elbow"), arm.joint_names
    shoulder = arm.joint_positions([0.0, 0.0])[0]
    assert abs(shoulder[2] - 2.0) < 1e-12, shoulder


@case("urdf/world-undeclared-drake-namespace", 21, Accepted(_world_arm))
def _world_drake(tmp: Path) -> Thunk:
    return _load(_write(tmp, _acrobot()))


@case("urdf/world-undeclared-plain", 21, Accepted(_world_arm))
def _world_plain(tmp: Path) -> Thunk:
    return _load(_acrobot(xmlns=False))


@case("urdf/world-declared-gazebo-style", 21, Accepted(_world_arm))
def _world_declared(tmp: Path) -> Thunk:
    return _load(_acrobot(declared=True))


@case("urdf/world-read-urdf-says-implicit", 21,
      Accepted(lambda d: None if (d.root_link, d.implicit_world) == ("world", True)
               else (_ for _ in ()).throw(AssertionError((d.root_link, d.implicit_world)))))
def _world_desc(tmp: Path) -> Thunk:
    return _read(_acrobot())


@case("urdf/world-as-a-child", 21, Refused(URDFError, ("base_weld", "child link 'world'")))
def _world_child(tmp: Path) -> Thunk:
    return _load(_acrobot(child=True))


@case("urdf/cli-world-undeclared", 21)
def _cli_world(tmp: Path) -> CliCall:
    return _info(tmp, _acrobot(), ok=True)


@case("urdf/cli-world-as-a-child", 21)
def _cli_world_child(tmp: Path) -> CliCall:
    return _info(tmp, _acrobot(child=True), ("arm.urdf", "child link 'world'"))
