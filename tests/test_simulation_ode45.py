"""``simulate(method="matlab-ode45")``: MATLAB's ode45 on Pinocchio's dynamics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import StateError, TwoLinkParameters, load_arm, simulate
from twolink_pin.cli import main
from twolink_pin.reference import closed_form
from twolink_pin.simulation.matlab import ode45
from twolink_pin.simulation.trajectory import Trajectory

Q0, V0 = (math.pi / 3, math.pi / 4), (0.0, 0.0)


def test_own_output_points_and_matlab_defaults():
    arm = load_arm(TwoLinkParameters.paper("printed"))
    run = simulate(arm, Q0, V0, 2.0, method="matlab-ode45")
    assert (run.metadata.rtol, run.metadata.atol) == (1e-3, 1e-6)
    nsteps = int(run.message.split()[0])
    assert len(run.t) == 1 + 4 * nsteps and run.t[0] == 0.0 and run.t[-1] == 2.0
    assert run.nfev == int(run.message.split(", ")[2].split()[0])


def test_pinocchio_and_the_closed_form_take_the_same_steps():
    p = TwoLinkParameters.paper("slender-rod")
    damping = [0.3, 0.1]
    arm = load_arm(p, damping=damping)
    run = simulate(arm, Q0, V0, 3.0, method="matlab-ode45", rtol=1e-8, atol=1e-10)
    ref = ode45(closed_form.state_derivative(p, damping=damping), [0, 3.0], [*Q0, *V0], rtol=1e-8, atol=1e-10)
    # The ledger (dissipated energy) rides along as a quadrature: it does not steer the steps.
    # The step sizes carry the rounding of the error estimate (a difference of close stage
    # values), so Pinocchio's last bits move them slightly, not their number.
    assert run.t.shape == ref.t.shape
    np.testing.assert_allclose(run.t, ref.t, rtol=1e-5, atol=1e-12)
    np.testing.assert_allclose(run.q, ref.y[:, :2], atol=1e-6)
    np.testing.assert_allclose(run.v, ref.y[:, 2:], atol=1e-5)
    assert run.dissipated[-1] > 1.0 and run.energy_drift() < 1e-6


def test_samples_are_matlab_tspan_points():
    arm = load_arm(TwoLinkParameters.paper("slender-rod"))
    t_eval = np.linspace(0.5, 2.0, 7)
    run = simulate(arm, Q0, V0, 2.0, method="matlab-ode45", t_eval=t_eval, rtol=1e-6, atol=1e-9)
    np.testing.assert_array_equal(run.t, t_eval)
    fine = simulate(arm, Q0, V0, 2.0, t_eval=t_eval)
    np.testing.assert_allclose(run.q, fine.q, atol=1e-4)
    two = simulate(arm, Q0, V0, 2.0, method="matlab-ode45", samples=2)
    assert len(two.t) == 2 and two.t[-1] == 2.0


def test_bad_options_are_refused():
    arm = load_arm(TwoLinkParameters.paper("slender-rod"))
    with pytest.raises(StateError, match="first_step"):
        simulate(arm, Q0, V0, 1.0, method="matlab-ode45", first_step=0.1)
    with pytest.raises(StateError, match="refine"):
        simulate(arm, Q0, V0, 1.0, method="matlab-ode45", refine=0)
    with pytest.raises(StateError, match="unknown method"):
        simulate(arm, Q0, V0, 1.0, method="matlab-ode23")


def test_cli_simulate_with_matlab_ode45(tmp_path, capsys):
    out = tmp_path / "run.npz"
    assert main(["simulate", "paper:slender-rod", "--method", "matlab-ode45", "--rtol", "1e-4", "--atol", "1e-8",
                 "--t-final", "2", "--out", str(out)]) == 0
    run = Trajectory.load(out)
    assert run.metadata.method == "matlab-ode45" and run.metadata.rtol == 1e-4
    assert (len(run.t) - 1) % 4 == 0
    assert "matlab-ode45 rtol=0.0001" in capsys.readouterr().out
