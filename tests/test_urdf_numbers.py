"""URDF numbers are read exactly as the C++ parser under Pinocchio reads them (issue 12
item 5): every text the validator accepts, Pinocchio reads to the same value, and every
text Pinocchio cannot read (where it keeps 0 or drops the element) is refused, naming
the element and the attribute.  Pinocchio itself is the truth here, not the regex."""

from __future__ import annotations

import math
import re

import pinocchio as pin
import pytest

from twolink_pin import TwoLinkParameters, URDFError
from twolink_pin.urdf_io._native_output import capture_stderr
from twolink_pin.urdf_io.reader import read_urdf, urdf_number
from twolink_pin.urdf_io.writer import twolink_urdf

GOOD = twolink_urdf(TwoLinkParameters.paper("printed"))

TEXTS = ["1.5", "2_000", " 2 ", "\uff12", "2\u00a0", "\u00a02", "1e3", "+1", ".5", "1.", "0x10", "inf", "nan",
         "-inf", "Infinity", "1e400", "-1e400", "1e-400", " 2", "2 ", "1,5", "1.5.", "2abc", "", "\u0661", "1E3",
         "1d3", "00012", "1e", "e3", "+.5", "-.5e-1", "5e+2", "0x1p3", "2f", "2\u2009", "\u20032", "+-1", "-0",
         "1.e2", ".", "-", "&#9;2", "2&#9;", "&#10;3", "\u0032\u0338"]

# Where each number goes: (label, replaced text, replacement with {x}, how Pinocchio's model shows it)
PLACES = {
    "mass": ('<mass value="1.0" />', '<mass value="{x}" />', lambda m: m.inertias[1].mass),
    "izz": ('iyz="0.0" izz="1.0"', 'iyz="0.0" izz="{x}"', lambda m: m.inertias[1].inertia[2, 2]),
    "origin x": ('<origin xyz="1.0 0.0 0.0" rpy="0.0 0.0 0.0" />\n    <axis',
                 '<origin xyz="{x} 0.0 0.0" rpy="0.0 0.0 0.0" />\n    <axis',
                 lambda m: m.jointPlacements[2].translation[0]),
    "inertial com x": ('<origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0" />\n      <mass',
                       '<origin xyz="{x} 0.0 0.0" rpy="0.0 0.0 0.0" />\n      <mass',
                       lambda m: m.inertias[1].lever[0]),
}


def _pinocchio_reads(text: str, read) -> float | None:  # noqa: ANN001 -- a model accessor
    """What Pinocchio reads, or None when its parser reports an error (it may still build)."""
    try:
        with capture_stderr() as printed:
            model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError):
        return None
    return None if "Error" in printed.text else float(read(model))


def _urdf(place: str, x: str) -> str:
    old, new, _ = PLACES[place]
    assert old in GOOD
    return GOOD.replace(old, new.format(x=x), 1)


@pytest.mark.filterwarnings("ignore::twolink_pin.errors.URDFWarning")  # an izz of 1.5 breaks the triangle
@pytest.mark.parametrize("place", sorted(PLACES))
@pytest.mark.parametrize("x", TEXTS)
def test_the_validator_accepts_exactly_what_pinocchio_reads_the_same(place: str, x: str) -> None:
    text = _urdf(place, x)
    truth = _pinocchio_reads(text, PLACES[place][2])
    try:
        read_urdf(text, "t.urdf")
    except URDFError as err:
        refused = str(err)
    else:
        refused = ""
    if truth is None:
        assert refused, f"{x!r} in {place}: Pinocchio cannot read it, the validator accepted it"
    elif place in ("mass", "izz") and truth == 0.0 and _value(x) != 0.0:
        assert refused, f"{x!r} in {place}: Pinocchio reads 0, the validator accepted it"
    elif refused:  # a value the library refuses (a negative mass), never its syntax
        assert not re.search("is not a number|not finite|beyond the largest", refused), (x, truth, refused)
    else:
        assert _value(x, vector=place.endswith(" x")) == truth, (x, truth)


def _value(x: str, *, vector: bool = False) -> float:
    """The number an accepted text stands for (character references decoded as XML does;
    in a vector, its first component)."""
    decoded = x.replace("&#9;", "\t").replace("&#10;", "\n")
    if vector:
        decoded = next((p for p in decoded.split(" ") if p), "")
    value = urdf_number(decoded)
    return math.nan if value is None else value


@pytest.mark.parametrize(("x", "shown"), [("2_000", "'2_000'"), ("2\u00a0", r"'2\xa0'"), ("\uff12", "'\uff12'")])
def test_a_refusal_names_the_element_and_the_attribute(x: str, shown: str) -> None:
    with pytest.raises(URDFError, match=re.escape(f"link 'link1' mass value={shown} is not a number")):
        read_urdf(_urdf("mass", x), "t.urdf")
    with pytest.raises(URDFError, match=re.escape(f"link 'link1' inertia izz={shown} is not a number")):
        read_urdf(_urdf("izz", x), "t.urdf")


def test_overflow_and_infinity_are_named_as_such() -> None:
    with pytest.raises(URDFError, match=r"joint 'joint2' origin xyz='1e400' is beyond the largest double"):
        read_urdf(_urdf("origin x", "1e400"), "t.urdf")
    with pytest.raises(URDFError, match=r"link 'link1' mass value='inf' is not finite"):
        read_urdf(_urdf("mass", "inf"), "t.urdf")


def test_vectors_split_on_ascii_spaces_only() -> None:
    nbsp = GOOD.replace('<origin xyz="1.0 0.0 0.0" rpy="0.0 0.0 0.0" />\n    <axis',
                        '<origin xyz="1.0\u00a00.0 0.0" rpy="0.0 0.0 0.0" />\n    <axis', 1)
    with pytest.raises(URDFError, match=r"joint 'joint2' origin xyz='1.0\\xa00.0' is not a number"):
        read_urdf(nbsp, "t.urdf")
    padded = GOOD.replace('<axis xyz="0.0 0.0 1.0" />', '<axis xyz="  0.0 0.0   1.0 " />', 1)
    assert read_urdf(padded, "t.urdf").joints[0].axis == (0.0, 0.0, 1.0)  # Pinocchio reads it too


def test_spring_tags_take_the_same_syntax() -> None:
    tagged = GOOD.replace("</robot>", '<gazebo reference="joint1"><springStiffness>\n  2_000\n</springStiffness>'
                                      "</gazebo></robot>")
    with pytest.raises(URDFError, match=r"joint 'joint1' spring springStiffness='2_000' is not a number"):
        read_urdf(tagged, "t.urdf")
    pretty = tagged.replace("2_000", "2000")
    spring = read_urdf(pretty, "t.urdf").joints[0].spring
    assert spring is not None and spring.stiffness == 2000.0
