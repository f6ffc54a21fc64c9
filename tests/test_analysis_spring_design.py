"""Spring design: the least-squares optimum against a brute-force grid search of the same cost."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import ParameterError, StateError, TwoLinkParameters, load_arm
from twolink_pin.analysis import design_springs, pose_grid, quintic, sinusoid
from twolink_pin.reference import closed_form as cf
from twolink_pin.reproduce.shipped import PAPER_SPRINGS

PAPER = TwoLinkParameters.paper("printed")


def _grid_minimum(motion, joint, k_range, q0_range, n=201, levels=3):
    """Brute force: least mean-square motor torque of one joint over a (k, q0) grid
    (closed-form torques), refined twice on a finer grid around the best cell."""
    base = cf.inverse_dynamics(PAPER, motion.q, motion.v, motion.a)[:, joint]
    q = motion.q[:, joint]
    (k_lo, k_hi), (q_lo, q_hi) = k_range, q0_range
    for _ in range(levels):
        ks = np.linspace(k_lo, k_hi, n)
        q0s = np.linspace(q_lo, q_hi, n)
        kk, qq = np.meshgrid(ks, q0s, indexing="ij")
        tau = base[None, None, :] + kk[..., None] * (q[None, None, :] - qq[..., None])
        cost = np.einsum("ijn,n->ij", tau**2, motion.weights)
        i, j = np.unravel_index(np.argmin(cost), cost.shape)
        dk, dq = ks[1] - ks[0], q0s[1] - q0s[0]
        k_lo, k_hi = max(k_range[0], ks[i] - 3 * dk), min(k_range[1], ks[i] + 3 * dk)
        q_lo, q_hi = max(q0_range[0], q0s[j] - 3 * dq), min(q0_range[1], q0s[j] + 3 * dq)
    return cost[i, j], ks[i], q0s[j]


MOTIONS = {
    "quintic": lambda: quintic([math.pi / 3, math.pi / 4], [math.pi / 2, -0.3], 2.0, samples=301),
    "sinusoid": lambda: sinusoid([1.2, 0.3], [0.6, 0.9], [0.4, 0.3], 5.0, samples=301),
    "poses": lambda: pose_grid([(0.2, math.pi - 0.2), (-1.2, 1.2)], 9),
}


@pytest.mark.parametrize("name", list(MOTIONS))
def test_optimum_beats_and_matches_a_brute_force_grid(name):
    motion = MOTIONS[name]()
    arm = load_arm(PAPER)
    design = design_springs(arm, motion, stiffness_bounds=(0.0, 40.0), rest_angle_bounds=(-math.pi, math.pi))
    for j in range(2):
        best, *_ = _grid_minimum(motion, j, (0.0, 40.0), (-math.pi, math.pi))
        opt = design.optimal.rms[j] ** 2
        assert opt <= best * (1 + 1e-12)  # no grid point beats the optimum
        assert opt >= best * (1 - 1e-4)  # and the refined grid gets within 1e-4


def test_active_bounds_match_a_bounded_grid_search():
    motion = MOTIONS["poses"]()
    arm = load_arm(PAPER)
    design = design_springs(arm, motion, stiffness_bounds=[(0.0, 5.0), (1.0, 2.0)],
                            rest_angle_bounds=[(0.0, 1.0), (-0.1, 0.1)])
    for j, (kr, qr) in enumerate([((0.0, 5.0), (0.0, 1.0)), ((1.0, 2.0), (-0.1, 0.1))]):
        best, *_ = _grid_minimum(motion, j, kr, qr)
        opt = design.optimal.rms[j] ** 2
        assert opt <= best * (1 + 1e-12) and opt >= best * (1 - 1e-4)
        s = design.springs[j]
        assert kr[0] - 1e-12 <= s.stiffness <= kr[1] + 1e-12 and qr[0] - 1e-12 <= s.rest_angle <= qr[1] + 1e-12
    assert "k_hi" in design.at_bound[0]


def test_savings_are_reported_against_no_springs_and_the_paper_springs():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    design = design_springs(arm, MOTIONS["quintic"](), references={"paper springs": PAPER_SPRINGS})
    assert list(design.references) == ["no springs", "paper springs"]  # the arm's springs are the paper's
    none = design.references["no springs"]
    paper = design.references["paper springs"]
    assert design.saving("no springs") == pytest.approx(1 - design.optimal.rms_total / none.rms_total)
    assert design.saving("paper springs") == pytest.approx(1 - design.optimal.rms_total / paper.rms_total)
    assert design.optimal.rms_total <= min(none.rms_total, paper.rms_total)
    # the arm's own springs do not change what is optimal (they are replaced)
    design_free = design_springs(load_arm(PAPER), MOTIONS["quintic"]())
    np.testing.assert_allclose(design.stiffness, design_free.stiffness, rtol=1e-9)


def test_one_pose_gets_the_softest_balancing_spring():
    # a single pose is balanced exactly by any k with k (q - q0) = -G; the design picks k = k_lo
    arm = load_arm(PAPER)
    from twolink_pin.analysis import poses

    pose = np.array([0.4, 0.3])
    design = design_springs(arm, poses([pose]), stiffness_bounds=(2.0, 50.0), rest_angle_bounds=(-20.0, 20.0))
    np.testing.assert_allclose(design.optimal.rms, 0.0, atol=1e-9)
    np.testing.assert_allclose(design.stiffness, [2.0, 2.0], rtol=1e-6)
    # with the default rest-angle bounds (+-2 pi) joint 1 would need q0 = 9 rad: it sits on the bound
    g1 = cf.gravity_torque(PAPER, pose)[0]
    design = design_springs(arm, poses([pose]), stiffness_bounds=(2.0, 50.0))
    assert design.at_bound[0] == ("q0_hi",)
    assert design.springs[0].stiffness == pytest.approx(g1 / (2 * math.pi - pose[0]), rel=1e-9)


def test_bad_bounds_and_motions_are_refused():
    arm = load_arm(PAPER)
    motion = MOTIONS["quintic"]()
    with pytest.raises(ParameterError, match=r"stiffness_bounds for joint 'joint1': lower bound 5 N m/rad > upper"):
        design_springs(arm, motion, stiffness_bounds=(5.0, 1.0))
    with pytest.raises(ParameterError, match=r"rest_angle_bounds for joint 'joint2': lower bound 1 rad > upper"):
        design_springs(arm, motion, rest_angle_bounds=[(0.0, 1.0), (1.0, -1.0)])
    with pytest.raises(ParameterError, match=r"lower bound -1 N m/rad is below 0"):
        design_springs(arm, motion, stiffness_bounds=(-1.0, 1.0))
    with pytest.raises(ParameterError, match="unknown joint"):
        design_springs(arm, motion, stiffness_bounds={"elbow": (0.0, 1.0)})
    with pytest.raises(StateError, match=r"the motion has 1 joint\(s\)"):
        design_springs(arm, quintic([0.0], [1.0], 1.0))
