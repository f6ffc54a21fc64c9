"""Identification of an arm's springs, rest angles, damping, Coulomb friction and base
inertial parameters from recorded motion (joint angles, and motor torques when driven).

One module per concept: :mod:`.regressor` (Pinocchio's joint-torque regressor plus the
spring, damping and friction columns), :mod:`.base_parameters` (QR with column
pivoting: what joint motion can determine), :mod:`.filtering` (Savitzky-Golay
derivatives), :mod:`.recording` (logs), :mod:`.estimate` (least squares, standard
errors, excitation checks, the scale of free motions), :mod:`.result` (the table and the
identified :class:`~twolink_pin.model.arm.Arm`), :mod:`.urdf` (writing it), :mod:`.excitation`
(motions that excite every parameter) and :mod:`.validation` (prediction of held-out
motion).  See ``docs/identify.md``.
"""

from .base_parameters import BaseParameters, base_parameters
from .estimate import identify
from .excitation import Excitation, excitation_motion
from .filtering import SavitzkyGolay, savitzky_golay
from .recording import Recording
from .regressor import Parameter, parameter_values, regressor, standard_parameters
from .result import Estimate, IdentificationResult, RestAngle
from .validation import Validation, validate

__all__ = [
    "BaseParameters",
    "Estimate",
    "Excitation",
    "IdentificationResult",
    "Parameter",
    "Recording",
    "RestAngle",
    "SavitzkyGolay",
    "Validation",
    "base_parameters",
    "excitation_motion",
    "identify",
    "parameter_values",
    "regressor",
    "savitzky_golay",
    "standard_parameters",
    "validate",
]
