"""Writing the results: JSON, a markdown summary and PNG plots, each written atomically."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from twolink_pin._atomic import write_bytes
from twolink_pin._figures import new_figure, save_figure
from twolink_pin.checks import json_compatible

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and ``os.replace``."""
    write_bytes(path, data)


def write_json(path: Path, results: dict[str, Any]) -> None:
    """Write ``results`` to ``path`` as indented JSON (NumPy values converted; infinities as strings), atomically."""
    write_atomic(path, (json.dumps(json_compatible(results), indent=2, allow_nan=False) + "\n").encode())


def _num(x: float | None, digits: int = 3) -> str:
    return "—" if x is None else f"{x:.{digits}g}"


def _rate(x: float | None) -> str:
    return "disagree" if x is None else f"{x / 1e6:.3g}"


def markdown(results: dict[str, Any]) -> str:
    """The human summary of a run."""
    m = results["machine"]
    out = [
        f"# twolink bench{' --quick' if results['quick'] else ''}",
        "",
        f"Machine: {m['cpu']}, {m['nproc']} usable cores (nproc), load average at start "
        f"{', '.join(f'{x:.2f}' for x in m['load_average_at_start'] or [])}; Python {m['python']}; "
        + ", ".join(f"{k} {v}" for k, v in m["versions"].items() if v) + ".",
        "",
        f"_{results['note']}_",
        "",
        "## Targets (ratios measured in this run)",
        "",
        "| target | goal | measured | met |",
        "| --- | ---: | ---: | :---: |",
    ]
    for t in results["targets"]:
        met = "—" if t["met"] is None else ("yes" if t["met"] else "**no**")
        unit = t.get("unit", "x")
        out.append(f"| {t['name']} | {'<=' if t.get('at_most') else '>='} {t['goal']:g}{unit} | "
                   f"{_num(t['ratio'])}{unit} | {met} |")
    sec = results["sections"]
    if "per_call" in sec:
        out += ["", "## 1. Per-call cost [us per call, from Python]", ""]
        for quantity in ("forward_dynamics", "inverse_dynamics", "mass_matrix"):
            engines: list[str] = []
            for rec in sec["per_call"]:
                for e in (rec.get("timings_us") or {}).get(quantity, {}):
                    if e not in engines:
                        engines.append(e)
            out += [f"**{quantity.replace('_', ' ')}**", "", "| arm (nv) | " + " | ".join(engines) + " |",
                    "| --- |" + " ---: |" * len(engines)]
            for rec in sec["per_call"]:
                row = (rec.get("timings_us") or {}).get(quantity)
                cells = [_num(row.get(e)) if row else "disagree" for e in engines]
                out.append(f"| {rec['arm']} ({rec['nv']}) | " + " | ".join(cells) + " |")
            out.append("")
        worst = max(max(v for k, v in r["agreement"].items() if isinstance(v, float) and k != "tolerance")
                    for r in sec["per_call"])
        out.append(f"Largest relative disagreement between engines (FD, ID, M): {worst:.2g}.")
    if "work_precision" in sec:
        wp = sec["work_precision"]
        out += ["", "## 2. Work-precision, the paper's run (10 s from q = (pi/3, pi/4))", "",
                f"Reference: DOP853 at rtol = 1e-14 (uncertainty {wp['reference']['uncertainty']:.2g}); "
                f"final state {', '.join(f'{x:.6f}' for x in wp['reference']['final_state'])} (q1, q2, v1, v2).",
                "", "| engine | method | setting | final-state error | seconds |", "| --- | --- | --- | ---: | ---: |"]
        for r in wp.get("runs") or []:
            out.append(f"| {r['engine']} | {r['method']} | {r['setting']} | {r['error']:.2g} | {r['seconds']:.3g} |")
    if "throughput" in sec:
        th = sec["throughput"]
        out += ["", f"## 3. Batched throughput [M motion-steps/s], RK4, dt = {th['dt']:g} s, "
                f"{th['threads']} threads", "",
                "| B | steps | compiled | closed-form | pinocchio | mujoco rollout | compiled / mujoco "
                "| closed-form / mujoco | pinocchio / mujoco |",
                "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for r in th["rows"]:
            rate = r["motion_steps_per_second"]
            mj = rate.get("mujoco rollout")
            ours = ("compiled", "closed-form", "pinocchio")
            ratio = [(_num(rate[k] / mj) if rate.get(k) and mj else "—") for k in ours]
            out.append(f"| {r['B']} | {r['steps']} | " + " | ".join(_rate(rate.get(k)) for k in ours)
                       + f" | {_rate(mj)} | " + " | ".join(ratio) + " |")
    if "threads" in sec:
        out += ["", "## 4. Thread scaling [M motion-steps/s], RK4", "",
                "| B | threads | compiled | closed-form | pinocchio | mujoco rollout |",
                "| ---: | ---: | ---: | ---: | ---: | ---: |"]
        for r in sec["threads"]["rows"]:
            rate = r["motion_steps_per_second"]
            out.append(f"| {r['B']} | {r['threads']} | " + " | ".join(
                _rate(rate.get(k)) for k in ("compiled", "closed-form", "pinocchio", "mujoco rollout")) + " |")
    if "memory" in sec:
        mem = sec["memory"]
        out += ["", "## Memory", ""]
        if "error" in mem:
            out.append(f"The million-motion run failed: {mem['error']}")
        else:
            out.append(f"{mem['B']:,} two-link motions, {mem['steps']} steps, S = 2, chunks of {mem['chunk_size']:,}: "
                       f"peak RSS {mem['peak_rss_mib']:.0f} MiB (after imports {mem['baseline_rss_mib']:.0f} MiB; "
                       f"inputs and outputs {mem['inputs_and_outputs_mib']:.0f} MiB), {mem['seconds']:.2f} s.")
    if "batch_work_precision" in sec:
        out += ["", "## 5. Work-precision of a batch on any URDF (through Pinocchio), 2 s from random starts", ""]
        for arm in sec["batch_work_precision"]["arms"]:
            out += [f"**{arm['arm']}** (nv = {arm['nv']}, B = {arm['B']}, {arm['threads']} threads; the two "
                    f"engines' references differ by {arm['reference_difference']:.2g})", "",
                    "| engine | method | setting | final-state error | evaluations a motion | seconds |",
                    "| --- | --- | --- | ---: | ---: | ---: |"]
            for r in arm["runs"]:
                out.append(f"| {r['engine']} | {r['method']} | {r['setting']} | {r['error']:.2g} | "
                           f"{r['mean_nfev']:.0f} | {r['seconds']:.3g} |")
            out.append("")
    if "flip_map" in sec:
        fm = sec["flip_map"]
        out += ["", f"## 6. Flip-time map {fm['grid'][0]} x {fm['grid'][1]}, {fm['t_final']:g} s, RK4 dt "
                f"{fm['dt']:g} s, {fm['workers']} Dask workers, end to end", "",
                "| backend | seconds, end to end | M motion-steps/s | seconds, compute | M motion-steps/s |",
                "| --- | ---: | ---: | ---: | ---: |"]
        for backend, secs in fm["seconds"].items():
            comp = fm.get("compute_seconds", {}).get(backend)
            row_cells = f"{comp:.3g} | {fm['motion_steps'] / comp / 1e6:.3g}" if comp else "— | —"
            out.append(f"| {backend} | {secs:.3g} | {fm['motion_steps'] / secs / 1e6:.3g} | {row_cells} |")
        out += ["", f"Maps agree: {'yes' if fm['maps_agree'] else '**no**'} ({100 * fm['disagreeing_fraction']:.2g} % "
                "of the cells' first flips more than a step apart or in one map only)."]
        if fm.get("chunks"):
            out += ["", f"Per chunk (goal: Dask's overhead <= {100 * fm['max_overhead']:.0f} % of a chunk's compute):",
                    "", "| backend | workers | chunks x points | compute, summed over chunks [s] | store writes [s] | "
                    "overhead per chunk / its compute | met | outside the compute (cluster start, stop) [s] |",
                    "| --- | --- | ---: | ---: | ---: | ---: | :---: | ---: |"]
            for backend, c in fm["chunks"].items():
                kind = "in this process" if c["in_process"] else "processes"
                met = {True: "yes", False: "**no**", None: "—"}[c["overhead_met"]]
                out.append(f"| {backend} | {c['threads']} {kind} | {c['chunks']} x {c['points']} | "
                           f"{c['compute_seconds']:.3g} | {c['store_seconds']:.3g} | "
                           f"{100 * c['overhead_fraction']:.2g} % | {met} | {c['outside_seconds']:.3g} |")
    if "urdf_fast_path" in sec:
        uf = sec["urdf_fast_path"]
        out += ["", "## 7. The paper's arm from its URDF against the same arm built from TwoLinkParameters", "",
                f"Paths: URDF {uf['paths']['urdf']!r}, parameters {uf['paths']['parameters']!r}; final states "
                f"differ by {max(uf['disagreement'].values()):.2g}.", "",
                "| work | URDF arm [s] | parameter-built arm [s] | URDF / parameters |", "| --- | ---: | ---: | ---: |"]
        for kind, label in (("batch", f"simulate_batch, RK4 dt {uf['dt']:g} s, B = {uf['B']}, {uf['t_batch']:g} s"),
                            ("motion", f"one simulate, {uf['t_motion']:g} s, rtol {uf['rtol']:g}")):
            secs = uf["seconds"][kind]
            out.append(f"| {label} | {secs['urdf']:.3g} | {secs['parameters']:.3g} | {_num(uf['ratio'][kind])}x |")
    for t in results["targets"]:
        if t.get("bound_ns"):
            out += ["", f"**Where the time goes** ({t['name']}): {t['ns_per_motion_step']:.3g} ns per motion-step "
                    f"(wall time over all threads) against {t['bound_ns']:.3g} ns that its arithmetic allows "
                    f"({sec['throughput']['flops_per_motion_step']} flops per RK4 step over the measured peak of "
                    f"{sec['throughput']['peak_gflops']:.3g} GFLOP/s, FMA chains on the same threads): "
                    f"{100 * t['fraction_of_bound']:.2g} % of the bound."]
        if t.get("why"):
            out += ["", f"**{t['name']}**: {t['why']}"]
    out.append("")
    return "\n".join(out)


def plots(results: dict[str, Any], stem: Path) -> list[Path]:
    """PNG plots next to the JSON: work-precision, throughput against B, per-call cost against nv."""
    written = []
    sec = results["sections"]
    wp = sec.get("work_precision", {}).get("runs")
    if wp:
        fig = new_figure(figsize=(6.4, 4.4))
        ax = fig.subplots()
        for key in dict.fromkeys((r["engine"], r["method"]) for r in wp):
            rs = [r for r in wp if (r["engine"], r["method"]) == key]
            ax.loglog([r["seconds"] for r in rs], [max(r["error"], 1e-16) for r in rs], "o-", label=" ".join(key))
        ax.axhline(sec["work_precision"]["target_error"], color="grey", ls=":", lw=1)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel("final-state error")
        ax.set_title("Work-precision, the paper's 10 s run")
        ax.legend(fontsize=7)
        written.append(_save(fig, stem, "work_precision"))
    th = sec.get("throughput", {}).get("rows")
    if th:
        fig = new_figure(figsize=(6.4, 4.4))
        ax = fig.subplots()
        for engine in ("compiled", "closed-form", "pinocchio", "mujoco rollout"):
            pts = [(r["B"], r["motion_steps_per_second"].get(engine)) for r in th]
            pts = [(b, x) for b, x in pts if x]
            if pts:
                ax.loglog(*zip(*pts), "o-", label=engine)
        ax.set_xlabel("batch size B")
        ax.set_ylabel("motion-steps per second")
        ax.set_title("Batched RK4 throughput, two-link arm")
        ax.legend()
        written.append(_save(fig, stem, "throughput"))
    pc = sec.get("per_call")
    if pc:
        fig = new_figure(figsize=(6.4, 4.4))
        ax = fig.subplots()
        for engine in ("pinocchio aba", "mujoco mj_forward", "twolink Arm.forward_dynamics",
                       "pinocchio abaInParallel, per state of 10^4, 1 thread"):
            pts = [(r["nv"], r["timings_us"]["forward_dynamics"].get(engine)) for r in pc if r.get("timings_us")]
            pts = sorted((n, x) for n, x in pts if x)
            if pts:
                ax.loglog(*zip(*pts), "o-", label=engine)
        ax.set_xlabel("joints nv")
        ax.set_ylabel("forward dynamics [us per state]")
        ax.set_title("Per-call cost against the number of joints")
        ax.legend(fontsize=7)
        written.append(_save(fig, stem, "per_call"))
    return written


def _save(fig: Figure, stem: Path, name: str) -> Path:
    fig.tight_layout()
    return save_figure(fig, stem.with_name(f"{stem.name}_{name}.png"), dpi=110)
