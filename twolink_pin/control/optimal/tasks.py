"""The jobs an optimal motion does: a rest-to-rest move in a given time, a swing-up.

A :class:`Task` is a start state, a goal state and a duration; :func:`parse_task` reads
the command line's ``move:Q_START:Q_END:T`` (angles comma separated [rad], ``pi``
allowed) and ``swing-up:T`` (the planar arm from hanging, ``q = (-pi/2, 0, ...)``, to
upright, ``q = (pi/2, 0, ...)``, both at rest).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ...checks import FloatArray, positive, vector
from ...errors import ParameterError, StateError
from ...numbers import parse_number


@dataclass(frozen=True)
class Task:
    """Go from ``x_start`` to ``x_goal`` (each ``(2 nv,)`` [rad, rad/s]) in ``duration`` [s].

    Attributes:
        name: ``"move"`` or ``"swing-up"``.
        x_start: Start state ``(q, v)``.
        x_goal: Goal state ``(q, v)``.
        duration: Time allowed [s], > 0.
        description: One line for tables.
    """

    name: str
    x_start: FloatArray
    x_goal: FloatArray
    duration: float
    description: str

    @property
    def nv(self) -> int:
        """Number of joints."""
        return self.x_start.shape[0] // 2


def move(q_start: ArrayLike, q_end: ArrayLike, duration: float) -> Task:
    """A rest-to-rest move from ``q_start`` to ``q_end`` [rad] in ``duration`` [s].

    Raises:
        StateError: non-finite angles, different lengths, or a duration that is not > 0.
    """
    qa = vector(q_start, "q_start")
    qb = vector(q_end, "q_end", qa.size)
    if qa.shape != qb.shape:
        raise StateError(f"q_start has {qa.size} angles and q_end {qb.size}", name="q_end", value=qb.tolist())
    t = positive(duration, "duration", "s")
    z = np.zeros_like(qa)
    return Task("move", np.concatenate([qa, z]), np.concatenate([qb, z]), t,
                f"move from {np.round(qa, 4).tolist()} to {np.round(qb, 4).tolist()} rad in {t:g} s")


def swing_up(duration: float, nv: int = 2) -> Task:
    """From hanging (``q1 = -pi/2``, the others 0) to upright (``q1 = pi/2``) at rest in ``duration`` [s]."""
    t = positive(duration, "duration", "s")
    qa, qb = np.zeros(nv), np.zeros(nv)
    qa[0], qb[0] = -math.pi / 2, math.pi / 2
    z = np.zeros(nv)
    return Task("swing-up", np.concatenate([qa, z]), np.concatenate([qb, z]), t,
                f"swing-up from hanging to upright in {t:g} s")


def parse_task(text: str, nv: int) -> Task:
    """``move:Q_START:Q_END:T`` or ``swing-up:T`` for an arm of ``nv`` joints.

    Raises:
        ParameterError: an unknown task or a malformed field (the message quotes it).
        StateError: angles of the wrong count, or a duration that is not > 0.
    """
    kind, _, rest = text.partition(":")
    fields = rest.split(":") if rest else []
    try:
        if kind == "move" and len(fields) == 3:
            qa = [parse_number(p, "Q_START") for p in fields[0].split(",")]
            qb = [parse_number(p, "Q_END") for p in fields[1].split(",")]
            if len(qa) != nv or len(qb) != nv:
                raise StateError(f"--task {text!r}: Q_START and Q_END need {nv} angles each (one per joint)",
                                 name="task", value=text)
            return move(qa, qb, parse_number(fields[2], "T"))
        if kind == "swing-up" and len(fields) == 1:
            return swing_up(parse_number(fields[0], "T"), nv)
    except StateError as err:
        raise StateError(f"--task {text!r}: {err}", name="task", value=text) from err
    raise ParameterError(f"--task {text!r}: expected move:Q_START:Q_END:T or swing-up:T", name="task", value=text)
