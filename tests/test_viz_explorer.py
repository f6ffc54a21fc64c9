"""The spring explorer (twolink explore --html) in headless Chromium: the page's own
equations, integrator, equilibria and frequencies against the library's independent
machinery -- Pinocchio's ABA and energies, simulate (DOP853 at rtol 1e-12),
twolink_pin.analysis.find_equilibria / modal_analysis -- and its controls, URL
fragment and offline-ness."""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest
from PIL import Image

from twolink_pin import Spring, TwoLinkParameters, load_arm
from twolink_pin.analysis.equilibria import find_equilibria
from twolink_pin.analysis.modes import modal_analysis
from twolink_pin.cli import main
from twolink_pin.errors import VizError
from twolink_pin.model.arm import Arm
from twolink_pin.reproduce.shipped import shipped_urdf_path
from twolink_pin.simulation.motion import simulate
from twolink_pin.viz.browser import Browser, find_chromium
from twolink_pin.viz.explorer import explorer_constants, export_explorer, joint_nodes
from twolink_pin.viz.scene import ArmScene

needs_chromium = pytest.mark.skipif(find_chromium() is None, reason="needs Debian's chromium (CI installs it)")

Q0 = [math.pi / 3, math.pi / 4]
DAMPED = {"k": [20.0, 8.0], "q0": [0.5, -0.3], "d": [0.4, 0.2], "q": Q0, "v": [0.5, -1.0]}


def _paper(setting: dict = DAMPED) -> Arm:
    return load_arm(TwoLinkParameters.paper(), springs=[Spring(k, r) for k, r in zip(setting["k"], setting["q0"])],
                    damping=setting["d"])


def _link(name: str, mass: float, com: str) -> str:
    return (f'<link name="{name}"><inertial><origin xyz="{com}" rpy="0 0 0"/><mass value="{mass}"/>'
            '<inertia ixx="0.02" ixy="0.001" ixz="0.002" iyy="0.03" iyz="-0.001" izz="0.04"/></inertial></link>')


def offset_chain() -> str:
    """Two links about y (the paper's plane), centres of mass off the joint line,
    joint-zero rotations about the axis, joint 2's axis antiparallel to joint 1's."""
    return ('<robot name="offset"><link name="base"/>' + _link("link1", 1.3, "0.3 0.05 0.1")
            + _link("link2", 0.7, "0.25 -0.02 -0.12")
            + '<joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/>'
              '<origin xyz="0 0 0" rpy="0 0.4 0"/><axis xyz="0 1 0"/>'
              '<limit lower="-7" upper="7" effort="1" velocity="1"/></joint>'
              '<joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/>'
              '<origin xyz="0.8 0 0.05" rpy="0 -0.7 0"/><axis xyz="0 -1 0"/>'
              '<limit lower="-7" upper="7" effort="1" velocity="1"/></joint></robot>')


def _urdf_arm(setting: dict = DAMPED) -> Arm:
    return load_arm(offset_chain(), springs=[Spring(k, r) for k, r in zip(setting["k"], setting["q0"])],
                    damping=setting["d"])


# ---------------------------------------------------------------------- without a browser
def test_the_constants_of_the_paper_arm_are_its_parameters_and_springs():
    arm = _paper()
    c = explorer_constants(arm)
    p = TwoLinkParameters.paper()
    assert (c["s"], c["delta"], c["phi1"], c["phi2"], c["V0"]) == (1.0, 0.0, 0.0, 0.0, 0.0)
    assert c["a"] == pytest.approx(p.m2 * p.l1 * p.lc2) and c["g2"] == pytest.approx(p.m2 * p.lc2 * p.g)
    assert [c["k1"], c["k2"], c["r1"], c["r2"], c["d1"], c["d2"]] == [20.0, 8.0, 0.5, -0.3, 0.4, 0.2]


def test_an_arm_off_the_compiled_path_is_refused_naming_it():
    three = offset_chain().replace("</robot>", _link("link3", 0.5, "0.1 0 0") + (
        '<joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/>'
        '<origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/>'
        '</joint></robot>'))
    arm = load_arm(three)
    with pytest.raises(VizError, match=r"spring explorer needs a planar two-link arm.*is not \(pinocchio: 3 moving"):
        explorer_constants(arm)


def test_the_joint_formula_the_page_uses_is_pinocchios_placement(rng):
    """placement R(axis, q) of each joint node equals Pinocchio's liMi (ArmScene.local_transforms)."""
    for arm in (_paper(), _urdf_arm()):
        scene = ArmScene(arm)
        q = rng.uniform(-3, 3, 2)
        for node, local in zip(joint_nodes(scene), scene.local_transforms(q)[0]):
            a, angle = np.array(node["axis"]), q[node["index"]]
            k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            r = np.eye(4)
            r[:3, :3] = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
            np.testing.assert_allclose(np.array(node["placement"]) @ r, local, atol=1e-12)


def test_the_command_writes_the_page_and_refuses_bad_input(tmp_path, capsys):
    out = tmp_path / "explore.html"
    assert main(["explore", "paper", "--spring", "joint1=20:0.5", "--html", str(out)]) == 0
    assert out.stat().st_size > 100_000 and f"{out.stat().st_size} bytes" in capsys.readouterr().out
    urdf = tmp_path / "urdf.html"  # the shipped URDF arm, its springs read from the file
    assert main(["explore", str(shipped_urdf_path("twolink_springs.urdf")), "--html", str(urdf)]) == 0
    assert "twolink_springs.urdf" in capsys.readouterr().out and urdf.stat().st_size > 100_000
    assert main(["explore", "paper", "--t-final", "-1", "--html", str(tmp_path / "x.html")]) == 1
    assert "duration must be in (0, 600] s, got -1" in capsys.readouterr().err
    assert main(["explore", "paper", "--t-final", "1e9", "--html", str(tmp_path / "x.html")]) == 1
    assert "duration must be in (0, 600] s" in capsys.readouterr().err
    assert main(["explore", "paper", "--q0", "1,2,3", "--html", str(tmp_path / "x.html")]) == 1
    assert not (tmp_path / "x.html").exists()


@needs_chromium
def test_measure_times_the_page_it_writes(tmp_path, capsys):
    """--measure opens the page while the command runs (its --html file is renamed into
    place only at the end, all or none): it must time the page, and the file must land."""
    out = tmp_path / "explore.html"
    assert main(["explore", "paper", "--html", str(out), "--measure"]) == 0
    printed = capsys.readouterr().out
    assert "in headless Chromium: recomputing 10 s took" in printed and " steps)" in printed
    assert out.stat().st_size > 100_000


# ---------------------------------------------------------------------- in the browser
@pytest.fixture(scope="module")
def browser():
    if find_chromium() is None:
        pytest.skip("needs Debian's chromium")
    with Browser() as b:
        yield b


def _open(browser: Browser, path, fragment: str = "") -> None:
    browser.open("about:blank")  # a new document each time (a fragment alone would not load one)
    browser.open(path.as_uri() + fragment)
    browser.wait_for("window.twolinkExplorer && document.body.dataset.ready === '1'")
    browser.evaluate("window.twolinkExplorer.pause()")


@pytest.fixture(scope="module")
def paper_page(tmp_path_factory):
    path = tmp_path_factory.mktemp("explorer") / "paper.html"
    export_explorer(load_arm(TwoLinkParameters.paper()), path, q=Q0)
    return path


def _page_motion(browser: Browser, setting: dict, t_final: float, samples: int) -> dict:
    settings = json.dumps({**setting, "t_final": t_final, "samples": samples})
    return browser.evaluate(f"window.twolinkExplorer.simulate({settings})")


def _library_motion(arm: Arm, setting: dict, t_final: float, samples: int):
    return simulate(arm, setting["q"], setting["v"], t_final, samples=samples, rtol=1e-12, atol=1e-13)


@needs_chromium
def test_the_pages_motion_is_simulate_to_1e_6_rad(browser, paper_page):
    _open(browser, paper_page)
    page = _page_motion(browser, DAMPED, 5.0, 501)
    run = _library_motion(_paper(), DAMPED, 5.0, 501)
    np.testing.assert_allclose(page["t"], run.t, atol=1e-12)
    error = np.max(np.abs(np.array(page["q"]) - run.q))
    assert error < 1e-6, error
    assert np.max(np.abs(np.array(page["v"]) - run.v)) < 1e-5
    # the other damped motion moves: the agreement is not of two resting arms
    assert np.ptp(run.q[:, 0]) > 0.5


@needs_chromium
def test_equations_and_energies_are_pinocchios(browser, paper_page, rng):
    """The page's derivative and energies at random states equal Pinocchio's ABA (with
    the passive torques) and energies of the same arm."""
    _open(browser, paper_page)
    arm = _paper()
    c = explorer_constants(arm)
    x = rng.uniform(-3, 3, (10, 4))
    got = browser.evaluate(
        f"(() => {{ const P = window.TwolinkPlanar, c = {json.dumps(c)}; return {json.dumps(x.tolist())}.map(x => {{"
        " const out = new Float64Array(5); P.derivative(c, [x[0], x[1], x[2], x[3], 0], out);"
        " const e = P.energies(c, x[0], x[1], x[2], x[3]);"
        " return [Array.from(out), [e.kinetic, e.gravity, e.spring]]; }); })()")
    for xi, (dx, e) in zip(x, got):
        np.testing.assert_allclose(dx[2:4], arm.forward_dynamics(xi[:2], xi[2:]), rtol=1e-12, atol=1e-12)
        ref = arm.energy(xi[:2], xi[2:])
        np.testing.assert_allclose(e, [ref.kinetic, ref.gravity, ref.spring], rtol=1e-12, atol=1e-12)


@needs_chromium
@pytest.mark.parametrize("setting", [DAMPED, {**DAMPED, "k": [0.0, 3.0], "q0": [0.0, 1.0]}])
def test_equilibria_and_frequencies_are_the_librarys(browser, paper_page, setting):
    _open(browser, paper_page)
    browser.evaluate(f"window.twolinkExplorer.set({json.dumps(setting)})")
    page = browser.evaluate("window.twolinkExplorer.equilibria()")
    arm = _paper(setting)
    ref = find_equilibria(arm)
    assert [e["kind"] for e in page] == [e.kind for e in ref]
    for e, r in zip(page, ref):
        np.testing.assert_allclose(e["q"], r.q, atol=1e-9)
        assert e["potential_energy"] == pytest.approx(r.potential_energy, abs=1e-9)
        if r.stable:
            np.testing.assert_allclose(e["modes"]["frequency_hz"], modal_analysis(arm, r.q).frequencies_hz, rtol=1e-9)
    assert any(r.stable for r in ref)
    if setting["k"][0] == 0.0:  # without a shoulder spring: the unstable poses too
        assert any(r.kind == "unstable" for r in ref)


@needs_chromium
def test_a_slider_recomputes_and_the_fragment_shares_the_setting(browser, paper_page, tmp_path):
    _open(browser, paper_page)
    before = browser.evaluate("window.twolinkExplorer.energies().total[0]")
    moved = browser.evaluate("(() => { const s = document.getElementById('slider-0'); s.value = 35;"
                             " s.dispatchEvent(new Event('input')); return parseFloat(s.value); })()")
    state = browser.evaluate("window.twolinkExplorer.state()")
    assert state["k"][0] == moved == pytest.approx(35.0)  # on the slider's round step
    assert f"k={moved:g}," in browser.evaluate("location.hash")
    assert browser.evaluate("window.twolinkExplorer.energies().total[0]") != before  # the spring energy moved
    assert float(browser.evaluate("document.getElementById('num-0').value")) == moved
    with pytest.raises(VizError, match="t_final must be in"):  # bounded work: refused, the state kept
        browser.evaluate("window.twolinkExplorer.simulate({t_final: 1e9})")
    with pytest.raises(VizError, match="samples must be an integer"):
        browser.evaluate("window.twolinkExplorer.simulate({samples: 1e12})")
    fragment = browser.evaluate("location.hash")
    _open(browser, paper_page, fragment)  # the shared link opens at the same setting
    assert browser.evaluate("window.twolinkExplorer.state()") == state
    browser.evaluate("document.getElementById('reset-button').click()")
    assert browser.evaluate("window.twolinkExplorer.state()")["k"] == [0.0, 0.0]  # the paper arm has none


@needs_chromium
def test_the_tolerance_check_tells_a_chaotic_setting(browser, paper_page):
    """Undamped and swinging high the paper arm's motion depends on the tolerance; damped and low it does not."""
    verdicts = []
    for setting in ({"k": [0, 0], "d": [0, 0], "q": [math.pi / 2, math.pi / 2], "v": [0, 0], "t_final": 20},
                    {**DAMPED, "t_final": 5}):
        _open(browser, paper_page)
        browser.evaluate(f"window.twolinkExplorer.set({json.dumps(setting)})")
        verdicts.append(browser.wait_for("(() => { const e = document.getElementById('tolerance');"
                                         " return !e.textContent.includes('running')"
                                         " && e.classList.contains('sensitive') + ':' + e.textContent; })()"))
    assert verdicts[0].startswith("true:") and "depend on that tolerance" in verdicts[0]
    assert verdicts[1].startswith("false:") and "does not depend" in verdicts[1]


@needs_chromium
def test_the_page_draws_the_arm_at_the_start_fetches_nothing_and_times_itself(browser, paper_page, tmp_path):
    browser.requests.clear()
    _open(browser, paper_page)
    arm = load_arm(TwoLinkParameters.paper())
    browser.evaluate("window.twolinkExplorer.seek(0); window.twolinkExplorer.drawn()")
    scene = ArmScene(arm)
    for path, local in zip(scene.joint_paths, scene.local_transforms(np.array(Q0))[0]):
        node = json.dumps([p for p in path.split("/") if p])
        m = browser.evaluate(f"Array.from(window.twolinkExplorer.viewer.scene_tree.find({node})"
                             ".object.matrix.elements)")
        np.testing.assert_allclose(np.array(m).reshape(4, 4).T, local, atol=1e-6)
    timing = browser.evaluate("window.twolinkExplorer.set({t_final: 10})")
    assert timing["status"] == "finished" and timing["samples"] == 1001 and timing["total_ms"] > 0
    png = browser.screenshot()
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    assert img.shape[0] > 100
    own = paper_page.as_uri()
    fetched = [r.url for r in browser.requests if not r.url.startswith((own, "data:", "blob:"))]
    assert fetched == []
    assert not [c for c in browser.console if c.startswith("exception")]


@needs_chromium
def test_a_urdf_arm_with_offsets_matches_simulate_and_pinocchio(browser, tmp_path, rng):
    arm = _urdf_arm()
    c = explorer_constants(arm)
    assert c["s"] == -1.0 and c["delta"] != 0.0 and c["phi1"] != 0.0  # the offsets are there
    path = tmp_path / "offset.html"
    export_explorer(arm, path, q=DAMPED["q"], v=DAMPED["v"])
    _open(browser, path)
    page = _page_motion(browser, DAMPED, 5.0, 501)
    run = _library_motion(arm, DAMPED, 5.0, 501)
    assert np.max(np.abs(np.array(page["q"]) - run.q)) < 1e-6
    browser.evaluate(f"window.twolinkExplorer.set({json.dumps(DAMPED)})")
    page_eq = browser.evaluate("window.twolinkExplorer.equilibria()")
    ref = find_equilibria(arm)
    assert [e["kind"] for e in page_eq] == [e.kind for e in ref]
    for e, r in zip(page_eq, ref):
        np.testing.assert_allclose(e["q"], r.q, atol=1e-9)
        if r.stable:
            np.testing.assert_allclose(e["modes"]["frequency_hz"], modal_analysis(arm, r.q).frequencies_hz, rtol=1e-9)
    energies = browser.evaluate("window.twolinkExplorer.energies()")
    ref_e = run.energy
    np.testing.assert_allclose(energies["total"][:501], np.asarray(ref_e.total)[:501], atol=1e-6)
