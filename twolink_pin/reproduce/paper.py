"""What the paper printed: the numbers of its Section 5 (docs/model.md §4), the target of
the reproduction, with the precision they were printed to."""

from __future__ import annotations

#: The paper's last printed decimal: every number of its Section 5 has four.
PRINTED_UNIT = 1e-4
#: A number reproduces a printed one when it rounds to it: within half a printed unit.
PRINTED_DIGITS = 0.5 * PRINTED_UNIT
#: The paper's sample count: MATLAB's ode45 returns 1 + Refine x steps rows (Refine = 4).
PAPER_SAMPLES = 921

#: docs/model.md §4, with units; pairs are (start, end) or (min, max).
PAPER_TABLE: tuple[tuple[str, str, str, tuple[float, ...]], ...] = (
    ("energy", "total energy (constant)", "J", (17.4636,)),
    ("q_initial", "q1, q2 at t = 0", "rad", (1.0472, 0.7854)),
    ("q_final", "q1, q2 at t = 10 s", "rad", (-9.8314, 6.6568)),
    ("v1_range", "q1' range", "rad/s", (-10.9336, 10.7907)),
    ("v2_range", "q2' range", "rad/s", (-30.5479, 28.8705)),
    ("kinetic_range", "kinetic energy range", "J", (0.0, 36.7360)),
    ("gravity_range", "potential energy range", "J", (-19.1888, 17.4636)),
)
PAPER_VALUES: dict[str, tuple[float, ...]] = {key: value for key, _, _, value in PAPER_TABLE}

#: The published numbers a solver setting must reproduce (the others are the initial
#: state and E(0), which any solver gets right): (row key, index in the row, name).
SOLVER_DEPENDENT: tuple[tuple[str, int, str], ...] = (
    ("q_final", 0, "q1(10 s)"),
    ("q_final", 1, "q2(10 s)"),
    ("v1_range", 0, "min q1'"),
    ("v1_range", 1, "max q1'"),
    ("v2_range", 0, "min q2'"),
    ("v2_range", 1, "max q2'"),
    ("kinetic_range", 1, "max T"),
    ("gravity_range", 0, "min V"),
)

#: The unit of each of :data:`SOLVER_DEPENDENT`, from its row of :data:`PAPER_TABLE`.
UNITS: dict[str, str] = {name: next(unit for k, _, unit, _ in PAPER_TABLE if k == key)
                         for key, _, name in SOLVER_DEPENDENT}


def paper_energy_inconsistency() -> float:
    """max T - (E - min V) of the paper's own numbers [J]: 0 if its E were constant."""
    e, = PAPER_VALUES["energy"]
    return PAPER_VALUES["kinetic_range"][1] - (e - PAPER_VALUES["gravity_range"][0])


def final_angles_text() -> str:
    """The paper's final angles as printed, e.g. ``"(-9.8314, 6.6568 rad)"``."""
    q1, q2 = PAPER_VALUES["q_final"]
    return f"({q1:.4f}, {q2:.4f} rad)"


def energy_inconsistency_text() -> str:
    """The paper's max T - (E - min V) written out with its own numbers."""
    return (f"{PAPER_VALUES['kinetic_range'][1]:.4f} - ({PAPER_VALUES['energy'][0]:.4f} + "
            f"{-PAPER_VALUES['gravity_range'][0]:.4f})")
