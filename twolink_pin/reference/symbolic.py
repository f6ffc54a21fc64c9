r"""The two-link arm's equations of motion derived symbolically (sympy), and the
evidence for the paper's errata (docs/model.md §3).

The derivation starts from positions, not from the paper's energies: the centres of
mass are at

.. math::

    c_1 = l_{c1} (\cos q_1, \sin q_1), \quad
    c_2 = l_1 (\cos q_1, \sin q_1) + l_{c2} (\cos(q_1 + q_2), \sin(q_1 + q_2))

so ``T = 1/2 m_1 |c_1'|^2 + 1/2 I_1 q_1'^2 + 1/2 m_2 |c_2'|^2 + 1/2 I_2 (q_1' + q_2')^2``,
``V = g (m_1 c_{1,z} + m_2 c_{2,z})``, ``U = 1/2 sum k_i (q_i - q0_i)^2`` and, from
``L = T - V - U``, the Euler-Lagrange equations
``d/dt dL/dq' - dL/dq = tau - D q'`` with ``d/dt dL/dq' = (d2L/dq'dq') q'' +
(d2L/dq'dq) q'``.  sympy is imported on first use.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any


@dataclass(frozen=True)
class SymbolicModel:
    """The derived model; every entry is a sympy expression or matrix.

    Attributes:
        symbols: Name -> sympy symbol (``l1, l2, m1, m2, lc1, lc2, I1, I2, g, k1, k2,
            q01, q02, d1, d2, q1, q2, dq1, dq2, ddq1, ddq2``).
        kinetic: T(q, q').
        gravity: V(q).
        spring: U(q).
        lhs: ``d/dt dL/dq' - dL/dq + D q'`` (2x1): the motor torque.
        mass_matrix: M(q) (2x2), the coefficients of q''.
        coriolis: C(q, q') q' (2x1), the terms quadratic in q'.
        gravity_torque: G(q) = dV/dq (2x1).
        spring_torque_term: dU/dq (2x1), as it enters the left-hand side.
    """

    symbols: dict[str, Any]
    kinetic: Any
    gravity: Any
    spring: Any
    lhs: Any
    mass_matrix: Any
    coriolis: Any
    gravity_torque: Any
    spring_torque_term: Any


@lru_cache(maxsize=1)
def derive_equations() -> SymbolicModel:
    """Derive the equations of motion from T, V and U with sympy (cached)."""
    import sympy as sp

    names = "l1 l2 m1 m2 lc1 lc2 I1 I2 g k1 k2 q01 q02 d1 d2"
    s = dict(zip(names.split(), sp.symbols(names, real=True)))
    q1, q2, dq1, dq2, ddq1, ddq2 = sp.symbols("q1 q2 dq1 dq2 ddq1 ddq2", real=True)
    q, dq, ddq = sp.Matrix([q1, q2]), sp.Matrix([dq1, dq2]), sp.Matrix([ddq1, ddq2])
    c1 = sp.Matrix([s["lc1"] * sp.cos(q1), s["lc1"] * sp.sin(q1)])
    c2 = sp.Matrix([s["l1"] * sp.cos(q1), s["l1"] * sp.sin(q1)]) + sp.Matrix(
        [s["lc2"] * sp.cos(q1 + q2), s["lc2"] * sp.sin(q1 + q2)]
    )
    # Velocities by the chain rule: d/dt c = (dc/dq) q'.
    dc1, dc2 = c1.jacobian(q) * dq, c2.jacobian(q) * dq
    half = sp.Rational(1, 2)
    kinetic = sp.trigsimp(sp.expand(
        half * s["m1"] * dc1.dot(dc1)
        + half * s["I1"] * dq1**2
        + half * s["m2"] * dc2.dot(dc2)
        + half * s["I2"] * (dq1 + dq2) ** 2
    ))
    gravity = s["g"] * (s["m1"] * c1[1] + s["m2"] * c2[1])
    spring = half * (s["k1"] * (q1 - s["q01"]) ** 2 + s["k2"] * (q2 - s["q02"]) ** 2)
    lagrangian = kinetic - gravity - spring
    # Euler-Lagrange: d/dt dL/dq' = (d2L/dq'dq') q'' + (d2L/dq'dq) q'.
    p_mom = sp.Matrix([lagrangian.diff(v) for v in (dq1, dq2)])
    dp_dt = p_mom.jacobian(dq) * ddq + p_mom.jacobian(q) * dq
    d_term = sp.Matrix([s["d1"] * dq1, s["d2"] * dq2])
    lhs = (dp_dt - sp.Matrix([lagrangian.diff(v) for v in (q1, q2)]) + d_term).applyfunc(
        lambda e: sp.trigsimp(sp.expand(e))
    )
    mass = lhs.jacobian(ddq).applyfunc(sp.trigsimp)
    g_torque = sp.Matrix([gravity.diff(v) for v in (q1, q2)]).applyfunc(sp.trigsimp)
    k_term = sp.Matrix([spring.diff(v) for v in (q1, q2)]).applyfunc(sp.factor)
    coriolis = (lhs - mass * ddq - g_torque - k_term - d_term).applyfunc(
        lambda e: sp.factor(sp.trigsimp(sp.expand(e)))
    )
    gravity_q, spring_q = gravity, spring
    s.update(q1=q1, q2=q2, dq1=dq1, dq2=dq2, ddq1=ddq1, ddq2=ddq2)
    return SymbolicModel(
        symbols=s,
        kinetic=kinetic,
        gravity=gravity_q,
        spring=spring_q,
        lhs=lhs,
        mass_matrix=mass,
        coriolis=coriolis,
        gravity_torque=g_torque,
        spring_torque_term=k_term,
    )


def paper_kinetic_energy() -> Any:
    """The kinetic energy as the paper prints it in eq. (6) (with ``m1 lc1``, ``m2 lc2``)."""
    import sympy as sp

    m = derive_equations()
    s = m.symbols
    half = sp.Rational(1, 2)
    return (
        half * s["m1"] * s["lc1"] * s["dq1"] ** 2
        + half * s["I1"] * s["dq1"] ** 2
        + half * s["m2"] * s["l1"] ** 2 * s["dq1"] ** 2
        + half * s["m2"] * s["lc2"] * (s["dq1"] + s["dq2"]) ** 2
        + s["m2"] * s["l1"] * s["lc2"] * s["dq1"] * sp.cos(s["q2"]) * (s["dq1"] + s["dq2"])
        + half * s["I2"] * (s["dq1"] + s["dq2"]) ** 2
    )


def paper_mass_matrix_11() -> Any:
    """M11 as the paper prints it in eqs. (14) and (24) (with the stray ``m2``)."""
    import sympy as sp

    s = derive_equations().symbols
    return (
        s["m1"] * s["lc1"] ** 2
        + s["m2"] * (s["l1"] ** 2 + s["lc2"] ** 2 + 2 * s["m2"] * s["l1"] * s["lc2"] * sp.cos(s["q2"]))
        + s["I1"]
        + s["I2"]
    )


def paper_spring_terms() -> Any:
    """The spring terms as the paper prints them in eqs. (24) and (25): ``-k_i q_i``."""
    import sympy as sp

    s = derive_equations().symbols
    return sp.Matrix([-s["k1"] * s["q1"], -s["k2"] * s["q2"]])


def errata_evidence() -> list[dict[str, Any]]:
    """Each symbolic erratum of docs/model.md §3 with the derivation that shows it.

    Returns a list of dicts with keys ``erratum`` (number in docs/model.md §3),
    ``equations`` (the paper's equation numbers), ``printed``, ``derived``,
    ``difference`` (printed - derived, simplified; all as strings), ``paper_wrong``
    (bool: the difference is not identically zero), ``vanishes_when`` (the special
    case in which the printed form happens to be right) and ``at_paper_values`` (the
    difference evaluated at the paper's Section 5 parameters and a sample state).
    """
    import sympy as sp

    m = derive_equations()
    s = m.symbols
    paper_values = {
        s["l1"]: 1, s["l2"]: 1, s["m1"]: 1, s["m2"]: 1, s["lc1"]: sp.Rational(1, 2),
        s["lc2"]: sp.Rational(1, 2), s["I1"]: 1, s["I2"]: 1, s["g"]: sp.Rational(49, 5),
    }
    sample_state = {s["q1"]: sp.pi / 3, s["q2"]: sp.pi / 4, s["dq1"]: 1, s["dq2"]: 1}
    out: list[dict[str, Any]] = []

    t_printed = paper_kinetic_energy()
    diff_t = sp.factor(sp.simplify(t_printed - m.kinetic))
    out.append({
        "erratum": 1,
        "equations": "(3), (4), (6), (11), (20)",
        "what": "kinetic energy printed with m1 lc1 and m2 lc2 where m1 lc1^2 and m2 lc2^2 belong",
        "printed": str(sp.expand(t_printed)),
        "derived": str(sp.expand(m.kinetic)),
        "difference": str(diff_t),
        "paper_wrong": bool(sp.simplify(diff_t) != 0),
        "vanishes_when": "lc1, lc2 in {0, 1} m",
        "at_paper_values": float(diff_t.subs(paper_values).subs(sample_state)),
    })

    m11_printed = paper_mass_matrix_11()
    diff_m = sp.factor(sp.simplify(m11_printed - m.mass_matrix[0, 0]))
    out.append({
        "erratum": 2,
        "equations": "(14), (24)",
        "what": "M11 carries a stray m2 inside the bracket: 2 m2 l1 lc2 cos q2",
        "printed": str(m11_printed),
        "derived": str(m.mass_matrix[0, 0]),
        "difference": str(diff_m),
        "paper_wrong": bool(sp.simplify(diff_m) != 0),
        "vanishes_when": "m2 = 1 kg (so harmless for the paper's own run)",
        "at_paper_values": float(diff_m.subs(paper_values).subs(sample_state)),
    })

    k_printed = paper_spring_terms()
    diff_k = (k_printed - m.spring_torque_term).applyfunc(sp.factor)
    out.append({
        "erratum": 3,
        "equations": "(24), (25)",
        "what": "spring terms printed as -k_i q_i; L = T - V - U gives +k_i (q_i - q0_i), a restoring spring",
        "printed": str(list(k_printed)),
        "derived": str(list(m.spring_torque_term)),
        "difference": str(list(diff_k)),
        "paper_wrong": bool(any(sp.simplify(d) != 0 for d in diff_k)),
        "vanishes_when": "k1 = k2 = 0 (the paper's only simulated case)",
        "at_paper_values": [
            float(d.subs({s["k1"]: 1, s["k2"]: 1, s["q01"]: 0, s["q02"]: 0}).subs(sample_state)) for d in diff_k
        ],
    })
    return out
