r"""Base parameters: the combinations of the standard parameters that joint motion
determines, from a QR decomposition with column pivoting of the stacked regressor.

Not every inertial parameter changes the joint torques: a body's mass at its own joint
axis is invisible, and the mass of a child body acts on the parent's joints exactly as
a first moment and inertia of the parent would (for the planar two-link arm
``Izz[joint1] + l1^2 m[joint2]`` and ``mx[joint1] + l1 m[joint2]`` are what the motion
sees).  The regressor's columns are therefore linearly dependent.  With the columns
``W`` stacked at random states (a property of the arm, not of a particular motion),

.. math::

    W P = Q R, \qquad W_D = W_B \beta, \qquad
    W \theta = W_B (\theta_B + \beta\,\theta_D) = W_B\,\theta_{\mathrm{base}}

where the pivoting ``P`` puts the ``r = rank W`` independent columns ``B`` first.  The
base parameters are :math:`\theta_B + \beta\,\theta_D`; only they can be identified.

Before pivoting, each column is scaled to unit norm and then by a preference weight
(masses lowest, then first moments), so that of two interchangeable columns the
inertia or first moment is kept and the mass is grouped into it (the textbook
grouping); the rank is read from the pivoted ``R`` with a relative tolerance
:data:`RANK_TOLERANCE`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ..checks import FloatArray
from ..model.arm import Arm
from .regressor import Parameter, regressor

#: Relative size of a pivot of R below which a column counts as dependent.
RANK_TOLERANCE = 1e-9
#: Grouping coefficients smaller than this are printed and kept as zero.
BETA_ZERO = 1e-10
#: Random states stacked for the structural analysis (nv rows each: at least 3 rows per parameter).
STRUCTURAL_SAMPLES = 60
#: Preference of a column when two are interchangeable (higher is kept).
_PREFERENCE = {"m": 1e-3, "mx": 1e-1, "my": 1e-1, "mz": 1e-1}


@dataclass(frozen=True)
class BaseParameters:
    """The identifiable combinations of a set of standard parameters.

    Attributes:
        parameters: The standard parameters (columns) analysed.
        independent: Indices (into ``parameters``) of the base columns ``B``.
        dependent: Indices of the columns grouped into them, ``D``.
        beta: Grouping matrix, shape ``(len(independent), len(dependent))``:
            ``base = theta[independent] + beta @ theta[dependent]``.
    """

    parameters: tuple[Parameter, ...]
    independent: tuple[int, ...]
    dependent: tuple[int, ...]
    beta: FloatArray

    @property
    def size(self) -> int:
        """Number of base parameters (the rank of the regressor)."""
        return len(self.independent)

    def matrix(self) -> FloatArray:
        """``T``, shape ``(size, len(parameters))``, with ``base = T @ theta``."""
        out = np.zeros((self.size, len(self.parameters)))
        out[np.arange(self.size), list(self.independent)] = 1.0
        if self.dependent:
            out[:, list(self.dependent)] = self.beta
        return out

    def values(self, theta: ArrayLike) -> FloatArray:
        """Base parameter values of the standard values ``theta``."""
        return self.matrix() @ np.asarray(theta, dtype=float)

    def reduce(self, w: FloatArray) -> FloatArray:
        """The base columns of a regressor ``w`` over :attr:`parameters`."""
        return w[:, list(self.independent)]

    def expand(self, base: ArrayLike, prior: ArrayLike) -> FloatArray:
        """Standard values with the given base values: the grouped (dependent) parameters
        keep their ``prior`` values and the independent ones absorb the rest, so that
        ``values(expand(base, prior)) == base``."""
        theta = np.array(prior, dtype=float)
        dep = list(self.dependent)
        theta[list(self.independent)] = np.asarray(base, dtype=float) - (self.beta @ theta[dep] if dep else 0.0)
        return theta

    def names(self) -> list[str]:
        """Each base parameter written as its sum, e.g. ``Izz[joint1] + 1 m[joint2]``."""
        out = []
        for row, i in enumerate(self.independent):
            text = self.parameters[i].name
            for col, j in enumerate(self.dependent):
                c = float(self.beta[row, col])
                if abs(c) > BETA_ZERO:
                    sign = "-" if c < 0 else "+"
                    coefficient = "" if abs(abs(c) - 1.0) < 1e-9 else f"{abs(c):.6g} "
                    text += f" {sign} {coefficient}{self.parameters[j].name}"
            out.append(text)
        return out

    def grouped(self, row: int) -> bool:
        """True when base parameter ``row`` is a sum (other parameters are grouped into it)."""
        return bool(self.dependent) and bool(np.any(np.abs(self.beta[row]) > BETA_ZERO))


def random_states(arm: Arm, samples: int = STRUCTURAL_SAMPLES, seed: int = 0) -> tuple[FloatArray, ...]:
    """``(q, v, a)`` at random states, each ``(samples, nv)``: angles uniform within the
    joint limits (within +-pi where a joint has none), velocities and accelerations
    standard normal [rad/s, rad/s^2]."""
    rng = np.random.default_rng(seed)
    lower = np.where(np.isfinite(arm.model.lowerPositionLimit), arm.model.lowerPositionLimit, -np.pi)
    upper = np.where(np.isfinite(arm.model.upperPositionLimit), arm.model.upperPositionLimit, np.pi)
    q = rng.uniform(lower, upper, size=(samples, arm.nv))
    return q, rng.normal(size=(samples, arm.nv)), rng.normal(size=(samples, arm.nv))


def structural_regressor(arm: Arm, *, friction: bool = False, seed: int = 0) -> FloatArray:
    """The regressor stacked at :func:`random_states`, enough of them for every column."""
    return regressor(arm, *random_states(arm, STRUCTURAL_SAMPLES, seed), friction=friction)


def pivoted_basis(w: FloatArray, parameters: Sequence[Parameter]) -> BaseParameters:
    """Base parameters of the columns ``w`` (a stacked regressor over ``parameters``)."""
    norms = np.linalg.norm(w, axis=0)
    scale = np.where(norms > 0.0, norms, 1.0)
    weights = np.array([_PREFERENCE.get(p.kind, 1.0) for p in parameters])
    _, r, perm = scipy.linalg.qr(w / scale * weights, mode="economic", pivoting=True)
    # Unit columns: a pivot divided by its weight is the column's distance from the span of those before it.
    distance = np.abs(np.diag(r)) / weights[perm[: min(r.shape)]]
    small = np.flatnonzero(distance <= RANK_TOLERANCE)
    rank = int(small[0]) if small.size else distance.size
    independent = tuple(sorted(int(i) for i in perm[:rank]))
    dependent = tuple(sorted(set(range(len(parameters))) - set(independent)))
    if dependent:
        beta, *_ = np.linalg.lstsq(w[:, list(independent)], w[:, list(dependent)], rcond=None)
        beta[np.abs(beta) < BETA_ZERO] = 0.0
    else:
        beta = np.zeros((rank, 0))
    return BaseParameters(tuple(parameters), independent, dependent, np.asarray(beta, dtype=float))


def base_parameters(arm: Arm, parameters: Sequence[Parameter], columns: Sequence[int] | None = None, *,
                    friction: bool = False, seed: int = 0) -> BaseParameters:
    """The base parameters of the standard ``parameters`` (those of ``columns``, default
    all), from the regressor at random states (:func:`structural_regressor`)."""
    w = structural_regressor(arm, friction=friction, seed=seed)
    cols = list(range(len(parameters))) if columns is None else list(columns)
    return pivoted_basis(w[:, cols], [parameters[i] for i in cols])


def fixes_scale(arm: Arm, parameters: Sequence[Parameter], known: Sequence[int], values: ArrayLike, *,
                friction: bool = False, seed: int = 0) -> bool:
    """Whether known ``values`` of the parameters ``known`` fix the scale of a free motion.

    A free motion satisfies ``W_U theta_U = -W_K c``; scaling every parameter by the same
    factor leaves it unchanged.  The known torque ``W_K c`` fixes that factor exactly when
    it is not a combination of the unknown columns ``W_U`` at every state, i.e. when
    appending it raises the rank of the structural regressor.
    """
    w = structural_regressor(arm, friction=friction, seed=seed)
    known = list(known)
    unknown = [i for i in range(len(parameters)) if i not in set(known)]
    c = np.asarray(values, dtype=float)
    peak = float(np.max(np.abs(c))) if c.size else 0.0
    torque = w[:, known] @ (c / peak if peak > 0 else c)  # the rank test is scale-free: no overflow at 1e308
    if not np.any(torque):
        return False
    scale = np.linalg.norm(w[:, unknown], axis=0)
    base = w[:, unknown] / np.where(scale > 0, scale, 1.0)
    rank_u = np.linalg.matrix_rank(base, tol=RANK_TOLERANCE * np.sqrt(base.shape[0]))
    with_known = np.column_stack([base, torque / np.linalg.norm(torque)])
    return bool(np.linalg.matrix_rank(with_known, tol=RANK_TOLERANCE * np.sqrt(base.shape[0])) > rank_u)


def identifiable(w: FloatArray) -> FloatArray:
    """Per column of ``w``: True when that standard parameter is identifiable on its own
    (its unit vector is orthogonal to the null space of ``w``)."""
    norms = np.linalg.norm(w, axis=0)
    wn = w / np.where(norms > 0, norms, 1.0)
    _, s, vt = np.linalg.svd(wn, full_matrices=True)
    rank = int(np.sum(s > RANK_TOLERANCE * s[0]))
    null = vt[rank:]
    return np.all(np.abs(null) < 1e-7, axis=0) & (norms > 0)
