r"""Right-hand sides of the batch integrator: joint accelerations of ``b`` states at once.

Both backends evaluate the arm's equation of motion with springs and damping
(docs/model.md §2) for a batch of states ``q, v`` of shape ``(b, nv)``:

.. math::

    a = M(q)^{-1} \bigl(-C(q, v)\,v - G(q) - K (q - q_0) - D v\bigr)

- :class:`ClosedFormBackend`: the planar two-link chain (``arm.planar``), its compiled
  derivative called once per stage by the Python integrator (for what the whole-batch
  kernels cannot run).  Runs on the calling thread.
- :class:`PinocchioBackend`: any arm, on Pinocchio's ``abaInParallel`` over a
  ``ModelPool`` with the spring and damping torques added as a vectorised joint torque.
- :class:`CompiledBackend`: the planar two-link arm on the compiled kernels
  (:mod:`twolink_pin.simulation.compiled.batch`), which integrate each motion whole, observers
  included; :func:`twolink_pin.model.planar.accelerations` is the readable reference they are
  tested against.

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
from .limits import check_threads, cores

BACKENDS = ("auto", "compiled", "closed-form", "pinocchio")

#: The Pinocchio backend gives each OpenMP thread at least this many motions: below
#: that, waking a thread costs more than the ABA calls it takes over.
MIN_ROWS_PER_THREAD = 64

#: The closed form runs chunks of at least this many motions on each Python thread:
#: smaller ones spend their time in the integrator's per-stage Python, which holds the GIL.
CLOSED_FORM_MIN_ROWS_PER_THREAD = 8192


def default_threads() -> int:
    """Cores this process may run on (``os.sched_getaffinity`` where available)."""
    return cores()


class ClosedFormBackend:
    """Accelerations of the planar two-link chain, one batch evaluation at a time, on the
    compiled derivative (:func:`~twolink_pin.simulation.compiled.batch.batch_accelerations`).

    For what the whole-batch kernels cannot run (a Python observer, ``dop853`` under a
    torque): the integrator of :mod:`twolink_pin.simulation.batch.integrators` calls it per stage.
    Requires an arm whose model is the planar two-link chain (``arm.planar``).
    ``chunk_threads`` says on how many threads the integrator may run separate chunks.
    """

    name = "closed-form"

    def __init__(self, arm: Arm, threads: int | None = None) -> None:
        planar = arm.planar
        if planar is None:
            raise StateError(f"backend {self.name!r} needs the planar two-link chain; {arm.source} takes "
                             f"{arm.fast_path} (use backend='pinocchio')", name="backend", value=self.name)
        self.arm = arm
        self.nv = 2
        self.threads = 1 if threads is None else int(threads)
        self.chunk_threads = self.threads
        self.packed = planar.packed()
        self.has_damping = bool(planar.d1 != 0.0 or planar.d2 != 0.0)

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray | None = None) -> np.ndarray:
        """Joint accelerations [rad/s^2], shape ``(b, 2)``, of states ``(b, 2)`` under the torques ``tau``."""
        from ..compiled.batch import batch_accelerations

        return batch_accelerations(self.packed, q, v, tau)

    def energy(self, q: np.ndarray, v: np.ndarray) -> Energy:
        """Kinetic, gravity, spring and total energy [J], each ``(b,)``."""
        from ..compiled.batch import batch_energies

        return Energy(*batch_energies(self.packed, q, v))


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


class CompiledBackend(ClosedFormBackend):
    """The planar two-link chain on the compiled kernels (numba, :mod:`twolink_pin.simulation.compiled.batch`).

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

        super().__init__(arm, 1)
        self.threads = max(1, min(default_threads() if threads is None else int(threads), max_threads()))
        self.chunk_threads = 1  # the kernel is parallel over motions itself


def compiled_supports(arm: Arm, method: str, observe: object, batch_size: int) -> str | None:
    """Why the compiled backend cannot run this request, or ``None`` when it can: the
    planar two-link arm, a method of the kernels, and no observer or a plain
    :class:`~twolink_pin.simulation.batch.observers.StepObserver` sized to the batch."""
    from .integrators import INTEGRATORS
    from .observers import StepObserver

    if not arm.is_planar_two_link:
        return f"{arm.source} takes {arm.fast_path}"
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

    ``"auto"`` picks the compiled kernels for the planar two-link chain when they can run
    the request (``method``, ``observe`` and ``batch_size`` as given to
    :func:`~twolink_pin.simulation.batch.simulate_batch`; see :func:`compiled_supports`), else its
    compiled derivative per stage (``"closed-form"``), and Pinocchio for any other arm.
    """
    if backend not in BACKENDS:
        raise StateError(
            f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}", name="backend", value=backend,
        )
    threads = check_threads(threads)
    if backend == "auto":
        if not arm.is_planar_two_link:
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
