"""simulate_batch warns when its RK4 step is too coarse for the arm's fastest mode."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from twolink_pin import PhysicsWarning, load_arm, simulate_batch

from .analysis_models import pendulum_urdf


def _pendulum():
    # Hanging equilibrium of a spring pendulum: q = -pi/2 with the spring relaxed there,
    # omega^2 = (k + m g lc) / (I + m lc^2), and RK4's stability limit h = 2 sqrt(2) / omega.
    m, lc, inertia, k = 1.3, 0.4, 0.05, 400.0
    arm = load_arm(pendulum_urdf(m=m, lc=lc, inertia=inertia, k=k, q0=-math.pi / 2), gravity=9.81)
    omega = math.sqrt((k + m * 9.81 * lc) / (inertia + m * lc**2))
    return arm, 2.0 * math.sqrt(2.0) / omega


def test_a_step_beyond_the_rk4_stability_limit_warns_and_the_run_really_diverges() -> None:
    arm, h_max = _pendulum()
    q0 = np.array([[-math.pi / 2 + 0.01]])
    dt = 1.05 * h_max
    t_final = 400 * dt
    with pytest.warns(PhysicsWarning, match="exceeds the largest stable RK4 step"):
        out = simulate_batch(arm, q0, np.zeros((1, 1)), t_final, dt=dt, samples=2)
    # The warning is right: the amplitude grew (or overflowed) instead of staying 0.01 rad.
    final = out.q[-1, 0, 0]
    assert not out.finite[0] or abs(final + math.pi / 2) > 1.0


def test_a_fine_step_does_not_warn() -> None:
    arm, h_max = _pendulum()
    dt = h_max / 40
    with warnings.catch_warnings():
        warnings.simplefilter("error", PhysicsWarning)
        simulate_batch(arm, np.array([[-math.pi / 2 + 0.01]]), np.zeros((1, 1)), 100 * dt, dt=dt, samples=2)


def test_other_methods_are_not_judged_by_the_rk4_region() -> None:
    arm, h_max = _pendulum()
    with warnings.catch_warnings():
        warnings.simplefilter("error", PhysicsWarning)
        simulate_batch(arm, np.array([[-math.pi / 2]]), np.zeros((1, 1)), 10 * h_max, dt=h_max, method="euler")
