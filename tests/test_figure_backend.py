"""No library call switches the user's matplotlib backend or goes through pyplot: every figure
is a ``matplotlib.figure.Figure`` on the Agg canvas (``twolink_pin._figures``)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent('''
    import math, sys, types
    from pathlib import Path
    import matplotlib
    import numpy as np

    matplotlib.rcParams["backend"] = "svg"  # the user's choice: not Agg
    out = Path(sys.argv[1])
    from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate
    from twolink_pin.analysis import modal_analysis, quintic, torque_profile
    from twolink_pin.analysis.plots import plot_modes, plot_potential, plot_torques
    from twolink_pin.benchmarks.report import plots as bench_plots
    from twolink_pin.control.optimal import comparison_figure as optimal_figure
    from twolink_pin.reproduce.figures import comparison_figure, paper_figures
    from twolink_pin.reproduce.runs import Run

    arm = load_arm(TwoLinkParameters.paper(), springs=[Spring(40.0, math.pi / 2), Spring(15.0, 0.0)])
    written = [
        plot_potential(arm, np.array([[-3.0, 3.0], [-3.0, 3.0]]), [], out / "potential.png", resolution=9),
        plot_modes(arm, modal_analysis(arm, [math.pi / 2, 0.0]), out / "modes.png"),
        plot_torques([torque_profile(arm, quintic([0.0, 0.0], [1.0, 0.5], 1.0, samples=21))], out / "torques.png",
                     arm.joint_names, "title"),
    ]
    run = Run(name="r", label="r", arm=arm, trajectory=simulate(arm, [1.0, 0.7], [0.0, 0.0], 1.0, samples=21),
              reading="printed", kind="free")
    written += paper_figures(run, out, paper_marks=False)
    written.append(comparison_figure([run], "angles", out / "compare.png", "title"))
    t = np.linspace(0.0, 1.0, 11)
    result = types.SimpleNamespace(t=t, u=np.zeros((10, 2)), effort=0.0)
    row = types.SimpleNamespace(result=result, label="none")
    task = types.SimpleNamespace(nv=2, description="a task")
    written.append(Path(optimal_figure([types.SimpleNamespace(rows=[row], task=task)], str(out / "optimal.png"))))
    written += bench_plots({"sections": {"throughput": {"rows": [{"B": 10, "motion_steps_per_second": {
        "compiled": 40.0}}, {"B": 100, "motion_steps_per_second": {"compiled": 50.0}}]}}}, out / "bench")
    try:
        from twolink_pin.sweep import SweepStore, grid_study, plot_map
    except ImportError:  # the sweep extra is not installed
        pass
    else:
        study = grid_study(load_arm(TwoLinkParameters.paper()), ["q1=-3:3:4", "q2=-3:3:3"], t_final=1.0, dt=0.01,
                           keep=["flip_time"])
        store = SweepStore.create_or_open(out / "s.zarr", study)
        for index in study.chunk_indices():
            shape = [s.stop - s.start for s in study.region(index)] + [2]
            store.write_chunk(index, {"flip_time": np.ones(shape)})
        written.append(plot_map(store, out / "map.png"))
    assert all(p.stat().st_size > 1000 for p in written), written
    print(len(written), "matplotlib.pyplot" in sys.modules, matplotlib.rcParams["backend"])
''')


def test_figures_leave_the_backend_alone_and_never_import_pyplot(tmp_path):
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    count, pyplot, backend = done.stdout.split()
    assert int(count) >= 10
    assert pyplot == "False"  # pyplot would pick (and with matplotlib.use, switch) the process's backend
    assert backend == "svg"
