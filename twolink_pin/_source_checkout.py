"""Importing the mapped subpackages from a source checkout.

pyproject maps the top-level folders ``viz/`` and ``benchmarks/`` to
``twolink_pin.viz`` and ``twolink_pin.benchmarks`` (and ``urdf/`` to
``twolink_pin.resources``) when the project is installed.  When Python imports
``twolink_pin`` straight from a checkout instead (``python`` started in the repository
root after a non-editable install, which puts the checkout first on ``sys.path``),
those subpackages would be missing.  Adding the checkout's root to the package's search
path makes ``twolink_pin.viz`` and ``twolink_pin.benchmarks`` resolve to the same files
an install holds; nothing changes for an installed copy.
"""

from __future__ import annotations

from pathlib import Path

MAPPED = ("viz", "benchmarks")


def checkout_root(package_dir: Path) -> Path | None:
    """The repository root when ``package_dir`` is ``twolink_pin/`` of a checkout."""
    root = package_dir.parent
    if (root / "pyproject.toml").is_file() and all((root / name / "__init__.py").is_file() for name in MAPPED):
        if not any((package_dir / name).exists() for name in MAPPED):
            return root
    return None


def extend_path_in_checkout(path: list[str]) -> list[str]:
    """``path`` (a package ``__path__``) with the checkout root appended, in a checkout."""
    root = checkout_root(Path(path[0]))
    return list(path) + [str(root)] if root is not None else list(path)
