"""Physical parameters of the planar two-link arm and of its torsion springs.

All values are SI: lengths [m], masses [kg], inertias [kg m^2], gravity [m/s^2],
stiffness [N m/rad], angles [rad].  Both classes are frozen and validate themselves on
construction, so an instance that exists is a valid one.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, fields
from typing import Literal

from ..checks import nonnegative, positive, real
from ..errors import ParameterError, PhysicsWarning
from .passive import Spring  # noqa: F401 - its home is passive; importable from here as before

InertiaReading = Literal["printed", "slender-rod", "point-mass"]

#: The readings of the paper's Section 5 inertia that :meth:`TwoLinkParameters.paper`
#: understands.  "printed" takes I1 = I2 = 1.0 kg m^2 as the text says; "slender-rod"
#: takes a uniform rod's centroidal inertia m l^2 / 12; "point-mass" takes I = 0 (all of
#: a link's mass at its centre).  Which one reproduces the paper's figures is decided by
#: running them all (``twolink reproduce``), not assumed.
INERTIA_READINGS: tuple[InertiaReading, ...] = ("printed", "slender-rod", "point-mass")

#: The reading ``TwoLinkParameters.paper()`` and the CLI's ``paper`` mean: the arm the
#: paper's results came from.  ``twolink reproduce`` shows it is the slender-rod reading
#: (its search of readings and tolerances finds the paper's numbers only there); the
#: printed I = 1 kg m^2 is ``paper("printed")``, ``paper:printed`` on the command line.
PAPER_READING: InertiaReading = "slender-rod"


def inertia_reading(text: str) -> InertiaReading:
    """``text`` as one of :data:`INERTIA_READINGS`, else :class:`ParameterError` naming them."""
    for reading in INERTIA_READINGS:
        if text == reading:
            return reading
    raise ParameterError(
        f"inertia reading must be one of {', '.join(INERTIA_READINGS)}; got {text!r}",
        name="inertia",
        value=text,
    )


#: Each field's check and unit: lengths and masses > 0, inertias and gravity >= 0.
_CHECKS = {"l1": (positive, "m"), "l2": (positive, "m"), "m1": (positive, "kg"), "m2": (positive, "kg"),
           "lc1": (real, "m"), "lc2": (real, "m"), "I1": (nonnegative, "kg m^2"), "I2": (nonnegative, "kg m^2"),
           "g": (nonnegative, "m/s^2")}


@dataclass(frozen=True)
class TwoLinkParameters:
    """Geometry and inertia of the planar two-link arm of docs/model.md §1.

    q1 is link 1's angle from the horizontal, q2 link 2's angle relative to link 1; the
    arm moves in a vertical plane with gravity ``g`` pointing down.

    Attributes:
        l1: Length of link 1 [m], > 0.
        l2: Length of link 2 [m], > 0.
        m1: Mass of link 1 [kg], > 0.
        m2: Mass of link 2 [kg], > 0.
        lc1: Distance from joint 1 to link 1's centre of mass [m].
        lc2: Distance from joint 2 to link 2's centre of mass [m].
        I1: Link 1's centroidal moment of inertia about the joint axis [kg m^2], >= 0.
        I2: Link 2's centroidal moment of inertia about the joint axis [kg m^2], >= 0.
        g: Magnitude of gravity [m/s^2], >= 0.
    """

    l1: float
    l2: float
    m1: float
    m2: float
    lc1: float
    lc2: float
    I1: float
    I2: float
    g: float = 9.81

    def __post_init__(self) -> None:
        for name, (check, unit) in _CHECKS.items():
            object.__setattr__(self, name, check(getattr(self, name), name, unit, error=ParameterError))
        for lc, length in (("lc1", "l1"), ("lc2", "l2")):
            if not 0.0 <= getattr(self, lc) <= getattr(self, length):
                warnings.warn(
                    f"{lc} = {getattr(self, lc)!r} m puts the centre of mass off the link "
                    f"(0 <= {lc} <= {length} = {getattr(self, length)!r} m expected)",
                    PhysicsWarning,
                    stacklevel=3,
                )

    @classmethod
    def paper(cls, inertia: InertiaReading = PAPER_READING) -> TwoLinkParameters:
        """The arm of the paper's Section 5: unit lengths and masses, lc = l/2, g = 9.8.

        Args:
            inertia: How to read the inertia, one of :data:`INERTIA_READINGS`:
                ``"slender-rod"`` (I = m l^2 / 12, the default: the reading the paper's
                results came from, :data:`PAPER_READING`), ``"printed"`` (I = 1.0 kg m^2,
                as Section 5 says) or ``"point-mass"`` (I = 0).
        """
        l1 = l2 = 1.0
        m1 = m2 = 1.0
        reading = inertia_reading(inertia)  # ParameterError for any other value
        if reading == "printed":
            i1 = i2 = 1.0
        elif reading == "slender-rod":
            i1, i2 = m1 * l1**2 / 12.0, m2 * l2**2 / 12.0
        else:  # "point-mass"
            i1 = i2 = 0.0
        return cls(l1=l1, l2=l2, m1=m1, m2=m2, lc1=0.5 * l1, lc2=0.5 * l2, I1=i1, I2=i2, g=9.8)

    def label(self) -> str:
        """A name for these parameters: ``"paper:READING"`` when they are exactly one of
        the paper's readings (:meth:`paper`), else ``"parameters (l1=..., ..., g=...)"``
        with every value (lengths [m], masses [kg], inertias [kg m^2], g [m/s^2])."""
        for reading in INERTIA_READINGS:
            if self == TwoLinkParameters.paper(reading):
                return f"paper:{reading}"
        return "parameters (" + ", ".join(f"{f.name}={getattr(self, f.name):.6g}" for f in fields(self)) + ")"

    def replace(self, **changes: float) -> TwoLinkParameters:
        """A copy with some fields changed (validated like a new instance)."""
        values = {field.name: getattr(self, field.name) for field in fields(self)}
        unknown = set(changes) - set(values)
        if unknown:
            raise ParameterError(
                f"unknown parameter(s) {', '.join(sorted(unknown))}; "
                f"expected some of {', '.join(values)}",
                name=sorted(unknown)[0],
            )
        values.update(changes)
        return TwoLinkParameters(**values)
