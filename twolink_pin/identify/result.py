"""What an identification returns: the estimates with their standard errors, the rest
angles, the conditioning, a printable table and the identified :class:`Arm`."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray
from ..errors import IdentificationError, PhysicsWarning, URDFWarning
from ..model.arm import Arm
from ..model.parameters import Spring
from ..urdf_io.loading import load_arm
from .regressor import Parameter, parameter_values
from .urdf import identified_urdf

#: The parameter kinds of joints (not links): a real joint has none below zero.
PASSIVE_KINDS = ("k", "d", "fc")
#: Standard errors below zero within which a passive estimate is noise about 0 (written as 0, warned).
NOISE_BAND = 3.0
#: What an estimate's ``status`` may be.
STATUSES = ("identified", "weak", "not excited", "known")


@dataclass(frozen=True)
class Estimate:
    """One identified (or known) quantity.

    Attributes:
        name: A base parameter written as its sum (``Izz[joint1] + m[joint2]``) or a
            standard parameter (``k[joint1]``).
        unit: Its SI unit.
        value: The estimate (for ``"not excited"``: the source arm's value, kept).
        std_error: Its standard error (NaN when not excited, 0 when known).
        source_value: The source arm's value of the same quantity.
        status: One of :data:`STATUSES`.
        grouped: True when other standard parameters are grouped into it.
    """

    name: str
    unit: str
    value: float
    std_error: float
    source_value: float
    status: str
    grouped: bool


@dataclass(frozen=True)
class RestAngle:
    """A spring's rest angle ``q0 = (k q0) / k`` [rad] and its standard error [rad]
    (delta method, with the covariance of ``k`` and ``k q0``); NaN when undetermined,
    with the reason in ``status``."""

    joint: str
    value: float
    std_error: float
    status: str


def _number(x: float, width: int = 12) -> str:
    if isinstance(x, float) and math.isnan(x):
        return f"{'-':>{width}}"
    return f"{x:>{width}.6g}"


@dataclass(frozen=True)
class IdentificationResult:
    """The outcome of :func:`~twolink_pin.identify.identify`.

    Attributes:
        source_arm: The arm given as the starting point.
        parameters: The standard parameters (columns of the regressor).
        standard_values: A full standard parameter vector with the identified base
            values (grouped parameters at the source's values), ``(p,)``.
        estimates: The base parameters, then the known ones.
        covariance: Covariance of the base estimates (the first ``len(unknown base)``
            entries of ``estimates``), SI units squared.
        rest_angles: One :class:`RestAngle` per joint.
        condition_number: Condition number of the weighted, column-scaled base
            regressor over its excited directions.
        residual_rms: RMS torque residual per joint [N m].
        samples: Samples used (after the filter's ends are dropped).
        free: Whether the motions were free (no motor torque).
        derivatives: How velocities and accelerations were obtained.
        friction: Whether Coulomb friction was identified.
        inertia: ``"identify"`` or ``"source"``.
        recordings: Where the samples came from.
        base_matrix: ``T`` with ``base = T @ theta[unknown]``.
        unknown: Indices of the standard parameters that were not known.
        invisible: Indices of the standard parameters that no joint torque depends on
            (zero columns of the regressor, e.g. ``Ixx`` of a planar arm's links).
    """

    source_arm: Arm
    parameters: tuple[Parameter, ...]
    standard_values: FloatArray
    estimates: tuple[Estimate, ...]
    covariance: FloatArray
    rest_angles: tuple[RestAngle, ...]
    condition_number: float
    residual_rms: tuple[float, ...]
    samples: int
    free: bool
    derivatives: str
    friction: bool
    inertia: str
    recordings: tuple[str, ...]
    base_matrix: FloatArray
    unknown: tuple[int, ...]
    invisible: tuple[int, ...] = ()

    # ------------------------------------------------------------------ values
    def estimate(self, name: str) -> Estimate:
        """The estimate called ``name`` (as in the table)."""
        for e in self.estimates:
            if e.name == name:
                return e
        raise IdentificationError(f"no estimate {name!r}; estimates: {', '.join(e.name for e in self.estimates)}",
                                  name="name", value=name)

    def values_for(self, arm: Arm, coulomb: ArrayLike | None = None) -> FloatArray:
        """The value of every estimate's quantity for another ``arm`` (the one that made a
        simulated log, say), in the order of :attr:`estimates`."""
        theta = parameter_values(arm, friction=self.friction, coulomb=coulomb)
        base = self.base_matrix @ theta[list(self.unknown)]
        names = [p.name for p in self.parameters]
        known = [theta[names.index(e.name)] for e in self.estimates[len(base):]]
        return np.concatenate([base, known])

    def _passive(self, kind: str) -> FloatArray:
        return np.array([self.standard_values[i] for i, p in enumerate(self.parameters) if p.kind == kind])

    @property
    def stiffness(self) -> FloatArray:
        """Identified spring stiffness per joint [N m/rad] (may be slightly negative from noise)."""
        return self._passive("k")

    @property
    def damping(self) -> FloatArray:
        """Identified viscous damping per joint [N m s/rad]."""
        return self._passive("d")

    @property
    def coulomb(self) -> FloatArray | None:
        """Identified Coulomb friction per joint [N m], or ``None`` when not asked for."""
        return self._passive("fc") if self.friction else None

    def _passive_estimates(self) -> list[tuple[str, float, float]]:
        """``(name, value, standard error)`` of every stiffness, damping and Coulomb friction."""
        by_name = {e.name: e for e in self.estimates}
        out = []
        for i, p in enumerate(self.parameters):
            if p.kind in PASSIVE_KINDS:
                e = by_name.get(p.name)
                se = 0.0 if e is None or not math.isfinite(e.std_error) else e.std_error
                out.append((p.name, float(self.standard_values[i]), float(se)))
        return out

    def not_physical(self) -> tuple[str, ...]:
        """The passive estimates no real joint has: a stiffness, damping or Coulomb friction
        below zero by more than :data:`NOISE_BAND` standard errors (a known value below
        zero counts: its standard error is 0), as ``"k[joint1] = -40 (std error 0)"``.
        Empty when the identification is physical."""
        return tuple(f"{name} = {value:.6g} (std error {se:.3g})" for name, value, se in self._passive_estimates()
                     if value < -NOISE_BAND * se)

    def _clipped(self, kind: str) -> FloatArray:
        """The ``kind`` estimates with values below zero set to 0: refused (IdentificationError)
        when one is not physical, warned (PhysicsWarning) when within noise of 0."""
        bad = self.not_physical()
        if bad:
            raise IdentificationError(f"the identification is not physical: {'; '.join(bad)} (below zero by more "
                                      f"than {NOISE_BAND:g} standard errors); no arm or URDF is made of it",
                                      name="estimates", value=bad)
        values = self._passive(kind)
        names = [p.name for p in self.parameters if p.kind == kind]
        small = [f"{n} = {v:.3g}" for n, v in zip(names, values) if v < 0.0]
        if small:
            warnings.warn(f"{', '.join(small)} below zero within {NOISE_BAND:g} standard errors (noise about an "
                          "absent one): written as 0", PhysicsWarning, stacklevel=3)
        return np.clip(values, 0.0, None)

    def springs(self) -> tuple[Spring, ...]:
        """Physical springs: stiffness clipped at 0 when within noise of it (warned; a
        significantly negative one is refused), rest angle (k q0)/k (0 without a spring)."""
        k = self._clipped("k")
        kq0 = self._passive("kq0")
        return tuple(Spring(float(ki), float(s / ki) if ki > 0 else 0.0) for ki, s in zip(k, kq0))

    def physical_body(self, joint: int) -> FloatArray:
        """The ten dynamic parameters of the body of ``joint`` (index), with the inertia
        entries no torque depends on (:attr:`invisible` ``Ixx``, ``Iyy``, ``Izz``) raised
        just enough that the inertia about the centre of mass is one a rigid body can
        have (principal moments >= 0 and each at most the sum of the other two); the
        dynamics are unchanged."""
        theta = np.array(self.standard_values[10 * joint:10 * (joint + 1)], dtype=float)
        free = [offset for offset in (4, 6, 9) if 10 * joint + offset in self.invisible]
        if not free or not theta[0] > 0.0:
            return theta
        c = theta[1:4] / theta[0]
        shift = theta[0] * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
        for _ in range(50):
            tensor = np.array([[theta[4], theta[5], theta[7]], [theta[5], theta[6], theta[8]],
                               [theta[7], theta[8], theta[9]]]) - shift
            p1, p2, p3 = np.linalg.eigvalsh(tensor)
            deficit = max(-p1, p3 - p1 - p2, 0.0)
            if deficit <= 1e-12 * max(abs(p3), 1e-300):
                break
            theta[free] += deficit * (1.0 + 1e-6) + 1e-15
        return theta

    # ------------------------------------------------------------------ arm and URDF
    def urdf(self, *, inertia: bool = True) -> str:
        """The source arm's URDF with the identified springs (the Gazebo tags), damping,
        friction and (``inertia``, when identified) link inertials."""
        springs = self.springs()
        nv = self.source_arm.nv
        inertials = None
        if inertia and self.inertia == "identify":
            inertials = [self.physical_body(j) for j in range(nv)]
        friction = self.coulomb
        return identified_urdf(self.source_arm, inertials=inertials,
                               stiffness=np.array([s.stiffness for s in springs]),
                               rest_angles=np.array([s.rest_angle for s in springs]),
                               damping=self._clipped("d"),
                               friction=None if friction is None else self._clipped("fc"))

    def arm(self, *, inertia: bool = True) -> Arm:
        """An :class:`Arm` with the identified values (built from :meth:`urdf`; gravity the
        source's).  Coulomb friction is written to the URDF but not simulated."""
        text = self.urdf(inertia=inertia)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", URDFWarning)  # the friction it carries is not simulated: known
            return load_arm(text, gravity=self.source_arm.gravity)

    # ------------------------------------------------------------------ report
    def table(self, reference: Arm | None = None, coulomb: ArrayLike | None = None) -> str:
        """The estimates as text: name, unit, estimate, standard error, the source's value
        and status; with ``reference`` (the true arm of a simulated log) also its value
        and the error in standard errors."""
        truth = None if reference is None else self.values_for(reference, coulomb)
        width = max(len(e.name) for e in self.estimates)
        head = f"{'parameter':<{width}}  {'unit':<9} {'estimate':>12} {'std error':>12}"
        if truth is not None:
            head += f" {'true':>12} {'error/SE':>9}"
        head += f" {'source':>12}  status"
        lines = [self._header(), "", head, "-" * len(head)]
        for i, e in enumerate(self.estimates):
            value = e.value if e.status != "not excited" else float("nan")
            row = f"{e.name:<{width}}  {e.unit:<9} {_number(value)} {_number(e.std_error)}"
            if truth is not None:
                z = (value - truth[i]) / e.std_error if e.std_error > 0 else float("nan")
                row += f" {_number(float(truth[i]))} {_number(z, 9) if not math.isnan(z) else '-':>9}"
            row += f" {_number(e.source_value)}  {e.status}"
            lines.append(row)
        lines += ["", "rest angles q0 = (k q0) / k [rad], standard error by the delta method"]
        true_rest = None if reference is None else reference.rest_angles
        for j, r in enumerate(self.rest_angles):
            text = (f"  {r.joint:<20} {'-':>12}    {'':<10}" if math.isnan(r.value) else
                    f"  {r.joint:<20} {_number(r.value)} +- {_number(r.std_error, 10).strip():<10}")
            if true_rest is not None:
                text += f" true {true_rest[j]:.6g}"
            lines.append(f"{text}  {r.status}")
        return "\n".join(lines)

    def _header(self) -> str:
        kind = "free motion (no motor torque)" if self.free else "driven motion (recorded torques)"
        scale = [e.name + f" = {e.value:g}" for e in self.estimates if e.status == "known"]
        inertia = "inertias from the source URDF" if self.inertia == "source" else "base inertial parameters"
        lines = [f"identified from {', '.join(self.recordings)}: {kind}, {self.samples} samples, {inertia}",
                 f"derivatives: {self.derivatives}",
                 f"condition number {self.condition_number:.4g} (weighted, column-scaled base regressor); "
                 "residual RMS " + ", ".join(f"{j} {r:.3g} N m" for j, r in zip(self.source_arm.joint_names,
                                                                                 self.residual_rms))]
        known = [s for s in scale if self.inertia == "identify" or not _is_inertial(s)]
        lines.append("known: " + (", ".join(known) or "none") + ("; the inertias of the source" if
                                                                 self.inertia == "source" else ""))
        return "\n".join(lines)


def _is_inertial(text: str) -> bool:
    """Whether ``KIND[JOINT] = value`` names an inertial parameter."""
    return text.split("[", 1)[0] not in ("k", "kq0", "d", "fc")
