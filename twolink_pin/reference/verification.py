"""Agreement figures of the arm model against independent references.

``twolink verify`` prints them; the test suite checks the same comparisons with its own
code and tolerances. References: the closed form (docs/model.md §2), a sympy
Euler-Lagrange derivation from positions (:mod:`twolink_pin.reference.symbolic`), central finite
differences, and the round trip ``inverse_dynamics(forward_dynamics(tau)) = tau``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.parameters import Spring, TwoLinkParameters
from ..urdf_io.loading import load_arm
from . import closed_form as cf


@dataclass(frozen=True)
class Agreement:
    """Worst relative error of one comparison over ``cases`` random cases."""

    quantity: str
    reference: str
    worst_relative_error: float
    cases: int


def _rel(ours: np.ndarray, ref: np.ndarray) -> float:
    ref = np.asarray(ref, dtype=float)
    return float(np.max(np.abs(np.asarray(ours, dtype=float) - ref)) / max(1.0, float(np.max(np.abs(ref)))))


def random_arm(rng: np.random.Generator) -> tuple[TwoLinkParameters, list[Spring], np.ndarray]:
    """Random parameters (lengths 0.2-2 m, masses 0.1-5 kg), springs and damping."""
    l1, l2 = rng.uniform(0.2, 2.0, size=2)
    p = TwoLinkParameters(
        l1=l1, l2=l2, m1=rng.uniform(0.1, 5.0), m2=rng.uniform(0.1, 5.0),
        lc1=rng.uniform(0.05, 1.0) * l1, lc2=rng.uniform(0.05, 1.0) * l2,
        I1=rng.uniform(0.0, 2.0), I2=rng.uniform(0.0, 2.0), g=rng.uniform(0.0, 20.0),
    )
    springs = [Spring(rng.uniform(0, 50), rng.uniform(-np.pi, np.pi)) for _ in range(2)]
    return p, springs, rng.uniform(0.0, 2.0, size=2)


def pinocchio_vs_closed_form(arms: int = 20, states: int = 10, seed: int = 0) -> list[Agreement]:
    """Arm (Pinocchio) against the closed form: M, C, C v, G, FD, ID, energies, FD/ID round trip."""
    rng = np.random.default_rng(seed)
    worst: dict[str, float] = {k: 0.0 for k in ("M", "C", "Cv", "G", "FD", "ID", "E", "ID(FD)")}
    for _ in range(arms):
        p, springs, damping = random_arm(rng)
        arm = load_arm(p, springs=springs, damping=list(damping))
        kw = dict(stiffness=[s.stiffness for s in springs], rest_angle=[s.rest_angle for s in springs])
        for _ in range(states):
            q, v = rng.uniform(-2 * np.pi, 2 * np.pi, 2), rng.uniform(-6, 6, 2)
            tau, a = rng.uniform(-20, 20, 2), rng.uniform(-10, 10, 2)
            worst["M"] = max(worst["M"], _rel(arm.mass_matrix(q), cf.mass_matrix(p, q)))
            worst["C"] = max(worst["C"], _rel(arm.coriolis_matrix(q, v), cf.coriolis_matrix(p, q, v)))
            worst["Cv"] = max(worst["Cv"], _rel(arm.coriolis_matrix(q, v) @ v, cf.coriolis_vector(p, q, v)))
            worst["G"] = max(worst["G"], _rel(arm.gravity_torque(q), cf.gravity_torque(p, q)))
            fd_ref = cf.forward_dynamics(p, q, v, tau, damping=damping, **kw)
            worst["FD"] = max(worst["FD"], _rel(arm.forward_dynamics(q, v, tau), fd_ref))
            id_ref = cf.inverse_dynamics(p, q, v, a, damping=damping, **kw)
            worst["ID"] = max(worst["ID"], _rel(arm.inverse_dynamics(q, v, a), id_ref))
            e, e_ref = arm.energy(q, v), cf.energy(p, q, v, **kw)
            worst["E"] = max(worst["E"], _rel(np.array(e), np.array([float(x) for x in e_ref])))
            round_trip = arm.inverse_dynamics(q, v, arm.forward_dynamics(q, v, tau))
            worst["ID(FD)"] = max(worst["ID(FD)"], _rel(round_trip, tau))
    names = {
        "M": "mass matrix M(q)", "C": "Coriolis matrix C(q, v)", "Cv": "Coriolis torque C(q, v) v",
        "G": "gravity torque G(q)", "FD": "forward dynamics (springs, damping)",
        "ID": "inverse dynamics (springs, damping)", "E": "energies (T, V, U, E)",
        "ID(FD)": "inverse_dynamics(forward_dynamics(tau))",
    }
    n = arms * states
    return [
        Agreement(names[k], "tau itself" if k == "ID(FD)" else "closed form (docs/model.md §2)", worst[k], n)
        for k in worst
    ]


def closed_form_vs_sympy(cases: int = 30, seed: int = 1) -> list[Agreement]:
    """The closed form against the sympy Euler-Lagrange derivation (lambdified)."""
    import sympy as sp

    from .symbolic import derive_equations

    model = derive_equations()
    s = model.symbols
    order = ["l1", "l2", "m1", "m2", "lc1", "lc2", "I1", "I2", "g", "k1", "k2", "q01", "q02", "d1", "d2",
             "q1", "q2", "dq1", "dq2", "ddq1", "ddq2"]
    args = [s[name] for name in order]
    f_m = sp.lambdify(args, model.mass_matrix, "numpy")
    f_c = sp.lambdify(args, model.coriolis, "numpy")
    f_g = sp.lambdify(args, model.gravity_torque, "numpy")
    f_lhs = sp.lambdify(args, model.lhs, "numpy")
    f_t = sp.lambdify(args, model.kinetic, "numpy")
    rng = np.random.default_rng(seed)
    worst = {"M": 0.0, "Cv": 0.0, "G": 0.0, "ID": 0.0, "T": 0.0}
    for _ in range(cases):
        p, springs, damping = random_arm(rng)
        q, v, a = rng.uniform(-4, 4, 2), rng.uniform(-5, 5, 2), rng.uniform(-10, 10, 2)
        stiffness, rest = [x.stiffness for x in springs], [x.rest_angle for x in springs]
        vals = [p.l1, p.l2, p.m1, p.m2, p.lc1, p.lc2, p.I1, p.I2, p.g, *stiffness, *rest,
                damping[0], damping[1], q[0], q[1], v[0], v[1], a[0], a[1]]
        worst["M"] = max(worst["M"], _rel(cf.mass_matrix(p, q), np.array(f_m(*vals), dtype=float)))
        worst["Cv"] = max(worst["Cv"], _rel(cf.coriolis_vector(p, q, v), np.array(f_c(*vals), dtype=float).ravel()))
        worst["G"] = max(worst["G"], _rel(cf.gravity_torque(p, q), np.array(f_g(*vals), dtype=float).ravel()))
        id_ours = cf.inverse_dynamics(p, q, v, a, stiffness=stiffness, rest_angle=rest, damping=damping)
        worst["ID"] = max(worst["ID"], _rel(id_ours, np.array(f_lhs(*vals), dtype=float).ravel()))
        worst["T"] = max(worst["T"], _rel(np.array([cf.energy(p, q, v).kinetic]), np.array([float(f_t(*vals))])))
    names = {"M": "mass matrix M(q)", "Cv": "Coriolis torque C(q, v) v", "G": "gravity torque G(q)",
             "ID": "full equation of motion (springs, damping)", "T": "kinetic energy T"}
    reference = "sympy Euler-Lagrange from positions"
    return [Agreement(f"closed form: {names[k]}", reference, worst[k], cases) for k in worst]


def derivatives_vs_finite_differences(cases: int = 30, seed: int = 2, step: float = 1e-6) -> list[Agreement]:
    """ABA derivatives (springs and damping included) against central differences."""
    rng = np.random.default_rng(seed)
    worst = [0.0, 0.0, 0.0]
    for _ in range(cases):
        p, springs, damping = random_arm(rng)
        arm = load_arm(p, springs=springs, damping=list(damping))
        q, v, tau = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-10, 10, 2)
        analytic = arm.forward_dynamics_derivatives(q, v, tau)
        for k, (which, x0) in enumerate((("q", q), ("v", v), ("tau", tau))):
            cols = []
            for i in range(2):
                e = np.zeros(2)
                e[i] = step
                args_p = {"q": q, "v": v, "tau": tau}
                args_m = dict(args_p)
                args_p[which] = x0 + e
                args_m[which] = x0 - e
                cols.append((arm.forward_dynamics(**args_p) - arm.forward_dynamics(**args_m)) / (2 * step))
            worst[k] = max(worst[k], _rel(analytic[k], np.array(cols).T))
    return [
        Agreement(f"d(forward dynamics)/d{w}", f"central differences, h = {step:g}", worst[i], cases)
        for i, w in enumerate(("q", "v", "tau"))
    ]


def all_agreements(quick: bool = False) -> list[Agreement]:
    """Every comparison; ``quick`` uses fewer random cases."""
    scale = 1 if quick else 3
    return (
        pinocchio_vs_closed_form(arms=5 * scale, states=5 * scale)
        + closed_form_vs_sympy(cases=10 * scale)
        + derivatives_vs_finite_differences(cases=10 * scale)
    )
