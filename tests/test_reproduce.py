"""``twolink reproduce``: every file is written, and the report's numbers are what the
API (and, where possible, an independent closed-form computation) gives."""

from __future__ import annotations

import importlib.util
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.integrate

from tests.quoted_commands import quoted, run_as_printed, with_marks
from twolink_pin import INERTIA_READINGS, Spring, TwoLinkParameters, load_arm, simulate
from twolink_pin.analysis.lyapunov import horizon, largest_lyapunov_exponent, variational_rhs
from twolink_pin.cli import main
from twolink_pin.reference import closed_form
from twolink_pin.reproduce import report as report_section
from twolink_pin.reproduce.errata import WRONG_SIGN_T_FINAL
from twolink_pin.reproduce.runner import reproduce
from twolink_pin.reproduce.runs import SPRING_SETS, ZERO_REST_SPRINGS
from twolink_pin.simulation.matlab import ode45

from .test_cited_files import cited_paths, missing_files

Q0 = (math.pi / 3, math.pi / 4)
#: docs/model.md §4 (the paper's printed values, the reproduction target).
PAPER_V = {"v1_range": (-10.9336, 10.7907), "v2_range": (-30.5479, 28.8705)}


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    return reproduce(out)


@pytest.fixture(scope="module")
def doc(result):
    return json.loads((result.out_dir / "report.json").read_text())


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path.name
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_every_file_is_written(result, doc):
    expected = {"report.md", "report.json", "chaos_tolerance.png", "chaos_divergence.png", "chaos_lyapunov.png",
                "errata_spring_sign.png", "compare_angles.png", "compare_velocities.png", "compare_energies.png",
                "spring_arm_equilibria.png", "spring_arm_modes.png", "spring_design_poses.png",
                "spring_design_move.png"}
    if importlib.util.find_spec("crocoddyl") is not None:  # the optimal-motions section draws its figure
        expected.add("optimal_swing_up.png")
    for name in [f"free-{r}" for r in INERTIA_READINGS] + ["paper-solver"] + list(SPRING_SETS):
        expected |= {f"fig2_angles_{name}.png", f"fig3_velocities_{name}.png", f"fig4_energies_{name}.png"}
    written = {p.name for p in result.out_dir.iterdir()}
    assert expected <= written
    assert not [n for n in written if n.endswith(".tmp")]
    assert set(doc["files"]) == expected
    for name in expected - {"report.md", "report.json"}:
        width, height = _png_size(result.out_dir / name)
        assert width >= 600 and height >= 300, name


def test_every_link_of_report_md_exists(result):
    text = (result.out_dir / "report.md").read_text()
    links = set(re.findall(r"\]\(([^)]+)\)", text))
    assert len(links) >= 20
    assert all((result.out_dir / link).is_file() for link in links)


def test_table_numbers_are_what_the_api_computes(doc):
    rows = {row["key"]: row for row in doc["sections"]["paper_table"]["rows"]}
    for reading in INERTIA_READINGS:
        p = TwoLinkParameters.paper(reading)
        arm = load_arm(p)
        run = simulate(arm, Q0, (0, 0), 10.0, samples=921)
        fine = simulate(arm, Q0, (0, 0), 10.0, samples=20001)
        got = {k: row["readings"][reading]["value"] for k, row in rows.items()}
        assert got["q_final"] == run.q[-1].tolist()
        assert got["q_initial"] == list(Q0)
        assert got["energy"][0] == pytest.approx(float(closed_form.energy(p, np.array(Q0), np.zeros(2)).total),
                                                 rel=1e-12)
        assert got["v1_range"] == [fine.v[:, 0].min(), fine.v[:, 0].max()]
        assert got["v2_range"] == [fine.v[:, 1].min(), fine.v[:, 1].max()]
        assert got["kinetic_range"][1] == np.max(fine.energy.kinetic)
        assert doc["sections"]["paper_table"]["energy_drift"][reading] == run.energy_drift()


def test_the_reading_is_decided_by_the_stated_criterion(result, doc):
    rows = {row["key"]: row for row in doc["sections"]["paper_table"]["rows"]}
    medians = {}
    for reading in INERTIA_READINGS:
        errors = [abs(ours - paper) / abs(paper)
                  for key, target in PAPER_V.items()
                  for ours, paper in zip(rows[key]["readings"][reading]["value"], target)]
        medians[reading] = float(np.median(errors))
    best = min(medians, key=medians.get)
    by_ranges = best if medians[best] <= report_section.DECISION_TOLERANCE else None
    found = doc["sections"]["forensics"]["found"]
    expected = found["reading"] if found is not None else by_ranges
    table = doc["sections"]["paper_table"]
    assert table["reading_by_velocity_ranges"] == by_ranges
    assert result.chosen_reading == expected == doc["meta"]["chosen_reading"]
    text = (result.out_dir / "report.md").read_text()
    assert f"**The {expected} reading reproduces the paper" in text


def test_chaos_numbers_are_what_the_api_computes(doc):
    chaos = doc["sections"]["chaos"]
    assert chaos["rtols"][0] == 1e-3 and chaos["rtols"][-1] == pytest.approx(1e-12)
    for reading in ("printed", "slender-rod"):
        d = chaos["readings"][reading]
        # ode45 at MATLAB's defaults, on the closed form (Python ode45: the same steps as the
        # compiled one the report uses)
        p = TwoLinkParameters.paper(reading)
        loose = ode45(closed_form.state_derivative(p), [0, 10.0], [*Q0, 0, 0], rtol=1e-3, atol=1e-6)
        assert [d["sweep"][0]["q1_final"], d["sweep"][0]["q2_final"]] == loose.y[-1, :2].tolist()
        e = closed_form.energy(p, loose.y[:, :2], loose.y[:, 2:]).total
        assert d["sweep"][0]["energy_drift_J"] == pytest.approx(float(np.max(np.abs(e - e[0]))), rel=1e-9)
        lam = d["lyapunov_exponent_per_s"]
        assert d["horizon_s"]["perturbation_1e-9"] == pytest.approx(math.log(0.1 / 1e-9) / lam)


def test_printed_sign_energy_matches_an_independent_closed_form_integration(result, doc):
    reading = result.chosen_reading or "printed"
    p = TwoLinkParameters.paper(reading)
    k = np.array([s.stiffness for s in ZERO_REST_SPRINGS])

    def wrong(_t, x):  # M q'' + C q' + G - K q = 0: the closed form with stiffness -k
        return np.concatenate([x[2:], closed_form.forward_dynamics(p, x[:2], x[2:], stiffness=-k)])

    sol = scipy.integrate.solve_ivp(wrong, (0, WRONG_SIGN_T_FINAL), [*Q0, 0, 0], method="DOP853",
                                    rtol=1e-12, atol=1e-12)
    q, v = sol.y[:2, -1], sol.y[2:, -1]
    physical = closed_form.energy(p, q, v, stiffness=k).total - closed_form.energy(p, np.array(Q0), np.zeros(2),
                                                                                     stiffness=k).total
    spring = doc["sections"]["errata"]["printed_sign_spring"]
    assert spring["injected_J_at"]["0.5"] == pytest.approx(float(physical), rel=1e-6)
    assert spring["input_work_J"] == pytest.approx(float(physical), rel=1e-6)
    assert [e["erratum"] for e in doc["sections"]["errata"]["symbolic"]] == [1, 2, 3]


def test_future_work_runs_conserve_energy_including_the_springs(result, doc):
    runs = {r["name"]: r for r in doc["sections"]["future_work"]["runs"]}
    reading = result.chosen_reading or "printed"
    p = TwoLinkParameters.paper(reading)
    for name, springs in SPRING_SETS.items():
        e0 = closed_form.energy(p, np.array(Q0), np.zeros(2), stiffness=[s.stiffness for s in springs],
                                rest_angle=[s.rest_angle for s in springs]).total
        assert runs[name]["E0"] == pytest.approx(float(e0), rel=1e-12)
        assert runs[name]["energy_drift"] < 1e-8
        assert runs[name]["T_plus_V_spread_J"] > 1.0  # the springs exchange energy with T + V
    names = [r.name for r in result.context.runs]
    assert names == [f"free-{r}" for r in INERTIA_READINGS] + ["paper-solver"] + list(SPRING_SETS)


def test_lyapunov_exponent_at_a_damped_stable_equilibrium_is_the_linearised_decay_rate():
    # At q = (pi/2, 0) with the paper's springs the tangent dynamics are linear with a constant
    # matrix A, so lambda = max Re eig(A); A is built here from the closed form.
    p = TwoLinkParameters.paper("printed")
    springs = [Spring(40.0, math.pi / 2), Spring(15.0, 0.0)]
    damping = np.array([0.4, 0.1])
    arm = load_arm(p, springs=springs, damping=damping)
    q_eq = np.array([math.pi / 2, 0.0])
    a, b = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g, p.m2 * p.lc2 * p.g
    stiffness = np.diag([40.0, 15.0]) + np.array([[-a - b, -b], [-b, -b]])
    m_inv = np.linalg.inv(closed_form.mass_matrix(p, q_eq))
    big_a = np.block([[np.zeros((2, 2)), np.eye(2)], [-m_inv @ stiffness, -m_inv @ np.diag(damping)]])
    expected = float(np.max(np.linalg.eigvals(big_a).real))
    lam, _, running = largest_lyapunov_exponent(arm, q_eq, np.zeros(2), 40.0)
    assert lam == pytest.approx(expected, abs=0.03)
    assert horizon(2.0, 1e-9) == pytest.approx(math.log(1e8) / 2.0)


def test_variational_right_hand_side_is_the_arms_dynamics_and_jacobians(rng):
    arm = load_arm(TwoLinkParameters.paper("slender-rod"), springs=[Spring(3.0, 0.2), Spring(2.0, -0.1)],
                   damping=[0.1, 0.2])
    rhs = variational_rhs(arm)
    for _ in range(5):
        y = rng.normal(size=8)
        a_q, a_v, _ = arm.forward_dynamics_derivatives(y[:2], y[2:4])
        expected = np.concatenate([y[2:4], arm.forward_dynamics(y[:2], y[2:4]), y[6:], a_q @ y[4:6] + a_v @ y[6:]])
        assert np.allclose(rhs(0.0, y), expected, rtol=1e-13, atol=1e-12)


def test_another_section_can_be_plugged_in(tmp_path):
    def extra(ctx):
        return "## Extra\n", {"runs": [r.name for r in ctx.all_runs()]}, []

    out = reproduce(tmp_path, sections=[("paper_table", report_section.section), ("extra", extra)])
    doc = json.loads((tmp_path / "report.json").read_text())
    assert doc["sections"]["extra"]["runs"] == [r.name for r in out.context.runs]
    assert "springs-preloaded" in doc["sections"]["extra"]["runs"]
    assert "## Extra" in (tmp_path / "report.md").read_text()


def test_cli_reports_an_unusable_output_folder_in_one_line(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["reproduce", "--out", str(blocker / "sub")]) != 0
    err = capsys.readouterr().err
    assert "cannot create the output folder" in err and len(err.strip().splitlines()) == 1


def test_spring_analysis_section_matches_the_closed_form(doc):
    # The spring arm's only equilibrium in the box is upright, where gravity and spring
    # torques both vanish; its modes solve det(H - w^2 M) = 0 with the closed-form
    # Hessian H = dG/dq + K and mass matrix M (slender-rod reading, chosen by the table).
    data = doc["sections"]["spring_analysis"]
    (eq,) = data["equilibria"]["found"]
    np.testing.assert_allclose(eq["q"], [math.pi / 2, 0.0], atol=1e-12)
    assert eq["kind"] == "stable"
    p = TwoLinkParameters.paper("slender-rod")
    q = np.array([math.pi / 2, 0.0])
    g2 = p.m2 * p.lc2 * p.g
    g1 = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g
    hessian = np.array([[g1 + g2, g2], [g2, g2]]) * -1.0 + np.diag([40.0, 15.0])  # d/dq of cos terms at q1 = pi/2
    np.testing.assert_allclose(eq["hessian"], hessian, rtol=1e-12)
    omega2 = np.sort(np.linalg.eigvals(np.linalg.solve(closed_form.mass_matrix(p, q), hessian)).real)
    found = sorted(m["frequency_hz"] for m in data["modes"]["modes"])
    np.testing.assert_allclose(found, np.sqrt(omega2) / (2 * math.pi), rtol=1e-10)


#: The paper's published numbers (docs/model.md §4), typed here from the paper.
PAPER_PUBLISHED = {"q1(10 s)": -9.8314, "q2(10 s)": 6.6568, "min q1'": -10.9336, "max q1'": 10.7907,
                   "min q2'": -30.5479, "max q2'": 28.8705, "max T": 36.7360, "min V": -19.1888}


def _published(p, q, v):
    e = closed_form.energy(p, q, v)
    return {"q1(10 s)": q[-1, 0], "q2(10 s)": q[-1, 1], "min q1'": v[:, 0].min(), "max q1'": v[:, 0].max(),
            "min q2'": v[:, 1].min(), "max q2'": v[:, 1].max(), "max T": e.kinetic.max(), "min V": e.gravity.min()}


def test_the_setting_found_gives_the_papers_printed_digits_through_the_library(doc, result):
    forensics = doc["sections"]["forensics"]
    found = forensics["found"]
    assert found is not None, forensics["closest"]
    p = TwoLinkParameters.paper(found["reading"])
    run = simulate(load_arm(p), Q0, (0, 0), 10.0, method="matlab-ode45", rtol=found["rtol"], atol=found["atol"])
    assert len(run.t) == 921  # the paper's sample count: 1 + 4 x 230 steps
    ours = _published(p, run.q, run.v)
    for name, printed in PAPER_PUBLISHED.items():
        assert round(float(ours[name]), 4) == pytest.approx(printed, abs=1e-12), name
    text = (result.out_dir / "report.md").read_text()
    setting = f"ode45 with RelTol = {found['rtol']:.0e}, AbsTol = {found['atol']:.0e}"
    assert f"**Result: the paper's numbers are {setting}" in text
    assert "cannot be reproduced" not in text


def test_every_row_of_the_search_is_scored_against_the_printed_numbers(doc):
    forensics = doc["sections"]["forensics"]
    rows = forensics["rows"]
    assert (rows[0]["rtol"], rows[0]["atol"]) == (1e-3, 1e-6)  # MATLAB's defaults first
    assert {(r["rtol"], r["atol"]) for r in rows} == {(10.0**-i, 10.0**-j) for i in range(3, 9) for j in range(3, 11)}
    assert {r["reading"] for r in rows} == set(INERTIA_READINGS)
    for r in rows:
        within = all(abs(r["values"][k] - v) <= 0.5e-4 * (1 + 1e-9) for k, v in PAPER_PUBLISHED.items())
        assert r["reproduces"] == (within and r["samples"] == 921)
        assert r["samples"] == 1 + 4 * r["nsteps"]
        assert r["nfevals"] == 1 + 6 * (r["nsteps"] + r["nfailed"])
    first = next((r for r in rows if r["reproduces"]), None)
    assert forensics["found"] == first


def test_the_energy_inconsistency_is_the_runs_drift(doc):
    found = doc["sections"]["forensics"]["found"]
    p = TwoLinkParameters.paper(found["reading"])
    run = simulate(load_arm(p), Q0, (0, 0), 10.0, method="matlab-ode45", rtol=found["rtol"], atol=found["atol"])
    e = closed_form.energy(p, run.q, run.v)
    run_gap = e.kinetic.max() - (e.total[0] - e.gravity.min())
    paper_gap = 36.7360 - (17.4636 + 19.1888)
    inc = doc["sections"]["forensics"]["comparison"]["inconsistency"]
    assert inc["run_J"] == pytest.approx(run_gap, abs=1e-9)
    assert inc["paper_J"] == pytest.approx(paper_gap, abs=1e-12)
    assert inc["explained"] == (abs(run_gap - paper_gap) <= 1.5e-4)
    # With the accurate solver the same gap is the energy error: nothing left to explain.
    accurate = simulate(load_arm(p), Q0, (0, 0), 10.0, t_eval=run.t)
    ea = closed_form.energy(p, accurate.q, accurate.v)
    assert abs(ea.kinetic.max() - (ea.total[0] - ea.gravity.min())) < 1e-6


def test_the_reports_commands_run_as_printed(result, tmp_path, monkeypatch):
    """Every command report.md quotes runs as printed (or, marked long, parses and says why)."""
    commands = with_marks(quoted((result.out_dir / "report.md").read_text(), "report.md"))
    assert len(commands) >= 7
    assert any(c.long and c.text.startswith("twolink optimal ") for c in commands) == bool(
        importlib.util.find_spec("crocoddyl"))
    assert run_as_printed(tmp_path, commands, monkeypatch) >= 5


def test_no_sentence_of_the_report_is_said_twice(result):
    """The headline and the sections each say their own thing: no sentence of 60
    characters or more appears twice in report.md's prose (tables aside)."""
    prose = [line for line in (result.out_dir / "report.md").read_text().splitlines() if not line.startswith("|")]
    sentences = [s.strip("* ") for line in prose for s in re.split(r"(?<=[.!?])\s+", line)]
    long_ones = [s for s in sentences if len(s) >= 60]
    assert len(long_ones) > 50
    assert sorted({s for s in long_ones if long_ones.count(s) > 1}) == []


def test_every_repository_file_the_report_names_exists(result):
    text = (result.out_dir / "report.md").read_text()
    assert ("path", "docs/model.md") in set(cited_paths(text))
    assert missing_files(text, None) == []  # its links, to the figures beside it, are checked above
