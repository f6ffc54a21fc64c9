"""The benchmark suite: the MJCF twin agrees with Pinocchio and gives MuJoCo nothing to log
(no MUJOCO_LOG.TXT in the working directory), a disagreement is reported
instead of a speed, MuJoCo's absence is a clear error, and `twolink bench --quick`
writes every section (structure and agreement only: no timed assertion)."""

from __future__ import annotations

import contextlib
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from twolink_pin import Spring
from twolink_pin.errors import DependencyError, TwoLinkError

mujoco = pytest.importorskip("mujoco", reason="the benchmarks need MuJoCo (the 'bench' extra)")

from twolink_pin.benchmarks import mjcf, throughput  # noqa: E402
from twolink_pin.benchmarks.agreement import AGREEMENT_TOLERANCE, dynamics_agreement  # noqa: E402
from twolink_pin.benchmarks.arms import ARMS_FULL, bench_arm, chain_urdf  # noqa: E402
from twolink_pin.benchmarks.suite import SECTIONS  # noqa: E402


def test_mjcf_uses_radians_and_carries_springs_rest_angles_and_damping():
    arm = bench_arm("two-link")
    text = mjcf.arm_mjcf(arm)
    assert '<compiler angle="radian"' in text and 'contact="disable"' in text
    assert f'springref="{float(arm.rest_angles[0])!r}"' in text  # pi/2 [rad], not degrees
    assert f'stiffness="{float(arm.stiffness[0])!r}"' in text and f'damping="{float(arm.damping[1])!r}"' in text
    model = mjcf.mujoco_model(arm)
    np.testing.assert_allclose(model.qpos_spring, arm.rest_angles, rtol=0, atol=0)
    np.testing.assert_allclose(model.jnt_stiffness, arm.stiffness)
    np.testing.assert_allclose(model.dof_damping, arm.damping)


@pytest.mark.parametrize("name", ["two-link", "ur5", "chain-7"])
def test_mujoco_twin_computes_the_same_dynamics_as_pinocchio(name):
    arm = bench_arm(name)
    agreement = dynamics_agreement(arm, mjcf.mujoco_model(arm))
    assert agreement["agree"], agreement
    assert agreement["forward_dynamics"] < 1e-11 and agreement["mass_matrix"] < 1e-11


def test_a_different_arm_in_mujoco_is_reported_as_disagreeing():
    arm = bench_arm("two-link")
    other = arm.replace(springs=[Spring(arm.stiffness[0] + 1.0, arm.rest_angles[0]), arm.springs[1]])
    agreement = dynamics_agreement(arm, mjcf.mujoco_model(other))
    assert not agreement["agree"]
    assert agreement["forward_dynamics"] > AGREEMENT_TOLERANCE
    mj = throughput.MujocoRollout(other)
    try:
        row = throughput._measure(arm, mj, b=4, steps=50, threads=1, repeats=1)
    finally:
        mj.close()
    rates = row["motion_steps_per_second"]
    assert rates["closed-form"] is None and rates["pinocchio"] is None  # no speed for a disagreeing engine
    assert row["final_state_disagreement"]["closed-form"] > AGREEMENT_TOLERANCE


def test_planar_inertia_is_completed_only_where_mujoco_needs_it():
    valid = np.diag([0.3, 0.4, 0.5])
    np.testing.assert_array_equal(mjcf.realisable_inertia(valid), valid)
    fixed = mjcf.realisable_inertia(np.diag([0.0, 0.0, 1.0]))
    eig = np.linalg.eigvalsh(fixed)
    assert eig.min() > 0 and eig[0] + eig[1] >= eig[2]
    assert fixed[2, 2] == pytest.approx(1.0, abs=1e-15)  # the moment about the joint axis is kept


def test_chain_urdf_has_the_requested_joints():
    from twolink_pin import load_arm

    arm = load_arm(chain_urdf(5))
    assert arm.nv == 5 and arm.joint_names == tuple(f"j{i}" for i in range(5))


def test_missing_mujoco_names_the_bench_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # makes `import mujoco` fail
    with pytest.raises(DependencyError, match=r"pip install 'twolink-pin\[bench\]'"):
        mjcf.import_mujoco()


def test_bad_output_path_is_one_line_error_before_any_benchmark(tmp_path):
    missing = tmp_path / "no" / "such" / "out.json"
    done = subprocess.run([sys.executable, "-m", "twolink_pin.cli", "bench", "--quick", "--out", str(missing)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 1
    assert done.stderr.strip().count("\n") == 0 and "does not exist" in done.stderr
    assert "Traceback" not in done.stderr
    with pytest.raises(TwoLinkError, match=r"expected a \.json file name"):
        from twolink_pin.benchmarks.suite import check_output_path

        check_output_path(tmp_path / "out.txt")


def test_the_mujoco_twin_gives_mujoco_nothing_to_log(tmp_path, monkeypatch, capfd):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    for name in ARMS_FULL:
        arm = bench_arm(name)
        model = mjcf.mujoco_model(arm)
        assert not model.jnt_limited.any()  # unbounded, like the arm (Pinocchio enforces no limits)
        data = mujoco.MjData(model)
        data.qpos[:], data.qvel[:] = 0.3, 1.0
        for _ in range(200):
            mujoco.mj_step(model, data)
        assert np.isfinite(data.qpos).all() and not any(w.number for w in data.warning), name
    assert list(tmp_path.iterdir()) == []
    assert "WARNING" not in capfd.readouterr().out
    # The same check sees what the MJCF avoids: MuJoCo reading the continuous joints as the
    # URDF given to Pinocchio writes them (revolute, lower = upper = 0) logs a warning.
    with contextlib.suppress(ValueError):  # it then also refuses the planar arm's zero inertias
        mujoco.MjModel.from_xml_string(bench_arm("two-link").pinocchio_urdf)
    assert "joint 'joint1' has equal lower and upper limits" in (tmp_path / "MUJOCO_LOG.TXT").read_text()
    capfd.readouterr()


@pytest.fixture(scope="module")
def bench_cwd(tmp_path_factory):
    """The working directory `twolink bench` runs in: it must stay empty."""
    return tmp_path_factory.mktemp("cwd")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory, bench_cwd):
    out = tmp_path_factory.mktemp("bench") / "results.json"
    done = subprocess.run([sys.executable, "-m", "twolink_pin.cli", "bench", "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=600, cwd=bench_cwd)
    assert done.returncode == 0, done.stderr
    return out, json.loads(out.read_text()), done.stdout


def test_quick_bench_writes_every_section_and_file(quick_run):
    out, results, stdout = quick_run
    assert results["schema"] == "twolink-bench/1" and results["quick"] is True
    assert set(results["sections"]) == set(SECTIONS)
    assert results["machine"]["nproc"] >= 1 and results["machine"]["cpu"]
    assert stdout == out.with_suffix(".md").read_text() + "\n"  # the CLI prints the markdown it wrote
    for path in results["files"]["plots"]:
        assert open(path, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask  # the mode of any file the user writes, not 0600
    assert len(results["files"]["plots"]) == 3
    assert "## 3. Batched throughput" in stdout and "| B |" in stdout


def test_quick_bench_leaves_nothing_in_the_working_directory(quick_run, bench_cwd):
    assert list(bench_cwd.iterdir()) == []  # no MUJOCO_LOG.TXT, nor anything else


def test_quick_bench_engines_agree_before_any_speed(quick_run):
    _, results, _ = quick_run
    sec = results["sections"]
    for record in sec["per_call"]:
        assert record["agreement"]["agree"], record["arm"]
        for quantity in ("forward_dynamics", "inverse_dynamics", "mass_matrix"):
            assert all(t > 0 for t in record["timings_us"][quantity].values())
    assert {r["nv"] for r in sec["per_call"]} >= {2, 6, 12}
    assert sec["work_precision"]["agreement"]["agree"]
    assert sec["work_precision"]["reference"]["uncertainty"] < 1e-9
    engines = {(r["engine"], r["method"]) for r in sec["work_precision"]["runs"]}
    assert ("mujoco mj_step loop", "RK4") in engines and ("mujoco mj_step loop", "Euler") in engines
    assert any(e == "twolink simulate" for e, _ in engines)
    assert [r["B"] for r in sec["throughput"]["rows"]] == [1, 100, 2000]
    for row in sec["throughput"]["rows"] + sec["threads"]["rows"]:
        assert all(d < AGREEMENT_TOLERANCE for d in row["final_state_disagreement"].values())
        assert all(x is not None and x > 0 for x in row["motion_steps_per_second"].values())
    assert {r["threads"] for r in sec["threads"]["rows"]} == {1, results["machine"]["nproc"]}


def test_quick_bench_reports_targets_as_ratios_and_memory(quick_run):
    _, results, _ = quick_run
    targets = results["targets"]
    assert len(targets) == 9  # compiled batch, two any-URDF arms, one motion, Arm call, flip map, memory, URDF x2
    for t in targets:
        assert t["ratio"] is not None and math.isfinite(t["ratio"]) and t["ratio"] > 0, t["name"]
        assert t["met"] == (t["ratio"] <= t["goal"] if t["at_most"] else t["ratio"] >= t["goal"])
        if not t["met"]:
            assert t["why"].startswith("missed:"), t
    memory = results["sections"]["memory"]
    assert memory["B"] == 1_000_000 and memory["finite"] and memory["peak_rss_mib"] > memory["baseline_rss_mib"]
    fm = results["sections"]["flip_map"]
    assert fm["maps_agree"], fm
    for arm in results["sections"]["batch_work_precision"]["arms"]:
        errors = {r["setting"]: r["error"] for r in arm["runs"] if r["engine"] == "mujoco rollout"}
        assert errors["dt=0.0005"] < errors["dt=0.002"]  # RK4 converges as its step shrinks


def _sections(**over):  # noqa: ANN003, ANN202
    """Synthetic section results: every target met, unless ``over`` changes a number."""
    sections = {
        "throughput": {"rows": [{"B": 2000, "motion_steps_per_second": {"compiled": 90.0, "mujoco rollout": 1.0}}]},
        "batch_work_precision": {"arms": [{"arm": "ur5", "B": 2000, "t_final": 2.0, "speedup": 4.0, "at_target": {
            "twolink simulate_batch": {"setting": "rtol=1e-10", "mean_nfev": 900.0},
            "mujoco rollout": {"setting": "dt=0.002", "mean_nfev": 4000.0}}}]},
        "work_precision": {"at_target": {"speedup": 25.0}, "profile": []},
        "per_call": [{"arm": "two-link", "timings_us": {"forward_dynamics": {
            "twolink Arm.forward_dynamics": 2.0, "pinocchio aba": 1.2}}}],
        "flip_map": {"grid": [512, 512], "speedup": 6.0},
        "memory": {"peak_rss_mib": 350.0, "baseline_rss_mib": 290.0, "inputs_and_outputs_mib": 60.0},
        "urdf_fast_path": _urdf_fast_path(1.1, 1.2),
    }
    sections.update(over)
    return sections


def _urdf_fast_path(batch: float, motion: float) -> dict:
    return {"ratio": {"batch": batch, "motion": motion},
            "paths": {"urdf": "compiled: planar two-link chain", "parameters": "compiled: planar two-link chain"}}


def test_each_verdict_follows_its_numbers(monkeypatch):
    from twolink_pin.benchmarks import suite

    monkeypatch.setattr(suite.throughput, "profile_batch", lambda backend: [])
    assert all(t["met"] for t in suite.targets(_sections()))
    changed = {
        0: {"throughput": {"rows": [{"B": 2000,
                                     "motion_steps_per_second": {"compiled": 70.0, "mujoco rollout": 1.0}}]}},
        2: {"work_precision": {"at_target": {"speedup": 12.0}, "profile": []}},
        3: {"per_call": [{"arm": "two-link", "timings_us": {"forward_dynamics": {
            "twolink Arm.forward_dynamics": 3.0, "pinocchio aba": 1.2}}}]},
        4: {"flip_map": {"grid": [512, 512], "speedup": 3.0}},
        5: {"memory": {"peak_rss_mib": 450.0, "baseline_rss_mib": 290.0, "inputs_and_outputs_mib": 60.0}},
        6: {"urdf_fast_path": _urdf_fast_path(10.0, 1.2)},
        7: {"urdf_fast_path": _urdf_fast_path(1.1, 77.0)},
    }
    for index, over in changed.items():
        verdicts = suite.targets(_sections(**over))
        assert [t["met"] for t in verdicts] == [i != index for i in range(len(verdicts))], index
        assert verdicts[index]["why"].startswith("missed:")
    slow = _sections()
    slow["batch_work_precision"]["arms"][0]["speedup"] = 2.0
    verdicts = suite.targets(slow)
    assert verdicts[1]["met"] is False and "900 evaluations a motion" in verdicts[1]["why"]


def test_a_lower_bound_verdict_follows_its_numbers(monkeypatch):
    from twolink_pin.benchmarks import suite

    monkeypatch.setattr(suite.throughput, "profile_batch", lambda backend: [])
    sections = _sections()
    arm = sections["batch_work_precision"]["arms"][0]
    arm["speedup"] = None
    arm["at_target"] = {"twolink simulate_batch": {"setting": "rtol=3e-11", "mean_nfev": 2113.0, "seconds": 6.4},
                        "mujoco rollout": None}
    for mujoco_seconds, met in ((64.0, True), (12.8, False)):
        finest = {"setting": "dt=0.00025", "error": 1.4e-8, "seconds": mujoco_seconds}
        arm["speedup_lower_bound"] = {"ratio": mujoco_seconds / 6.4, "mujoco": finest}
        entry = suite.targets(sections)[1]
        assert "lower bound" in entry["name"] and entry["ratio"] == pytest.approx(mujoco_seconds / 6.4)
        assert entry["met"] is met
        assert ("missed:" in entry["why"]) is (not met)


def test_the_arithmetic_bound_follows_the_rate_and_the_peak():
    from twolink_pin.benchmarks import suite

    th = {"rows": [{"B": 2000, "motion_steps_per_second": {"compiled": 5e7}}], "peak_gflops": 10.0,
          "flops_per_motion_step": 100}
    assert suite.arithmetic_bound(th) == {"ns_per_motion_step": 20.0, "bound_ns": 10.0, "fraction_of_bound": 0.5}
    th["peak_gflops"] = 20.0
    assert suite.arithmetic_bound(th)["fraction_of_bound"] == 0.25
    assert suite.arithmetic_bound({"rows": th["rows"]}) == {}  # no peak measured: no bound claimed
