"""The work a request asks of the machine, estimated from its inputs and bounded before
any solver or reader starts (one home for "too much").

A caller estimates what its inputs imply -- motion-steps ``B x t_final / dt`` of a
batch, right-hand-side evaluations of an adaptive run, rows of a log times the
regressor's columns, knots times iterations of an optimal motion -- and calls
:func:`check_work` with that estimate, the stated limit and the option that raises it,
and the bytes the estimate implies.  A request over its limit, or whose bytes would not
fit in :data:`MEMORY_FRACTION` of the memory available now, is refused with an error
that names the value that asked for it, the estimate and the option.  An estimate that
is not finite (``t_final / dt`` with ``dt = 5e-324``) is over every limit.
"""

from __future__ import annotations

import math
import os
from typing import Any

from .checks import _ValueErrorClass
from .errors import StateError

#: Fraction of the memory available now that one request may take.
MEMORY_FRACTION = 0.8


def available_memory() -> int | None:
    """Bytes of memory available now (Linux ``MemAvailable``), or ``None`` when unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as info:
            for line in info:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):
        return None


def _amount(x: float) -> str:
    return f"{x:.3g}" if math.isfinite(x) else "an unbounded number of"


def check_work(what: str, *, name: str, value: Any, estimate: float = 0.0, unit: str = "",
               limit: float | None = None, option: str = "", nbytes: float = 0.0,
               error: _ValueErrorClass = StateError) -> None:
    """Refuse a request whose estimated work or memory is too much.

    Args:
        what: The request, for the message (``"simulate_batch of 2000 motions"``).
        name: The argument that asked for the work (``"dt"``, ``"knots"``); the error's ``name``.
        value: Its value, shown in the message.
        estimate: The work in units of ``unit`` (``"motion-steps"``, ``"evaluations"``).
        unit: The unit of ``estimate``.
        limit: The most units allowed (``None``: no stated limit, memory only).
        option: The option or keyword that raises ``limit`` (named in the message).
        nbytes: Memory the request needs [bytes], held to :data:`MEMORY_FRACTION` of
            :func:`available_memory`.
        error: The library error class raised.

    Raises:
        error: naming ``name = value``, the estimate, the limit and ``option``.
    """
    raise_it = f" ({option} raises it)" if option else ""
    if limit is not None and not estimate <= limit:  # NaN and inf included
        raise error(f"{what}: {name} = {value!r} asks for {_amount(estimate)} {unit}, over the limit of "
                    f"{limit:.3g}{raise_it}", name=name, value=value)
    free = available_memory()
    if free is not None and not nbytes <= MEMORY_FRACTION * free:
        raise error(f"{what}: {name} = {value!r} needs {nbytes / 2**30:.3g} GiB, more than {MEMORY_FRACTION:.0%} "
                    f"of the {free / 2**30:.3g} GiB of memory available now", name=name, value=value)
