"""Running the whole suite: the sections, the targets, and the files written.

``run_suite(quick=..., out=...)`` runs the sections and the memory check, computes the
targets as ratios measured in the same run, profiles any missed target, and writes
``out`` (JSON), ``out`` with suffix ``.md`` (markdown) and PNG plots beside it.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from twolink_pin.errors import OutputPathError, ParameterError

from . import batch_work_precision, flip_map, per_call, throughput, urdf_fast_path, work_precision
from .arms import ARMS_FULL, ARMS_QUICK
from .mjcf import import_mujoco
from .report import markdown, plots, write_atomic, write_json
from .timing import machine

SCHEMA = "twolink-bench/1"
SECTIONS = ("per_call", "work_precision", "throughput", "threads", "memory", "batch_work_precision", "flip_map",
            "urdf_fast_path")
NOISE_NOTE = (
    "Timings are medians of repeats on the machine described above; when it is shared with other "
    "jobs (as during development: 2 cores, several users) they are noisy, and multi-threaded runs "
    "suffer most. Compare ratios within one run, not absolute numbers across runs."
)


def _rate_at(section: dict[str, Any], b: int, engine: str) -> float | None:
    for row in section["rows"]:
        if row["B"] == b:
            return row["motion_steps_per_second"].get(engine)
    return None


def _ratio(a: float | None, b: float | None) -> float | None:
    return a / b if a and b else None


def _target(name: str, goal: float, measured: float | None, *, at_most: bool = False,
            unit: str = "x") -> dict[str, Any]:
    """One target: met when ``measured`` is at least (or with ``at_most``, at most) ``goal``."""
    met = None if measured is None else (measured <= goal if at_most else measured >= goal)
    return {"name": name, "goal": goal, "ratio": measured, "met": met, "at_most": at_most, "unit": unit}


def _why_short(entry: dict[str, Any], context: str, profile: list[dict[str, Any]] | None = None) -> str:
    if entry["ratio"] is None:
        return "not measured (its section was not run, or the engines disagreed)."
    measured, goal = entry["ratio"], entry["goal"]
    by = measured / goal if entry["at_most"] else goal / measured
    top = "; ".join(f"{p['function']} {100 * p['own_fraction']:.0f}% ({p['calls']} calls)" for p in (profile or [])[:4])
    return (f"missed: {measured:.3g}{entry['unit']} where {'<=' if entry['at_most'] else '>='} {goal:g}{entry['unit']} "
            f"was the goal ({by:.2g}x short). {context}" + (f" Profile (own time): {top}." if top else ""))


def arithmetic_bound(th: dict[str, Any] | None) -> dict[str, Any]:
    """The compiled batch's ns per motion-step (B = 2000) beside the bound its arithmetic
    allows (flops per step over the measured peak) and the fraction of it reached."""
    rate = _rate_at(th, 2000, "compiled") if th else None
    peak, flops = (th or {}).get("peak_gflops"), (th or {}).get("flops_per_motion_step")
    if not (rate and peak and flops):
        return {}
    ns, bound = 1e9 / rate, flops / peak
    return {"ns_per_motion_step": ns, "bound_ns": bound, "fraction_of_bound": bound / ns}


def targets(sections: dict[str, Any]) -> list[dict[str, Any]]:
    """The issue's targets, each with what was measured in this run and, when missed, why."""
    out = []
    th = sections.get("throughput")
    ratio = _ratio(_rate_at(th, 2000, "compiled"), _rate_at(th, 2000, "mujoco rollout")) if th else None
    entry = _target("two-link batch, B = 2000, RK4, dt 1 ms, all cores: compiled vs mujoco.rollout", 80.0, ratio)
    entry.update(arithmetic_bound(th))
    if entry["met"] is False:
        entry["profile"] = throughput.profile_batch("compiled")
        entry["why"] = _why_short(entry, "The compiled kernel integrates each motion whole (no Python per step); "
                                         "on a shared machine its threads wait for descheduled cores.",
                                  entry["profile"])
    out.append(entry)
    for arm in (sections.get("batch_work_precision") or {}).get("arms", []):
        bound = arm.get("speedup_lower_bound")
        bounded = bool(bound) and not arm.get("speedup")
        entry = _target(f"any-URDF batch ({arm['arm']} via Pinocchio), final-state error 1e-8, B = {arm['B']}, "
                        f"{arm['t_final']:g} s: dop853 vs mujoco.rollout at its fastest RK4 step reaching it"
                        + (" (a lower bound: no RK4 step timed reaches it)" if bounded else ""),
                        3.0, arm.get("speedup") or (bound or {}).get("ratio"))
        if bounded:
            entry["lower_bound"] = True
            finest = bound["mujoco"]
            entry["why"] = (f"MuJoCo's finest step timed, {finest['setting']}, still errs by {finest['error']:.2g} and "
                            f"takes {finest['seconds']:.3g} s; ours reaches 1e-8 in "
                            f"{arm['at_target']['twolink simulate_batch']['seconds']:.3g} s, so the ratio at equal "
                            f"error is at least {bound['ratio']:.3g}x.")
        if entry["met"] is not True:
            ours = arm["at_target"].get("twolink simulate_batch")
            theirs = arm["at_target"].get("mujoco rollout")
            entry["why"] = _why_short(entry, (
                f"Ours: {ours['setting']}, {ours['mean_nfev']:.0f} evaluations a motion (12 batched abaInParallel "
                f"calls a step, 3 more for a dense output); MuJoCo: {theirs['setting']}, "
                f"{theirs['mean_nfev']:.0f} evaluations a motion, compiled end to end. Each of our evaluations pays "
                "NumPy for the stage sums and the spring and damping torques besides the ABA.")
                if ours and theirs else "One engine reached no run at the target error.", arm.get("profile"))
        out.append(entry)
    wp = sections.get("work_precision")
    speedup = (wp or {}).get("at_target", {}).get("speedup") if wp else None
    entry = _target("one paper motion at 1e-8 final-state error: simulate vs MuJoCo's Python mj_step loop", 20.0,
                    speedup)
    if entry["met"] is not True:
        entry["why"] = _why_short(entry, "simulate runs SciPy's DOP853 compiled for the two-link arm; the rest is "
                                         "Python around it (argument checks, the trajectory's energies).",
                                  (wp or {}).get("profile", []))
    out.append(entry)
    record = next((r for r in sections.get("per_call", []) if r["arm"] == "two-link" and r.get("timings_us")), None)
    fd = (record or {}).get("timings_us", {}).get("forward_dynamics", {})
    arm_us, aba_us = fd.get("twolink Arm.forward_dynamics"), fd.get("pinocchio aba")
    entry = _target("Arm.forward_dynamics, one call from Python, two-link: time over pin.aba's", 2.0,
                    _ratio(arm_us, aba_us), at_most=True)
    if entry["met"] is False:
        entry["why"] = _why_short(entry, "Each call converts and checks q, v and tau and adds the spring and damping "
                                         "torques in NumPy before pin.aba; NumPy's per-call overhead on 2-element "
                                         "arrays is about the cost of the ABA itself.")
    out.append(entry)
    fm = sections.get("flip_map")
    entry = _target(f"flip-time map {'x'.join(map(str, fm['grid'])) if fm else '512x512'}, 10 s, RK4 dt 0.01, "
                    "2 workers: compiled vs closed-form (per stage)", 5.0, (fm or {}).get("speedup"))
    if entry["met"] is not True:
        compute = (fm or {}).get("compute_seconds") or {}
        if fm and fm.get("compute_speedup") and len(compute) == 2:
            per_worker = {k: fm["motion_steps"] / v / fm["workers"] / 1e6 for k, v in compute.items()}
            context = (f"The compute alone (chunks handed out to chunks stored) took {compute['compiled']:.3g} s "
                       f"against {compute['closed-form']:.3g} s ({fm['compute_speedup']:.3g}x): "
                       f"{per_worker['compiled']:.3g} against {per_worker['closed-form']:.3g} M motion-steps/s a "
                       "worker, with the flip observer in the loop. The per-stage closed form pays the Python "
                       "integrator's array operations each stage; the whole-motion kernel's lead over it is what "
                       "bounds the ratio, and cluster start, stop and stores add the rest.")
        else:
            context = "The maps were not measured or did not agree."
        entry["why"] = _why_short(entry, context)
    out.append(entry)
    mem = sections.get("memory")
    peak = None if mem is None or "error" in mem else mem.get("peak_rss_mib")
    entry = _target("memory: 10^6 two-link motions, 2 samples, peak RSS", 400.0, peak, at_most=True, unit=" MiB")
    if entry["met"] is False and mem is not None:
        entry["why"] = _why_short(entry, f"After the imports alone the process holds {mem['baseline_rss_mib']:.0f} MiB "
                                         "(NumPy, SciPy, Pinocchio, numba's LLVM); the inputs and outputs add "
                                         f"{mem['inputs_and_outputs_mib']:.0f} MiB.")
    out.append(entry)
    uf = sections.get("urdf_fast_path") or {}
    for kind, work in (("batch", "simulate_batch, RK4 dt 1 ms, 1 s"), ("motion", "one simulate, 10 s, rtol 1e-10")):
        entry = _target(f"the paper's arm from urdf/twolink_springs.urdf over the same arm from TwoLinkParameters: "
                        f"{work}", 1.25, (uf.get("ratio") or {}).get(kind), at_most=True)
        if entry["met"] is False:
            paths = uf["paths"]
            entry["why"] = _why_short(entry, f"The arms take {paths['urdf']!r} and {paths['parameters']!r}.")
        out.append(entry)
    return out


def check_output_path(out: Path) -> Path:
    """The JSON path, checked before any benchmark runs (its folder must exist and be writable)."""
    out = Path(out)
    if out.suffix.lower() != ".json":
        raise OutputPathError(f"--out {out}: expected a .json file name", path=str(out))
    if not out.parent.exists() or not out.parent.is_dir():
        raise OutputPathError(f"--out {out}: folder {out.parent} does not exist", path=str(out))
    if out.exists() and out.is_dir():
        raise OutputPathError(f"--out {out}: is a directory", path=str(out))
    return out


def _stderr(message: str) -> None:
    print(f"twolink bench: {message}", file=sys.stderr, flush=True)


def run_suite(*, quick: bool, out: Path, make_plots: bool = True, sections: tuple[str, ...] = SECTIONS,
              log: Callable[[str], None] = _stderr) -> dict[str, Any]:
    """Run the benchmarks, write the files, return the results (as written to the JSON).

    ``log`` receives one line as each section starts (default: stderr).
    """
    out = check_output_path(out)
    unknown = set(sections) - set(SECTIONS)
    if unknown:
        raise ParameterError(f"unknown section(s) {', '.join(sorted(unknown))}; expected some of {', '.join(SECTIONS)}",
                             name="sections", value=sorted(unknown))
    import_mujoco()  # fail at once, with the extra's name, when MuJoCo is missing
    start = time.perf_counter()
    results: dict[str, Any] = {"schema": SCHEMA, "quick": quick, "machine": machine(), "note": NOISE_NOTE}
    done: dict[str, Any] = {}
    budget = 0.02 if quick else 0.2
    runners = {
        "per_call": lambda: per_call.run(ARMS_QUICK if quick else ARMS_FULL, budget=budget),
        "work_precision": lambda: work_precision.run(quick=quick),
        "throughput": lambda: throughput.run_throughput(quick=quick),
        "threads": lambda: throughput.run_threads(quick=quick),
        "memory": lambda: throughput.run_memory(quick=quick),
        "batch_work_precision": lambda: batch_work_precision.run(quick=quick),
        "flip_map": lambda: flip_map.run(quick=quick),
        "urdf_fast_path": lambda: urdf_fast_path.run(quick=quick),
    }
    chosen = [name for name in SECTIONS if name in sections]
    for i, name in enumerate(chosen, 1):
        log(f"[{i}/{len(chosen)}] {name} ...")
        done[name] = runners[name]()
    results["sections"] = done
    log("targets and profiles ...")
    results["targets"] = targets(done)
    md_path = out.with_suffix(".md")
    png = plots(results, out.with_suffix("")) if make_plots else []
    results["files"] = {"json": str(out), "markdown": str(md_path), "plots": [str(p) for p in png]}
    results["seconds"] = time.perf_counter() - start
    write_atomic(md_path, markdown(results).encode())
    write_json(out, results)
    return results
