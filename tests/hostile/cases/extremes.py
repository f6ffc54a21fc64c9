"""Numbers at the edge and work past any bound (issue 24): controller gains and spans
whose steps could not reach one sample, optimal problems past their knot-iteration
bound, states with no bits left for the motion, steps of 5e-324 s, sweeps of a million
listed points or a scheduler that never answers, and the URDF joint kinds."""

from __future__ import annotations

import socket
import threading
from pathlib import Path

import numpy as np

from tests.hostile.corpus import Accepted, CliCall, Refused, case
from tests.urdf_edits import swap
from twolink_pin.errors import StateError, URDFError

_ARM = "paper"


# ---------------------------------------------------------------------- control (class 24)
_CONTROL: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("kp-1e300", ("--controller", "pd", "--kp", "1e300"), ("max_nfev", "fastest mode")),
    ("kp-1e300-per-joint", ("--controller", "pd", "--kp", "1e300,1e300"), ("max_nfev",)),
    ("kp-1e200-joint2", ("--controller", "pd", "--kp", "100,1e200"), ("kp", "1e12 apart")),
    ("kd-1e300", ("--controller", "pd", "--kd", "1e300"), ("max_nfev", "fastest mode")),
    ("kd-1e300-computed-torque", ("--controller", "computed-torque", "--kd", "1e300"), ("max_nfev",)),
    ("kp-1e300-computed-torque", ("--controller", "computed-torque", "--kp", "1e300"), ("max_nfev",)),
    ("t-final-1e300", ("--controller", "pd", "--t-final", "1e300"), ("t_final", "max_nfev")),
    ("t-final-1e30-lqr", ("--controller", "lqr", "--t-final", "1e30"), ("t_final", "max_nfev")),
    ("t-final-5e-324", ("--controller", "pd", "--t-final", "5e-324"), ("t_final",)),
    ("t-final-zero", ("--controller", "pd", "--t-final", "0"), ("t_final",)),
    ("q0-1e16", ("--controller", "pd", "--q0", "1e16,0.2"), ("q0", "represented")),
    ("v0-1e16", ("--controller", "pd", "--v0", "0,1e16"), ("v0", "represented")),
    ("kp-nan", ("--controller", "pd", "--kp", "nan"), ("kp",)),
    ("json-into-a-missing-folder", ("--controller", "pd", "--json", "missing/c.json"), ("missing",)),
    ("out-txt", ("--controller", "pd", "--out", "c.txt"), (".npz",)),
)

for _name, _argv, _names in _CONTROL:
    def _control(tmp: Path, argv: tuple[str, ...] = _argv, names: tuple[str, ...] = _names):  # noqa: ANN202
        out = () if "--out" in argv else ("--out", "c.npz")
        return CliCall(("control", _ARM, *argv, *out), names)

    case(f"control/{_name}", 25)(_control)


# ---------------------------------------------------------------------- optimal (class 25)
_OPTIMAL: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("springs-comma", ("--springs", ","), ("--springs",)),
    ("springs-commas", ("--springs", ",,,"), ("--springs",)),
    ("springs-blank", ("--springs", " , "), ("--springs",)),
    ("knots-10000-one-iteration", ("--knots", "10000", "--max-iterations", "1"), ("knots = 10000",
                                                                                    "--max-knot-iterations")),
    ("knots-100000", ("--knots", "100000"), ("knots = 100000", "--max-knot-iterations")),
    ("knots-100000-bound-raised", ("--knots", "100000", "--max-knot-iterations", "1000000000000"),
     ("knots = 100000",)),
    ("iterations-1e6", ("--max-iterations", "1000000"), ("knot-iterations",)),
    ("plot-txt", ("--plot", "p.txt"), ("--plot", "p.txt")),
    ("plot-no-suffix", ("--plot", "figure"), ("--plot",)),
    ("plot-into-a-missing-folder", ("--plot", "missing/p.png"), ("missing",)),
    ("json-into-a-missing-folder", ("--json", "missing/o.json"), ("missing",)),
    ("out-into-a-missing-folder", ("--out", "missing/o.npz"), ("missing",)),
)

for _name, _argv, _names in _OPTIMAL:
    def _optimal(tmp: Path, argv: tuple[str, ...] = _argv, names: tuple[str, ...] = _names):  # noqa: ANN202
        out = () if "--out" in argv else ("--out", "o.npz")
        return CliCall(("optimal", _ARM, "--task", "move:0,0:1,0:2", *argv, *out), names)

    case(f"optimal/{_name}", 26)(_optimal)


# ---------------------------------------------------------------------- URDF joint kinds (class 26)
_JOINT2 = '<joint name="joint2" type="continuous">'

for _kind in ("prismatic", "floating", "planar", "spherical", "Revolute", "CONTINUOUS", "revolute ", ""):
    def _kind_case(tmp: Path, kind: str = _kind):  # noqa: ANN202
        from twolink_pin import load_arm

        text = swap(_JOINT2, f'<joint name="joint2" type="{kind}">')
        return lambda: load_arm(text)

    case(f"joints/type-{_kind.strip() or 'empty'}{'-spaced' if _kind.endswith(' ') else ''}", 27,
         Refused(URDFError, ("joint2", "supported types")))(_kind_case)


def _one_joint(arm: object) -> None:
    assert arm.nv == 1 and arm.joint_names == ("joint1",), arm.joint_names  # type: ignore[attr-defined]


@case("joints/joint2-fixed-leaves-one-joint", 27, Accepted(_one_joint))
def _fixed(tmp: Path):  # noqa: ANN202
    from twolink_pin import load_arm

    return lambda: load_arm(swap(_JOINT2, '<joint name="joint2" type="fixed">'))


def _same_dynamics_as_the_unit_axis(arm: object) -> None:
    from tests.urdf_edits import paper
    from twolink_pin import load_arm

    q, v = np.array([0.3, 0.5]), np.array([0.2, -0.1])
    ref = load_arm(paper()).forward_dynamics(q, v, np.zeros(2))
    got = arm.forward_dynamics(q, v, np.zeros(2))  # type: ignore[attr-defined]
    assert np.allclose(got, ref, rtol=1e-12, atol=1e-12), (got, ref)


for _axis in ("0 0 2", "0 0 1e-3", "0.0 0.0 7"):
    def _axis_case(tmp: Path, axis: str = _axis):  # noqa: ANN202 -- an axis is a direction: its length is not read
        from twolink_pin import load_arm

        return lambda: load_arm(swap('<axis xyz="0.0 0.0 1.0" />', f'<axis xyz="{axis}" />'))

    case(f"joints/axis-{_axis.replace(' ', '_')}", 27, Accepted(_same_dynamics_as_the_unit_axis))(_axis_case)

for _axis, _names in (("0 0 0", ("zero axis",)), ("0 0 nan", ("not finite",)), ("1 0", ("3 numbers",))):
    def _bad_axis(tmp: Path, axis: str = _axis):  # noqa: ANN202
        from twolink_pin import load_arm

        return lambda: load_arm(swap('<axis xyz="0.0 0.0 1.0" />', f'<axis xyz="{axis}" />'))

    case(f"joints/axis-{_axis.replace(' ', '_')}", 27, Refused(URDFError, _names))(_bad_axis)


# ---------------------------------------------------------------------- numerical extremes (class 27)
def _simulate(**kwargs):  # noqa: ANN003, ANN202
    from twolink_pin import TwoLinkParameters, load_arm, simulate

    options = {"q0": [0.1, 0.2], "v0": [0.0, 0.0], "t_final": 1.0, **kwargs}
    return lambda: simulate(load_arm(TwoLinkParameters.paper()), **options)


for _q in (1e16, -1e16, 1e10, 1e6):
    case(f"extremes/simulate-q0-{_q:g}", 28, Refused(StateError, ("q0", "represented")))(
        lambda tmp, q=_q: _simulate(q0=[q, 0.2]))
for _v in (1e16, 1e7):
    case(f"extremes/simulate-v0-{_v:g}", 28, Refused(StateError, ("v0", "represented")))(
        lambda tmp, v=_v: _simulate(v0=[0.0, v]))
case("extremes/simulate-q0-1e6-at-matlab-tolerance-runs", 28, Accepted())(
    lambda tmp: _simulate(q0=[1e6, 0.2], method="matlab-ode45", samples=3))
for _t, _n in ((5e-324, 921), (1e-320, 921), (5e-324, 3)):
    case(f"extremes/simulate-t-final-{_t:g}-{_n}-samples", 28, Refused(StateError, ("t_final", "distinct")))(
        lambda tmp, t=_t, n=_n: _simulate(t_final=t, samples=n))
case("extremes/simulate-t-final-5e-324-two-samples", 28, Refused(StateError, ("t_final", "smallest normal")))(
    lambda tmp: _simulate(t_final=5e-324, samples=2))
case("extremes/simulate-t-final-1e-300-two-samples-runs", 28, Accepted())(
    lambda tmp: _simulate(t_final=1e-300, samples=2))
for _t in (1e300, 1e20):
    case(f"extremes/simulate-t-final-{_t:g}-two-samples", 28, Refused(StateError, ("t_final", "max_nfev")))(
        lambda tmp, t=_t: _simulate(t_final=t, samples=2))
for _t in (True, "10", np.bool_(True)):
    case(f"extremes/simulate-t-final-{_t!r}", 28, Refused(StateError, ("t_final", "number")))(
        lambda tmp, t=_t: _simulate(t_final=t))


def _batch(**kwargs):  # noqa: ANN003, ANN202
    from twolink_pin import TwoLinkParameters, load_arm, simulate_batch

    options = {"t_final": 1.0, "dt": 0.01, **kwargs}
    return lambda: simulate_batch(load_arm(TwoLinkParameters.paper()), np.zeros((8, 2)), np.zeros((8, 2)),
                                  **options)


for _dt in (5e-324, 1e-300, 1e-12):
    for _method in ("rk4", "euler"):
        case(f"extremes/batch-{_method}-dt-{_dt:g}", 28, Refused(StateError, ("dt", "max_steps")))(
            lambda tmp, dt=_dt, m=_method: _batch(dt=dt, method=m))
case("extremes/batch-dt-1e-12-bound-raised-still-a-whole-number-check", 28, Refused(StateError, ("samples",)))(
    lambda tmp: _batch(t_final=1e-9, dt=1e-12, samples=7, max_steps=1e20))
for _t in (True, "1"):
    case(f"extremes/batch-t-final-{_t!r}", 28, Refused(StateError, ("t_final", "number")))(
        lambda tmp, t=_t: _batch(t_final=t))


def _ledger_told(run: object) -> None:
    # a run whose ledger holds says success; the criterion is computed from the ledger itself
    drift = run.energy_drift()  # type: ignore[attr-defined]
    assert run.success == (drift <= 1e-2), (run.success, drift, run.message)  # type: ignore[attr-defined]


case("extremes/simulate-q0-4e5-ledger-verdict-matches", 28, Accepted(_ledger_told))(
    lambda tmp: _simulate(q0=[4e5, 0.2], samples=11))
case("extremes/simulate-paper-ledger-verdict-matches", 28, Accepted(_ledger_told))(
    lambda tmp: _simulate(q0=[1.0, 0.5], t_final=5.0, samples=11))


# ---------------------------------------------------------------------- sweeps (class 28)
def _points(tmp: Path, rows: int) -> str:
    rng = np.random.default_rng(0)
    values = rng.uniform(0.0, 1.0, size=(rows, 2))
    (tmp / "p.csv").write_text("q1,q2\n" + "\n".join(f"{a:.6f},{b:.6f}" for a, b in values) + "\n",
                               encoding="utf-8")
    return "p.csv"


_SWEEP = ("sweep", "run", _ARM, "--t-final", "1", "--dt", "0.01", "--keep", "final_state", "--store", "s.zarr")

for _rows, _extra in ((1_000_000, ()), (200_000, ()), (5000, ("--max-points", "4000"))):
    def _many(tmp: Path, rows: int = _rows, extra: tuple[str, ...] = _extra):  # noqa: ANN202
        return CliCall((*_SWEEP[:-2], "--points", _points(tmp, rows), *extra, "--store", "s.zarr"),
                       ("p.csv", "--max-points"))

    case(f"sweep/points-{_rows}-rows{'-limit-lowered' if _extra else ''}", 29, produces=("p.csv",))(_many)

for _dt in ("1e-12", "1e-300", "5e-324"):
    case(f"sweep/dt-{_dt}", 29)(lambda tmp, dt=_dt: CliCall(
        ("sweep", "run", _ARM, "--grid", "q1=0:1:8", "--t-final", "1", "--dt", dt, "--store", "s.zarr"), ("dt",)))


def _silent_listener(accept: bool) -> int:
    """A TCP port that accepts (or only queues) connections and never says a word; its port."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    held: list[socket.socket] = []

    def serve() -> None:
        while accept:
            held.append(server.accept()[0])

    threading.Thread(target=serve, daemon=True).start()
    return int(server.getsockname()[1])


for _accept in (True, False):
    def _scheduler(tmp: Path, accept: bool = _accept):  # noqa: ANN202
        port = _silent_listener(accept)
        return CliCall(("sweep", "run", _ARM, "--grid", "q1=0:1:4", "--t-final", "1", "--dt", "0.01",
                        "--store", "s.zarr", "--scheduler", f"tcp://127.0.0.1:{port}"), ("Dask scheduler",))

    case(f"sweep/scheduler-that-{'accepts-and-' if _accept else 'queues-and-'}never-answers", 29)(_scheduler)
