"""TwoLinkParameters and Spring validate themselves on construction."""

from __future__ import annotations

import math

import pytest

from twolink_pin import ParameterError, PhysicsWarning, Spring, TwoLinkError, TwoLinkParameters

GOOD = dict(l1=1.0, l2=1.0, m1=1.0, m2=1.0, lc1=0.5, lc2=0.5, I1=0.1, I2=0.1)


def test_paper_printed_reading_is_section_5() -> None:
    p = TwoLinkParameters.paper("printed")
    assert (p.l1, p.l2, p.m1, p.m2, p.lc1, p.lc2, p.I1, p.I2, p.g) == (1, 1, 1, 1, 0.5, 0.5, 1, 1, 9.8)


def test_paper_means_the_slender_rod_reading_the_results_came_from() -> None:
    assert TwoLinkParameters.paper() == TwoLinkParameters.paper("slender-rod")
    assert TwoLinkParameters.paper().I1 == 1.0 / 12.0


@pytest.mark.parametrize("reading", ["printed", "slender-rod", "point-mass"])
def test_a_paper_reading_is_labelled_by_its_name(reading: str) -> None:
    assert TwoLinkParameters.paper(reading).label() == f"paper:{reading}"  # type: ignore[arg-type]


def test_other_parameters_are_labelled_by_their_values() -> None:
    moved = TwoLinkParameters.paper().replace(g=9.81)  # the paper's g is 9.8
    assert moved.label() == ("parameters (l1=1, l2=1, m1=1, m2=1, lc1=0.5, lc2=0.5, I1=0.0833333, I2=0.0833333, "
                             "g=9.81)")
    assert TwoLinkParameters(**GOOD).label().startswith("parameters (l1=1, ") and "I1=0.1," in TwoLinkParameters(
        **GOOD).label()


def test_paper_slender_rod_reading_is_ml2_over_12() -> None:
    p = TwoLinkParameters.paper("slender-rod")
    assert p.I1 == pytest.approx(1.0 / 12.0, rel=1e-15) and p.I2 == pytest.approx(1.0 / 12.0, rel=1e-15)


def test_paper_point_mass_reading_has_no_inertia() -> None:
    p = TwoLinkParameters.paper("point-mass")
    assert p.I1 == 0.0 and p.I2 == 0.0


def test_unknown_inertia_reading_is_refused() -> None:
    with pytest.raises(ParameterError, match="inertia reading must be one of printed"):
        TwoLinkParameters.paper("hollow")  # type: ignore[arg-type]


def test_default_gravity_is_9_81() -> None:
    assert TwoLinkParameters(**GOOD).g == 9.81


@pytest.mark.parametrize("name", ["l1", "l2", "m1", "m2"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_length_or_mass_is_refused(name: str, value: float) -> None:
    with pytest.raises(ParameterError, match=rf"{name} must be finite and > 0 (m|kg), got {value}") as info:
        TwoLinkParameters(**{**GOOD, name: value})
    assert info.value.name == name and info.value.value == value


@pytest.mark.parametrize("name", ["I1", "I2", "g"])
def test_negative_inertia_or_gravity_is_refused(name: str) -> None:
    with pytest.raises(ParameterError, match=rf"{name} must be finite and >= 0 "):
        TwoLinkParameters(**{**GOOD, name: -0.1})


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("name", ["l1", "lc2", "I1", "g"])
def test_non_finite_values_are_refused(name: str, bad: float) -> None:
    with pytest.raises(ParameterError, match=rf"{name} must be finite"):
        TwoLinkParameters(**{**GOOD, name: bad})


def test_non_numeric_value_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"m1 must be a number \[kg\], got 'heavy'"):
        TwoLinkParameters(**{**GOOD, "m1": "heavy"})  # type: ignore[arg-type]


def test_centre_of_mass_off_the_link_warns() -> None:
    with pytest.warns(PhysicsWarning, match=r"lc1 = 1.5 m puts the centre of mass off the link"):
        TwoLinkParameters(**{**GOOD, "lc1": 1.5})


def test_parameters_are_frozen() -> None:
    p = TwoLinkParameters(**GOOD)
    with pytest.raises(AttributeError):
        p.m1 = 2.0  # type: ignore[misc]


def test_replace_validates_and_names_unknown_fields() -> None:
    p = TwoLinkParameters(**GOOD)
    assert p.replace(m2=3.0).m2 == 3.0
    with pytest.raises(ParameterError, match="unknown parameter"):
        p.replace(mass=3.0)
    with pytest.raises(ParameterError, match="m2 must be finite and > 0 kg"):
        p.replace(m2=0.0)


def test_spring_refuses_negative_stiffness() -> None:
    with pytest.raises(ParameterError, match=r"stiffness must be finite and >= 0 N m/rad, got -1.0"):
        Spring(-1.0)


def test_spring_refuses_non_finite_rest_angle() -> None:
    with pytest.raises(ParameterError, match="rest_angle must be finite"):
        Spring(1.0, math.nan)


def test_spring_torque_restores_towards_rest_angle() -> None:
    s = Spring(10.0, 0.5)
    assert s.torque(0.7) == pytest.approx(-2.0)
    assert s.torque(0.3) == pytest.approx(2.0)
    assert s.energy(0.7) == pytest.approx(0.2)


def test_every_error_is_a_twolink_error() -> None:
    with pytest.raises(TwoLinkError):
        Spring(-2.0)
