"""Where numba keeps the compiled kernels: a per-user cache folder, never the package.

numba caches a ``cache=True`` function next to its source file (``__pycache__``) unless
told otherwise. Inside an installed package that writes files pip does not know of:
``pip uninstall`` leaves them behind, and the left-over folder later shadows an editable
install of the same package. So the kernels of this package are cached in

* ``$TWOLINK_PIN_CACHE_DIR`` if set, else
* the platform's user cache folder: ``$XDG_CACHE_HOME/twolink-pin/numba`` (default
  ``~/.cache/twolink-pin/numba``) on Linux, ``~/Library/Caches/twolink-pin/numba`` on
  macOS, ``%LOCALAPPDATA%\\twolink-pin\\numba`` on Windows,

one sub-folder per installed copy of the package (numba names it by a hash of the source
folder). A locator placed first in numba's list claims only this package's own files,
so the user's own numba code keeps numba's cache location. When the folder cannot be
created or written, the kernels compile on every run instead (one
:class:`~twolink_pin.errors.PerformanceWarning`), never an error.
"""

from __future__ import annotations

import os
import sys
import tempfile
import warnings
from pathlib import Path
from typing import Any

from numba.core import caching

from ...errors import PerformanceWarning

#: Environment variable that overrides the cache folder.
CACHE_ENV = "TWOLINK_PIN_CACHE_DIR"

#: The package's source folder: only files below it are cached by this locator.
_PACKAGE_DIR = Path(__file__).resolve().parents[2]


def user_cache_dir() -> Path:
    """The folder the kernels are cached in (see the module docstring); not created here."""
    override = os.environ.get(CACHE_ENV)
    if override:
        return Path(override).expanduser()
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "twolink-pin" / "numba"


def _writable(folder: Path) -> str | None:
    """``None`` if ``folder`` can be created and written, else why not."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except (OSError, RuntimeError) as err:  # RuntimeError: Path.home() without a home
        return getattr(err, "strerror", None) or str(err)
    return None


def _inside_package(py_file: str) -> bool:
    try:
        return Path(py_file).resolve().is_relative_to(_PACKAGE_DIR)
    except OSError:
        return False


class PackageCacheLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """numba cache locator for this package's kernels only: :func:`user_cache_dir`."""

    root: Path = user_cache_dir()

    def __init__(self, py_func: Any, py_file: str) -> None:  # noqa: ANN401 - numba's function object
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = str(self.root / self.get_suitable_cache_subpath(py_file))

    def get_cache_path(self) -> str:
        """The folder of this function's cache files."""
        return self._cache_path

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> PackageCacheLocator | None:  # noqa: ANN401
        """A locator for functions of this package's files, ``None`` for any other."""
        if not _inside_package(py_file):
            return None
        found: PackageCacheLocator | None = super().from_function(py_func, py_file)
        return found


def _install() -> bool:
    """Put the locator first in numba's list; ``False`` (kernels uncached) if the cache
    folder is unusable or this numba has no locator list."""
    why = _writable(PackageCacheLocator.root)
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    if impl is None:
        why = "this numba has no list of cache locators to extend"
    if why is not None or impl is None:
        warnings.warn(
            f"compiled kernels are not cached (cache folder {PackageCacheLocator.root}: {why}); "
            f"they compile on every run. Set {CACHE_ENV} to a writable folder to cache them.",
            PerformanceWarning, stacklevel=3,
        )
        return False
    if PackageCacheLocator not in impl._locator_classes:
        impl._locator_classes.insert(0, PackageCacheLocator)
    return True


#: Whether the kernels are cached on disk; the ``cache=`` argument of every kernel.
CACHE: bool = _install()
