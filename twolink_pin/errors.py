"""The library's exception and warning hierarchy.

Every error the library raises on purpose derives from :class:`TwoLinkError`, so a
caller can catch one class.  Subclasses carry the offending item in their fields
(``source``, ``joint``, ``value``) as well as in their message.  Errors from the
libraries below (Pinocchio, urdfdom, SciPy, NumPy) are chained with
``raise ... from err`` and never reach the user bare.
"""

from __future__ import annotations

from typing import Any


class TwoLinkError(Exception):
    """Root of every error raised by :mod:`twolink_pin`."""


class _PathError(TwoLinkError):
    """An error about a file or folder, which it names in ``path``."""

    def __init__(self, message: str, *, path: str | None = None):
        super().__init__(message)
        self.path = path


class ParameterError(TwoLinkError, ValueError):
    """A physical parameter is missing, non-finite or out of its range.

    Attributes:
        name: The parameter's name, e.g. ``"m1"`` or ``"springs[joint2].stiffness"``.
        value: The value that was refused.
    """

    def __init__(self, message: str, *, name: str | None = None, value: Any = None):
        super().__init__(message)
        self.name = name
        self.value = value


class StateError(TwoLinkError, ValueError):
    """A state, torque or time argument has the wrong shape or a non-finite entry.

    Attributes:
        name: The argument's name, e.g. ``"q"``.
        expected: What was expected, e.g. ``"shape (2,)"``.
        value: The value (or its shape) that was refused.
    """

    def __init__(
        self,
        message: str,
        *,
        name: str | None = None,
        expected: str | None = None,
        value: Any = None,
    ):
        super().__init__(message)
        self.name = name
        self.expected = expected
        self.value = value


class URDFError(TwoLinkError, ValueError):
    """A URDF cannot be read, is unsafe, or describes an arm the library refuses.

    Attributes:
        source: The file path or a short description of the URDF text.
        element: The link or joint concerned, when there is one.
    """

    def __init__(self, message: str, *, source: str | None = None, element: str | None = None):
        super().__init__(message)
        self.source = source
        self.element = element


class SimulationError(TwoLinkError, RuntimeError):
    """A simulation produced a non-finite state or torque, or could not be set up.

    Attributes:
        time: The time [s] at which the problem appeared, when known.
        quantity: The quantity that went bad (``"q"``, ``"v"``, ``"tau"``, ...).
        partial: The trajectory up to the failure, when one exists.
    """

    def __init__(
        self,
        message: str,
        *,
        time: float | None = None,
        quantity: str | None = None,
        partial: Any = None,
    ):
        super().__init__(message)
        self.time = time
        self.quantity = quantity
        self.partial = partial


class SolverError(TwoLinkError, ValueError):
    """An ODE solver was given bad input, or its right-hand side misbehaved.

    Attributes:
        name: The argument concerned (``"tspan"``, ``"rtol"``, ``"fun"``, ...).
        value: The value that was refused.
        time: The time at which the right-hand side failed, when it did.
    """

    def __init__(self, message: str, *, name: str | None = None, value: Any = None, time: float | None = None):
        super().__init__(message)
        self.name = name
        self.value = value
        self.time = time


class OutputPathError(_PathError, ValueError):
    """An output file or folder cannot be written where it was asked for (a missing
    folder, a file where a folder belongs, a wrong suffix).

    Attributes:
        path: The path concerned.
    """


class DependencyError(TwoLinkError, ImportError):
    """An optional dependency is not installed.

    Attributes:
        package: The missing package (``"mujoco"``, ``"zarr"``, ...).
        extra: The extra that installs it (``pip install 'twolink-pin[EXTRA]'``).
    """

    def __init__(self, message: str, *, package: str | None = None, extra: str | None = None):
        super().__init__(message)
        self.package = package
        self.extra = extra


class EngineError(TwoLinkError, RuntimeError):
    """Another physics engine (MuJoCo, for the benchmarks) refused the model or failed."""


class StoreError(_PathError, ValueError):
    """A sweep store is missing, is not a sweep store, or holds another study.

    Attributes:
        path: The store concerned.
    """


class ClusterError(TwoLinkError, RuntimeError):
    """The Dask cluster cannot be reached or started, or lost a chunk for good."""


class StopIntegration(TwoLinkError):  # noqa: N818 - a signal to stop, not an error
    """Raised by the right-hand side given to :func:`twolink_pin.simulation.matlab.ode45` to end the
    integration early: ode45 returns what it has computed so far, with
    ``stats.success`` False and this exception's text as its message (a terminal event,
    in MATLAB's terms).  :func:`twolink_pin.simulate` uses it for its work limits."""


class TrajectoryFileError(_PathError, ValueError):
    """A saved trajectory is corrupt, unsafe (pickled objects) or does not match the arm.

    Attributes:
        path: The file concerned.
    """


class StopRequested(KeyboardInterrupt):
    """SIGINT (Ctrl-C) or SIGTERM asked a serving command (``twolink view``, ``twolink
    modes --view``) to stop.

    A :class:`KeyboardInterrupt` and deliberately not a :class:`TwoLinkError`: like
    Ctrl-C it passes through ``except Exception``, so the command unwinds, closes its
    viewer and stops the embedded server on the way out.

    Attributes:
        signum: The signal's number (``signal.SIGINT`` or ``signal.SIGTERM``).
    """

    def __init__(self, signum: int):
        super().__init__(f"stopped by signal {signum}")
        self.signum = signum


class StandardOutputFailed(BaseException):  # noqa: N818 -- an end of the command, like KeyboardInterrupt
    """The command line's standard output cannot be written (a pipe closed by its reader,
    a full disk, a closed descriptor).

    Not an :class:`Exception`, so no ``except Exception`` on the way swallows it; the
    ``twolink`` entry point turns it into an exit status (141 for a closed pipe, else 1
    with one line on stderr).

    Attributes:
        errno: The errno of the failed write (``errno.EPIPE``, ``errno.ENOSPC``, ...).
        strerror: Its text.
    """

    def __init__(self, err: OSError):
        super().__init__(err.strerror or str(err))
        self.errno = err.errno
        self.strerror = err.strerror or str(err)


class VizError(TwoLinkError):
    """Something the browser viewer (``twolink_pin.viz``) cannot show: a geometry, an
    arm/trajectory mismatch, an output file."""


class TrajectoryMismatchError(VizError, ValueError):
    """The trajectory's joints are not the arm's moving joints (names or count).

    Attributes:
        expected: The arm's joint names.
        got: The trajectory's joint names.
    """

    def __init__(self, message: str, *, expected: tuple[str, ...] = (), got: tuple[str, ...] = ()):
        super().__init__(message)
        self.expected = tuple(expected)
        self.got = tuple(got)


class ViewerServerError(VizError, RuntimeError):
    """The meshcat server could not be started, is busy, or does not answer.

    Attributes:
        url: The ZMQ or web URL concerned.
    """

    def __init__(self, message: str, *, url: str | None = None):
        super().__init__(message)
        self.url = url


class BrowserTimeoutError(ViewerServerError):
    """No browser connected to the server within the timeout."""


class IdentificationError(TwoLinkError, ValueError):
    """Recorded motions cannot determine the parameters asked for: a free motion with no
    known quantity to fix the scale, a known quantity that fixes nothing, or fewer
    equations than unknowns (:mod:`twolink_pin.identify`).

    Attributes:
        name: The parameter or argument concerned (``"known"``, ``"k[joint1]"``, ...).
        value: The value that was refused, when there is one.
    """

    def __init__(self, message: str, *, name: str | None = None, value: Any = None):
        super().__init__(message)
        self.name = name
        self.value = value


class TwoLinkWarning(UserWarning):
    """Root of every warning issued by :mod:`twolink_pin`."""


class PhysicsWarning(TwoLinkWarning):
    """A value is accepted but physically unusual (e.g. a centre of mass off the link)."""


class URDFWarning(TwoLinkWarning):
    """A URDF value is accepted but cannot be honoured (e.g. joint friction)."""


class VizWarning(TwoLinkWarning):
    """The view is drawn but may mislead (e.g. a joint turns too far between frames)."""


class RecordingWarning(TwoLinkWarning):
    """A recorded log (a ROS bag) is read with a change the method needs, which the warning
    names: joints ignored, repeated messages dropped, the bag's receive time used for
    unstamped messages, samples resampled to an even period."""


class ExcitationWarning(TwoLinkWarning):
    """A recorded motion does not excite (or hardly excites) a parameter being identified:
    it is reported as such and not fitted from noise (:mod:`twolink_pin.identify`)."""


class PerformanceWarning(TwoLinkWarning):
    """The result is right but slower than it could be (e.g. compiled kernels not cached)."""
