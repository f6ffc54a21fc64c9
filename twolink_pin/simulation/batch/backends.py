r"""Right-hand sides of the batch integrator: joint accelerations of ``b`` states at once.

Both backends evaluate the arm's equation of motion with springs and damping
(docs/model.md §2) for a batch of states ``q, v`` of shape ``(b, nv)``:

.. math::

    a = M(q)^{-1} \bigl(-C(q, v)\,v - G(q) - K (q - q_0) - D v\bigr)

- :class:`ClosedFormBackend`: the planar two-link arm, its closed form written out over
  NumPy arrays (the same equations as :func:`twolink_pin.reference.closed_form.forward_dynamics`,
  with the constants folded once).  Runs on the calling thread.
- :class:`PinocchioBackend`: any arm, on Pinocchio's ``abaInParallel`` over a
  ``ModelPool`` with the spring and damping torques added as a vectorised joint torque.
- :class:`CompiledBackend`: the planar two-link arm on the compiled kernels
  (:mod:`twolink_pin.simulation.compiled.batch`), which integrate each motion whole, observers
  included; the NumPy closed form stays the readable reference they are tested against.

An input torque ``tau`` (``(b, nv)`` [N m], or ``None``) is added to the right-hand side.

Each backend also gives the energies (:class:`~twolink_pin.model.energy.Energy` of ``(b,)``
arrays [J]) used at the sample times.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ...errors import StateError
from ...model.arm import Arm
from ...model.energy import Energy
from ...reference import closed_form
from .limits import check_threads, cores

BACKENDS = ("auto", "compiled", "closed-form", "pinocchio")

#: The Pinocchio backend gives each OpenMP thread at least this many motions: below
#: that, waking a thread costs more than the ABA calls it takes over.
MIN_ROWS_PER_THREAD = 64

#: The closed form runs chunks of at least this many motions on each Python thread:
#: smaller ones spend their time in NumPy's per-call overhead, which holds the GIL.
#: Measured (``twolink bench``, 2 cores): 2 threads of 1000 rows ran at half the speed
#: of one thread; 2 threads of 10 000 rows at 1.15x.
CLOSED_FORM_MIN_ROWS_PER_THREAD = 8192


def default_threads() -> int:
    """Cores this process may run on (``os.sched_getaffinity`` where available)."""
    return cores()


class ClosedFormBackend:
    """Accelerations of the planar two-link arm from its closed form, vectorised.

    Requires an arm built from :class:`~twolink_pin.model.parameters.TwoLinkParameters`
    (``arm.parameters`` is not ``None``).  One evaluation is NumPy on the calling
    thread; ``chunk_threads`` says on how many threads the integrator may run separate
    chunks (``threads``, default 1: NumPy's per-call overhead holds the GIL, so chunk
    threads pay only for large batches on an otherwise idle machine).
    """

    name = "closed-form"

    def __init__(self, arm: Arm, threads: int | None = None) -> None:
        p = arm.parameters
        if p is None:
            raise StateError(
                f"backend 'closed-form' needs an arm built from TwoLinkParameters; {arm.source} is a URDF "
                "arm (use backend='pinocchio')",
                name="backend", value="closed-form",
            )
        if arm.nv != 2:  # pragma: no cover - parameters imply two joints
            raise StateError(f"backend 'closed-form' needs 2 joints, {arm.source} has {arm.nv}", name="backend")
        self.arm = arm
        self.nv = 2
        self.threads = 1 if threads is None else int(threads)
        self.chunk_threads = self.threads
        self.params = p.replace(g=arm.gravity) if p.g != arm.gravity else p
        p = self.params
        self._m11_0 = p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2) + p.I1 + p.I2
        self._m11_c = 2.0 * p.m2 * p.l1 * p.lc2
        self._m12_0 = p.m2 * p.lc2**2 + p.I2
        self._h = p.m2 * p.l1 * p.lc2  # also the cos q2 coefficient of M12
        self._m22 = p.m2 * p.lc2**2 + p.I2
        self._g1 = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g
        self._g2 = p.m2 * p.lc2 * p.g
        self._k = arm.stiffness.copy()
        self._rest = arm.rest_angles.copy()
        self._d = arm.damping.copy()
        self.has_damping = bool(np.any(self._d != 0.0))

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray | None = None) -> np.ndarray:
        """Joint accelerations [rad/s^2], shape ``(b, 2)``, of states ``(b, 2)`` under the torques ``tau``.

        docs/model.md §2 solved with the 2x2 inverse written out; temporaries are
        updated in place (about 15 % faster at b = 2000 than fresh arrays per term).
        """
        q1, q2 = q[:, 0], q[:, 1]
        v1, v2 = v[:, 0], v[:, 1]
        c2 = np.cos(q2)
        h = np.sin(q2)
        h *= self._h
        m11 = self._m11_c * c2
        m11 += self._m11_0
        m12 = c2
        m12 *= self._h
        m12 += self._m12_0
        g12 = q1 + q2
        np.cos(g12, out=g12)
        g12 *= self._g2
        g1 = np.cos(q1)
        g1 *= self._g1
        r1 = 2.0 * v1
        r1 += v2
        r1 *= v2
        r1 *= h
        r1 -= g1
        r1 -= g12
        r2 = v1 * v1
        r2 *= h
        np.negative(r2, out=r2)
        r2 -= g12
        k, rest, d = self._k, self._rest, self._d
        if k[0] != 0.0:
            r1 -= k[0] * (q1 - rest[0])
        if k[1] != 0.0:
            r2 -= k[1] * (q2 - rest[1])
        if d[0] != 0.0:
            r1 -= d[0] * v1
        if d[1] != 0.0:
            r2 -= d[1] * v2
        if tau is not None:
            r1 += tau[:, 0]
            r2 += tau[:, 1]
        det = m11 * self._m22
        det -= m12 * m12
        a = np.empty_like(q)
        a1, a2 = a[:, 0], a[:, 1]
        np.multiply(r1, self._m22, out=a1)
        a1 -= m12 * r2
        a1 /= det
        np.multiply(m11, r2, out=a2)
        a2 -= m12 * r1
        a2 /= det
        return a

    def energy(self, q: np.ndarray, v: np.ndarray) -> Energy:
        """Kinetic, gravity, spring and total energy [J], each ``(b,)``."""
        return closed_form.energy(self.params, q, v, stiffness=self._k, rest_angle=self._rest)


class PinocchioBackend:
    """Accelerations of any arm from Pinocchio's parallel ABA.

    ``a = ABA(q, v, -K (q - q0) - D v)`` for every column of the ``(nv, b)`` arrays
    Pinocchio takes (the ``(b, nv)`` C-ordered state arrays, transposed without a
    copy), on up to ``threads`` OpenMP threads over a ``pin.ModelPool`` of as many
    datas (fewer for a small batch: at least :data:`MIN_ROWS_PER_THREAD` motions each).
    """

    name = "pinocchio"

    def __init__(self, arm: Arm, threads: int | None = None) -> None:
        if arm.model.nq != arm.model.nv:  # pragma: no cover - the loader makes every joint plain
            raise StateError(
                f"{arm.source}: backend 'pinocchio' needs nq == nv (plain angles), got nq={arm.model.nq}, "
                f"nv={arm.model.nv}", name="backend",
            )
        self.arm = arm
        self.nv = arm.nv
        self.threads = default_threads() if threads is None else int(threads)
        self.chunk_threads = 1  # abaInParallel is parallel already; energies share one data
        self._model = arm.model
        self._data = arm.model.createData()
        self._pool = pin.ModelPool(arm.model, self.threads)
        self._k = arm.stiffness.copy()
        self._rest = arm.rest_angles.copy()
        self._d = arm.damping.copy()
        self._has_spring = bool(np.any(self._k != 0.0))
        self.has_damping = bool(np.any(self._d != 0.0))

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray | None = None) -> np.ndarray:
        """Joint accelerations [rad/s^2], shape ``(b, nv)``, of states ``(b, nv)`` under the torques ``tau``."""
        q = np.ascontiguousarray(q)
        v = np.ascontiguousarray(v)
        torque = np.zeros_like(q) if tau is None else np.array(tau, dtype=float, order="C")
        if self._has_spring:
            torque -= self._k * (q - self._rest)
        if self.has_damping:
            torque -= self._d * v
        a = np.empty_like(q)
        threads = max(1, min(self.threads, q.shape[0] // MIN_ROWS_PER_THREAD))
        pin.abaInParallel(threads, self._pool, q.T, v.T, torque.T, a.T)
        return a

    def energy(self, q: np.ndarray, v: np.ndarray) -> Energy:
        """Kinetic, gravity (Pinocchio), spring and total energy [J], each ``(b,)``."""
        model, data = self._model, self._data
        b = q.shape[0]
        kinetic = np.empty(b)
        gravity = np.empty(b)
        for i in range(b):
            kinetic[i] = pin.computeKineticEnergy(model, data, q[i], v[i])
            gravity[i] = pin.computePotentialEnergy(model, data, q[i])
        spring = 0.5 * np.sum(self._k * (q - self._rest) ** 2, axis=1)
        return Energy(kinetic, gravity, spring, kinetic + gravity + spring)


class CompiledBackend:
    """The planar two-link arm on the compiled kernels (numba, :mod:`twolink_pin.simulation.compiled.batch`).

    :func:`~twolink_pin.simulation.batch.simulate_batch` hands it a whole batch: each motion is
    integrated from t = 0 to t_final inside one kernel call, with the samples, energies,
    ledgers and a :class:`~twolink_pin.simulation.batch.observers.StepObserver` computed in the same
    loop, on ``threads`` threads (default: the cores this process may use; 1 runs the
    serial kernel, no thread pool).  :meth:`acceleration` and :meth:`energy` give the
    same quantities one evaluation at a time.
    """

    name = "compiled"

    def __init__(self, arm: Arm, threads: int | None = None) -> None:
        from ..compiled.batch import max_threads
        from ..compiled.two_link import packed_arm

        p = arm.parameters
        if p is None or not arm.is_planar_two_link:
            raise StateError(
                f"backend 'compiled' needs an arm built from TwoLinkParameters; {arm.source} is a URDF "
                "arm (use backend='pinocchio')",
                name="backend", value="compiled",
            )
        self.arm = arm
        self.nv = 2
        self.threads = max(1, min(default_threads() if threads is None else int(threads), max_threads()))
        self.chunk_threads = 1  # the kernel is parallel over motions itself
        self.params = p.replace(g=arm.gravity) if p.g != arm.gravity else p
        self._k = arm.stiffness.copy()
        self._rest = arm.rest_angles.copy()
        self.packed = packed_arm(arm)
        self.has_damping = bool(np.any(arm.damping != 0.0))

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray | None = None) -> np.ndarray:
        """Joint accelerations [rad/s^2], shape ``(b, 2)``, of states ``(b, 2)`` under the torques ``tau``."""
        from ..compiled.batch import batch_accelerations

        return batch_accelerations(self.packed, q, v, tau)

    def energy(self, q: np.ndarray, v: np.ndarray) -> Energy:
        """Kinetic, gravity, spring and total energy [J], each ``(b,)``."""
        return closed_form.energy(self.params, q, v, stiffness=self._k, rest_angle=self._rest)


def compiled_supports(arm: Arm, method: str, observe: object, batch_size: int) -> str | None:
    """Why the compiled backend cannot run this request, or ``None`` when it can: the
    planar two-link arm, a method of the kernels, and no observer or a plain
    :class:`~twolink_pin.simulation.batch.observers.StepObserver` sized to the batch."""
    from .integrators import INTEGRATORS
    from .observers import StepObserver

    if not arm.is_planar_two_link:
        return f"{arm.source} is not the planar two-link arm built from TwoLinkParameters"
    if method not in INTEGRATORS:
        return f"it has no method {method!r}"
    if observe is not None and not (isinstance(observe, StepObserver) and observe.fits(batch_size, 2)):
        return ("it runs no Python per step: an observer must be a StepObserver of the whole batch "
                f"({batch_size} motions), got {observe!r}")
    return None


def make_backend(
    arm: Arm,
    backend: str,
    threads: int | None,
    *,
    method: str = "rk4",
    observe: object = None,
    batch_size: int = 1,
) -> ClosedFormBackend | PinocchioBackend | CompiledBackend:
    """The backend named ``backend``.

    ``"auto"`` picks the compiled kernels for the planar two-link arm when they can run
    the request (``method``, ``observe`` and ``batch_size`` as given to
    :func:`~twolink_pin.simulation.batch.simulate_batch`; see :func:`compiled_supports`), else the
    NumPy closed form for that arm, and Pinocchio for any other arm.
    """
    if backend not in BACKENDS:
        raise StateError(
            f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}", name="backend", value=backend,
        )
    threads = check_threads(threads)
    if backend == "auto":
        if arm.parameters is None:
            backend = "pinocchio"
        else:
            backend = "compiled" if compiled_supports(arm, method, observe, batch_size) is None else "closed-form"
    if backend == "compiled":
        reason = compiled_supports(arm, method, observe, batch_size)
        if reason is not None:
            raise StateError(f"backend 'compiled' cannot run this batch: {reason}", name="backend", value="compiled")
        return CompiledBackend(arm, threads)
    if backend == "closed-form":
        return ClosedFormBackend(arm, threads)
    return PinocchioBackend(arm, threads)
