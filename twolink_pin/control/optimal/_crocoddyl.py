"""The one place that imports Crocoddyl (the ``optimal`` extra), lazily."""

from __future__ import annotations

from types import ModuleType

from ...errors import DependencyError

INSTALL = "pip install 'twolink-pin[optimal]'  (crocoddyl>=3.2.1)"


def require_crocoddyl() -> ModuleType:
    """The ``crocoddyl`` module.

    Raises:
        DependencyError: it is not installed; the message gives the install command.
    """
    try:
        import crocoddyl
    except ImportError as err:
        raise DependencyError(f"optimal motions need Crocoddyl, which is not installed: {INSTALL}",
                              package="crocoddyl", extra="optimal") from err
    return crocoddyl
