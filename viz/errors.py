"""Errors of the viewer layer, under the library's root :class:`TwoLinkError`."""

from __future__ import annotations

from twolink_pin.errors import TwoLinkError, TwoLinkWarning


class VizError(TwoLinkError):
    """Something the viewer cannot show: a geometry, an arm/trajectory mismatch, an output file."""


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


class VizWarning(TwoLinkWarning):
    """The view is drawn but may mislead (e.g. a joint turns too far between frames)."""
