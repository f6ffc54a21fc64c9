"""The forensics of ``twolink reproduce``: its equations against the closed form, and its
conclusions computed from its numbers (each changes when the numbers do)."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from twolink_pin import TwoLinkParameters
from twolink_pin.errors import OutputPathError
from twolink_pin.reference import closed_form
from twolink_pin.reproduce import chaos, errata, forensics, report
from twolink_pin.reproduce.paper import paper_energy_inconsistency
from twolink_pin.reproduce.runner import reproduce, verdict

PAPER = forensics.paper_numbers()


def _row(reading="slender-rod", rtol=1e-4, atol=1e-8, samples=921, shift=0.0, equations="derived"):
    values = dict(PAPER)
    values["q2(10 s)"] += shift
    row = {"reading": reading, "equations": equations, "rtol": rtol, "atol": atol, "samples": samples,
           "nsteps": (samples - 1) // 4, "nfailed": 0, "nfevals": 1 + 6 * ((samples - 1) // 4), "success": True,
           "values": values}
    row.update(forensics.score(values, samples))
    return row


def test_closed_form_state_derivative_is_forward_dynamics(rng):
    p = TwoLinkParameters.paper("printed").replace(m2=1.7, lc1=0.3)
    k, r, d = [3.0, 1.5], [0.2, -0.4], [0.05, 0.3]
    f = closed_form.state_derivative(p, stiffness=k, rest_angle=r, damping=d)
    for _ in range(20):
        x = rng.normal(size=4) * 3
        expected = closed_form.forward_dynamics(p, x[:2], x[2:], stiffness=k, rest_angle=r, damping=d)
        np.testing.assert_allclose(f(0.0, x), np.concatenate([x[2:], expected]), rtol=1e-12, atol=1e-12)


def test_printed_equations_differ_from_the_derived_by_the_stray_m2_only(rng):
    p1 = TwoLinkParameters.paper("slender-rod")
    x = np.array([0.4, -1.1, 2.0, -0.5])
    np.testing.assert_allclose(forensics.printed_state_derivative(p1)(0, x), closed_form.state_derivative(p1)(0, x),
                               rtol=1e-14, atol=1e-13)
    p2 = p1.replace(m2=2.0)
    # As printed, M11 carries 2 m2^2 l1 lc2 cos q2 where 2 m2 l1 lc2 cos q2 belongs.
    m = closed_form.mass_matrix(p2, x[:2])
    m[0, 0] += 2 * p2.m2 * (p2.m2 - 1) * p2.l1 * p2.lc2 * math.cos(x[1])
    rhs = -closed_form.coriolis_vector(p2, x[:2], x[2:]) - closed_form.gravity_torque(p2, x[:2])
    np.testing.assert_allclose(forensics.printed_state_derivative(p2)(0, x)[2:], np.linalg.solve(m, rhs), rtol=1e-12)
    assert not np.allclose(forensics.printed_state_derivative(p2)(0, x), closed_form.state_derivative(p2)(0, x))


def test_printed_kinetic_energy_is_the_true_one_when_lc_equals_one():
    # m lc = m lc^2 when lc = 1 m: there the printed formula (eq. 6) is right.
    p = TwoLinkParameters(l1=1.0, l2=1.0, m1=1.3, m2=0.7, lc1=1.0, lc2=1.0, I1=0.2, I2=0.1, g=9.8)
    q, v = np.array([[0.3, 1.1], [2.0, -0.4]]), np.array([[1.0, -2.0], [0.5, 3.0]])
    np.testing.assert_allclose(forensics.printed_kinetic_energy(p, q, v), closed_form.energy(p, q, v).kinetic,
                               rtol=1e-14)
    half = TwoLinkParameters.paper("slender-rod")
    assert np.all(forensics.printed_kinetic_energy(half, q, v) > closed_form.energy(half, q, v).kinetic)


def test_score_turns_on_half_a_printed_unit_and_the_sample_count():
    assert forensics.score(dict(PAPER), 921)["reproduces"]
    off = dict(PAPER)
    off["max T"] += 0.49e-4
    assert forensics.score(off, 921)["reproduces"]
    off["max T"] += 0.02e-4
    s = forensics.score(off, 921)
    assert not s["reproduces"] and s["worst_quantity"] == "max T"
    assert s["worst_miss_printed_units"] == pytest.approx(0.51)
    assert not forensics.score(dict(PAPER), 917)["reproduces"]
    moved = dict(PAPER)
    moved["q1(10 s)"] = 1.0
    assert not forensics.score(dict(PAPER), 921, paper=moved)["reproduces"]


def test_the_verdict_follows_the_table():
    hit = forensics.summarise([_row(rtol=1e-3, atol=1e-6, shift=2e-3), _row()])
    assert hit["found"]["rtol"] == 1e-4
    text = forensics.verdict(hit)
    assert text.startswith("Of 2 settings searched, ode45 with RelTol = 1e-04, AbsTol = 1e-08")
    assert "it is the only setting that does." in text and "1 + 4 x 230 steps" in text
    assert "both forms" not in text
    assert forensics.headline(hit).startswith("the paper's numbers are ode45 with RelTol = 1e-04")
    miss = forensics.summarise([_row(rtol=1e-3, atol=1e-6, shift=2e-3), _row(shift=5e-4), _row(samples=917)])
    assert miss["found"] is None
    text = forensics.verdict(miss)
    assert text.startswith("**No setting of the 3 searched reproduces")
    assert "RelTol = 1e-04" in text and "5 units" in text  # the closest 921-sample row
    assert "RelTol = 1e-03" not in text


def test_two_forms_of_one_setting_are_said_to_be_one_setting():
    two = forensics.summarise([_row(), _row(equations="printed")], {"slender-rod": 3.6e-15})
    text = forensics.verdict(two)
    assert "it is the only setting that does." in text
    assert "both forms of the equations searched" in text and "within 3.6e-15 rad/s^2" in text
    assert "the search's 2 reproducing rows are this one setting" in text
    other = forensics.summarise([_row(), _row(equations="printed"), _row(atol=1e-9)])
    text = forensics.verdict(other)
    assert "it is the first of 2 settings that do (the others: slender-rod, RelTol 1e-04, AbsTol 1e-09)" in text
    assert "the search's 3 reproducing rows" not in text  # not one setting


def test_a_number_reached_after_the_runs_part_is_the_solvers():
    """The verdict turns on when the paper's run reaches the number against when it
    parts from the accurate solution, and says the difference in the number's unit."""
    before = forensics.arm_or_solver("max T", 36.7360, 36.4244, reached_s=2.07, parted_s=4.51)
    after = forensics.arm_or_solver("max T", 36.7360, 36.4244, reached_s=6.18, parted_s=4.51)
    assert before.startswith("property of the arm: reached at t = 2.07 s, before the runs part; +0.3116 J")
    assert after.startswith("artefact of the solver settings: the paper's run has it at t = 6.18 s, after it "
                            "parted from the accurate solution (t = 4.51 s); +0.3116 J")
    never = forensics.arm_or_solver("max T", 36.7360, 36.4244, reached_s=6.18, parted_s=None)
    assert never.startswith("property of the arm")
    final = forensics.arm_or_solver("q1(10 s)", -9.8314, 9.4850, reached_s=10.0, parted_s=4.51)
    assert final.startswith("artefact") and "-19.3164 rad from the accurate solution's 9.4850 rad" in final
    assert "%" not in final
    assert forensics.arm_or_solver("max q1'", 10.7907, 10.79072, 2.06, 4.51).endswith("gives the printed digits")
    assert "+0.0224 rad/s" in forensics.arm_or_solver("max q1'", 10.7907, 10.7683, 2.06, 4.51)


def _forensics_data(found: bool):
    rows = [_row()] if found else [_row(shift=5e-4)]
    data = forensics.summarise(rows)
    data["comparison"] = {"accurate_values": {"q1(10 s)": 9.485, "q2(10 s)": 41.4355},
                          "final_angle_error_rad": [-19.3, -34.8],
                          "energy": {"max_drift_J": 0.1403},
                          "inconsistency": {"run_J": 0.0836, "paper_J": paper_energy_inconsistency(),
                                            "explained": True}}
    return data


def test_chaos_and_errata_sentences_follow_the_forensics():
    chaos_data = {"readings": {"slender-rod": {"lyapunov_exponent_per_s": 1.47, "sweep": [
        {"energy_drift_J": 3.4, "q1_final": -9.1, "q2_final": 19.2}],
        "reference": {"q1_final": 9.485, "q2_final": 41.4355}}}}
    yes, no = _forensics_data(True), _forensics_data(False)
    assert "are what ode45 computes at RelTol 1e-04" in chaos.lead(yes)
    assert "No ode45 setting searched reproduces" in chaos.lead(no)
    assert "are the solver's, not the arm's" in errata.erratum_5(yes, chaos_data, {})
    assert "explains the paper's energy inconsistency" in errata.erratum_5(yes, chaos_data, {})
    unexplained = copy.deepcopy(yes)
    unexplained["comparison"]["inconsistency"]["explained"] = False
    assert "explains" not in errata.erratum_5(unexplained, chaos_data, {})
    assert "depend on the solver" in errata.erratum_5(no, chaos_data, {})
    assert "No ode45 setting searched reproduced them" in errata.erratum_5(no, chaos_data, {})
    assert verdict(yes, "slender-rod").startswith("**Result: the paper's numbers are ode45")
    assert forensics.verdict(yes) not in verdict(yes, "slender-rod")  # said once, in its own words
    assert "no ode45 setting searched reproduced its digits" in verdict(no, "slender-rod")
    assert verdict(no, None).startswith("**Result: no reading")


def test_the_reading_decision_says_which_evidence_decided():
    base = {"chosen_reading": "slender-rod", "reading_by_velocity_ranges": "slender-rod",
            "reading_by_paper_solver": "slender-rod"}
    assert "points the same way" in report.decision_lines(base)[1]
    other = dict(base, reading_by_velocity_ranges="printed")
    assert "would have chosen the printed reading" in report.decision_lines(other)[1]
    ranges_only = dict(base, reading_by_paper_solver=None)
    assert "no solver setting reproduced" in report.decision_lines(ranges_only)[1]
    none = dict(base, chosen_reading=None, reading_by_paper_solver=None, reading_by_velocity_ranges=None)
    assert "No inertia reading reproduces" in report.decision_lines(none)[1]


def test_rounding_sensitivity_counts_settings_where_the_two_forms_part():
    rows = [_row(), _row(equations="printed"), _row(rtol=1e-3, atol=1e-6, samples=649),
            _row(rtol=1e-3, atol=1e-6, samples=657, equations="printed")]
    sens = forensics.rounding_sensitivity(rows)
    assert sens["compared"] == 2 and sens["differ"] == 1
    assert sens["examples"][0]["derived"] == 649 and sens["examples"][0]["printed"] == 657


def test_reproduce_does_not_create_missing_parent_folders(tmp_path):
    with pytest.raises(OutputPathError, match="its parent .* is not a folder"):
        reproduce(tmp_path / "missing" / "out", sections=[])
    assert not (tmp_path / "missing").exists()


def test_the_kinetic_energy_finding_follows_the_numbers():
    correct = forensics.kinetic_energy_finding(99.4865, 36.7360, 36.7360)
    assert "not the paper's" in correct and "used the correct kinetic energy" in correct
    printed = forensics.kinetic_energy_finding(36.7360, 30.0, 36.7360)
    assert "as the paper's" in printed and "used the printed (wrong)" in printed
    assert "cannot be told" in forensics.kinetic_energy_finding(50.0, 40.0, 36.7360)


def test_unknown_runs_and_quantities_are_parameter_errors(tmp_path):
    from twolink_pin import ParameterError
    from twolink_pin.reproduce.figures import comparison_figure
    from twolink_pin.reproduce.runs import Context

    with pytest.raises(ParameterError, match="no run 'nope'"):
        Context(out_dir=tmp_path).run("nope")
    with pytest.raises(ParameterError, match="quantity must be angles, velocities or energies"):
        comparison_figure([], "torques", tmp_path / "x.png", "title")


def test_a_section_reads_another_by_name_whatever_their_order(tmp_path):
    from twolink_pin import ParameterError
    from twolink_pin.reproduce.runs import Context

    calls = []

    def table(ctx):
        calls.append("table")
        return "", {"chosen_reading": "slender-rod"}, []

    def later(ctx):
        calls.append("later")
        return "", {"reading": ctx.reading_for_extensions, "table": ctx.result("paper_table")}, []

    ctx = Context(out_dir=tmp_path, sections={"later": later, "paper_table": table})
    assert ctx.section_result("later").data == {"reading": "slender-rod", "table": {"chosen_reading": "slender-rod"}}
    assert ctx.section_result("paper_table").data == {"chosen_reading": "slender-rod"}
    assert calls == ["later", "table"]  # the table ran once, when the later section asked for it
    alone = Context(out_dir=tmp_path, sections={"later": later})  # no table in this report: the default reading
    assert alone.section_result("later").data == {"reading": "printed", "table": None}
    with pytest.raises(ParameterError, match="no section 'figures'"):
        alone.section_result("figures")

    def first(ctx):
        return "", {"x": ctx.result("second")}, []

    def second(ctx):
        return "", {"x": ctx.result("first")}, []

    with pytest.raises(ParameterError, match="first -> second -> first need each other"):
        Context(out_dir=tmp_path, sections={"first": first, "second": second}).section_result("first")
