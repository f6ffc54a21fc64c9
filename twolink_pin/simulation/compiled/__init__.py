"""Compiled kernels (numba) for the planar two-link chain, where Python is the bottleneck.

Each kernel has a readable reference it is tested against: the equations of
:mod:`twolink_pin.model.planar` (and the closed form of :mod:`twolink_pin.reference.closed_form`) and the
Python solvers (:mod:`twolink_pin.simulation.matlab`).  Kernels are compiled on first use and cached
on disk in a per-user folder (:mod:`twolink_pin.simulation.compiled._cache`: ``$TWOLINK_PIN_CACHE_DIR``,
else the platform's user cache folder, never inside the installed package), so only the
first run on a machine pays the compilation (a few seconds per kernel).
"""

from __future__ import annotations

from .two_link import packed_parameters

__all__ = ["packed_parameters"]
