"""Run every benchmark part in one process and assemble one JSON-ready result.

Parts (:data:`PARTS`, in run order): ``polygon`` (closed form vs SLSQP on Eq. 23), ``mpc``
(the stress test of both backends side by side, ours vs cvxpy with Parameters, DAQP's
iterations/shift/screening and the worst-case step, the step profile), ``scaling`` (n = 6…48,
every joint constrained, both backends), ``quality`` (tracking vs the full-preview optimum and
the exact NMPC), ``batch`` (the batch filter against a plain clip, per array library and
batch size), ``realtime`` (the compiled MPC step against the Python one,
:mod:`viability.lab.bench.realtime`) and ``onestep``, the one-step robot bounds: its module
``viability.lab.bench.onestep`` provides ``run_onestep(quick: bool) -> dict`` and
``format_onestep(result) -> str``; :func:`available_parts` lists the parts a default run
runs.

Sizes (:class:`Sizes`): :data:`FULL` (the run behind ``docs/performance.md``), :data:`QUICK`
(``--quick``: every part but ``jerk``, fewer steps and repeats, OSQP on a short prefix of the
stress run), :data:`SMOKE` (the tests' run, the smallest). Every ratio is measured within one
run. The result names the machine, the run's start and end (UTC) and the load average at
both (:func:`run_benchmarks`); :mod:`viability.lab.bench.results` writes and reads it as a results
file, and :mod:`viability.lab.bench.markdown` renders that file as the performance page.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from viability.lab.bench.machine import load_average, machine_info, machine_line, utc_now

__all__ = ["FULL", "PARTS", "QUICK", "SMOKE", "Sizes", "available_parts", "format_report",
           "run_benchmarks", "script_main", "sizes_name", "targets"]

#: The benchmark parts, in run order.
PARTS: tuple[str, ...] = ("polygon", "mpc", "scaling", "quality", "onestep", "batch", "realtime",
                          "jerk")


@dataclass(frozen=True)
class Sizes:
    """How much each part runs (steps, repeats, which cases).

    Attributes:
        quick: Passed to parts that take only a flag (``onestep``).
        polygon_sides: ``h`` values of the polygon table.
        polygon_accels: ``q̈_max`` cases [rad/s²].
        polygon_repeats: Timed repeats of each 20-start SLSQP run.
        polygon_extras: Also run Eq. 23 as printed and count single-start hits.
        polygon_number: Calls per timed batch of ours.
        large_h: ``h`` values of the large-h rows.
        batch: Joints of the batch row.
        stress_steps: Steps of the default backend's stress run.
        slow_steps: Steps of the side-by-side stress run (OSQP is far slower per step).
        cvxpy_steps: Stress steps of the cvxpy comparison.
        cvxpy_every: cvxpy solves on every this-many-th step.
        solver_steps: Stress steps of the DAQP measurements.
        paper_runs: The paper's runs measured beside them.
        profile_steps: Steps of the step profile.
        scaling_joints: ``n`` values.
        scaling_steps: Steps per ``n``, default backend.
        scaling_slow_steps: Steps per ``n``, side by side.
        quality_experiments: Experiments of the quality part.
        quality_joints: Joints (0-based) of the full-preview optimum.
        nmpc_joints: Joints of the exact NMPC runs.
        nmpc_horizons: Horizons of the exact NMPC.
        robots: Batch sizes of the ``batch`` part (robots stepped at once).
    """

    quick: bool
    polygon_sides: tuple[int, ...]
    polygon_accels: tuple[float, ...]
    polygon_repeats: int
    polygon_extras: bool
    polygon_number: int
    large_h: tuple[int, ...]
    batch: int
    stress_steps: int
    slow_steps: int
    cvxpy_steps: int
    cvxpy_every: int
    solver_steps: int
    paper_runs: tuple[tuple[str, str], ...]
    profile_steps: int
    scaling_joints: tuple[int, ...]
    scaling_steps: int
    scaling_slow_steps: int
    quality_experiments: tuple[str, ...]
    quality_joints: tuple[int, ...]
    nmpc_joints: tuple[int, ...]
    nmpc_horizons: tuple[int, ...]
    robots: tuple[int, ...] = (1, 16, 256, 4096, 65536)


_ALL_RUNS = (("exp1", "none"), ("exp1", "box"), ("exp1", "eq8"), ("exp2", "eq8"),
             ("exp2", "h3"), ("exp2", "h4"))
#: The full run.
FULL = Sizes(quick=False, polygon_sides=tuple(range(3, 12)), polygon_accels=(6.0, 3.0),
             polygon_repeats=3, polygon_extras=True, polygon_number=200,
             large_h=(12, 16, 20, 30, 40, 50), batch=10_000, stress_steps=1500,
             slow_steps=1500, cvxpy_steps=1500, cvxpy_every=3, solver_steps=1500,
             paper_runs=_ALL_RUNS, profile_steps=1500, scaling_joints=(6, 12, 24, 48),
             scaling_steps=500, scaling_slow_steps=20, quality_experiments=("exp1", "exp2"),
             quality_joints=tuple(range(6)), nmpc_joints=tuple(range(6)),
             nmpc_horizons=(20, 90))
#: ``--quick``.
QUICK = Sizes(quick=True, polygon_sides=tuple(range(3, 12)), polygon_accels=(6.0, 3.0),
              polygon_repeats=1, polygon_extras=False, polygon_number=50,
              large_h=(12, 20, 50), batch=10_000, stress_steps=1500, slow_steps=40,
              cvxpy_steps=150, cvxpy_every=5, solver_steps=300,
              paper_runs=(("exp1", "eq8"), ("exp2", "h4")), profile_steps=300,
              scaling_joints=(6, 12, 24, 48), scaling_steps=100, scaling_slow_steps=1,
              quality_experiments=("exp1",), quality_joints=(0,), nmpc_joints=(0,),
              nmpc_horizons=(20, 90), robots=(1, 256, 4096))
#: The tests' run.
SMOKE = Sizes(quick=True, polygon_sides=(3, 4), polygon_accels=(6.0,), polygon_repeats=1,
              polygon_extras=False, polygon_number=5, large_h=(12,), batch=100,
              stress_steps=60, slow_steps=3, cvxpy_steps=20, cvxpy_every=10, solver_steps=40,
              paper_runs=(), profile_steps=20, scaling_joints=(6, 12), scaling_steps=10,
              scaling_slow_steps=1, quality_experiments=("exp1",), quality_joints=(0,),
              nmpc_joints=(0,), nmpc_horizons=(20,), robots=(1, 64))


def _polygon(s: Sizes) -> dict[str, Any]:
    from viability.lab.bench.polygon import bench_batch, bench_large_h, bench_polygon

    out = bench_polygon(sides=s.polygon_sides, accels=s.polygon_accels,
                        repeats=s.polygon_repeats, paper_variant=s.polygon_extras,
                        count_hits=s.polygon_extras, number=s.polygon_number)
    out["large_h"] = bench_large_h(sides=s.large_h, number=s.polygon_number)
    out["batch"] = bench_batch(count=s.batch)
    return out


def _mpc(s: Sizes) -> dict[str, Any]:
    from viability.lab.bench.profile import bench_profile
    from viability.lab.bench.solver import bench_solver
    from viability.lab.bench.stress import bench_stress
    from viability.lab.bench.vs_cvxpy import bench_vs_cvxpy

    stress = bench_stress(steps=s.stress_steps, slow_steps=s.slow_steps)
    cvx = bench_vs_cvxpy(stress_steps=s.cvxpy_steps, every=s.cvxpy_every)
    return {"stress": stress, "median_s": stress["daqp_alone"]["median_s"],
            "p99_s": stress["daqp_alone"]["p99_s"], "cvxpy": cvx,
            "speedup_vs_cvxpy_param": cvx["speedup_vs_cvxpy_param"],
            "speedup_vs_cvxpy_param_screened": cvx["speedup_vs_cvxpy_param_screened"],
            "daqp": bench_solver(stress_steps=s.solver_steps, paper=s.paper_runs),
            "profile": {"screen": bench_profile(s.profile_steps),
                        "no_screen": bench_profile(s.profile_steps, screen=False)}}


def _scaling(s: Sizes) -> dict[str, Any]:
    from viability.lab.bench.scaling import bench_scaling

    return bench_scaling(joints=s.scaling_joints, steps=s.scaling_steps,
                         slow_steps=s.scaling_slow_steps)


def _quality(s: Sizes) -> dict[str, Any]:
    from viability.lab.bench.quality import bench_quality

    return bench_quality(experiments=s.quality_experiments, joints=s.quality_joints,
                         nmpc_joints=s.nmpc_joints, nmpc_horizons=s.nmpc_horizons)


def _onestep(s: Sizes) -> dict[str, Any]:
    from viability.lab.bench.onestep import run_onestep

    return run_onestep(quick=s.quick)


def _batch(s: Sizes) -> dict[str, Any]:
    from viability.lab.bench.batch import run_batch

    return run_batch(quick=s.quick, sizes=s.robots)


def _realtime(s: Sizes) -> dict[str, Any]:
    from viability.lab.bench.realtime import run_realtime
    from viability.lab.bench.realtime_onestep import (
        JERK_MAX_TARGET_S,
        JERK_P99_TARGET_S,
        ONESTEP_TARGET_S,
        bench_jerk_mpc,
        bench_onestep7,
    )

    out = run_realtime(s)
    out.update(bench_onestep7(s.quick))
    out["targets_s"] = {"onestep7": ONESTEP_TARGET_S, "jerk_p99": JERK_P99_TARGET_S,
                        "jerk_max": JERK_MAX_TARGET_S}
    if not s.quick:  # the Panda's jerk polytopes at 1 ms take 20-75 s to build
        out["jerk"] = bench_jerk_mpc(False)
    return out


def _jerk(s: Sizes) -> dict[str, Any]:
    from viability.lab.bench.jerk import bench_jerk

    return bench_jerk(quick=s.quick)


_RUNNERS: dict[str, Callable[[Sizes], dict[str, Any]]] = {
    "polygon": _polygon, "mpc": _mpc, "scaling": _scaling, "quality": _quality,
    "onestep": _onestep, "batch": _batch, "realtime": _realtime, "jerk": _jerk}


def targets(result: dict[str, Any]) -> list[dict[str, Any]]:
    """The performance targets against a result: ``{"target", "measured", "met"}`` each.

    Stress figures of the default backend are those of its run alone (``daqp_alone``); the
    ratio to OSQP is the side-by-side one. Wall time decides; CPU time is shown beside it (a
    wall-time tail on a shared machine holds the scheduler's preemptions). A part that did
    not run gives no rows.
    """
    rows: list[dict[str, Any]] = []

    def add(target: str, measured: str, met: bool) -> None:
        rows.append({"target": target, "measured": measured, "met": bool(met)})

    st = result.get("mpc", {}).get("stress")
    if st:
        d, side = st["daqp_alone"], st.get("daqp_side_by_side", st["daqp"])
        add("stress, default backend: p99 step <= 250 µs",
            f"{d['p99_s'] * 1e6:.0f} µs alone (CPU {d['cpu_p99_s'] * 1e6:.0f} µs), "
            f"{side['p99_s'] * 1e6:.0f} µs side by side", d["p99_s"] <= 250e-6)
        add("stress: max step < 2 ms", f"{d['max_s'] * 1e3:.2f} ms alone (CPU "
            f"{d['cpu_max_s'] * 1e3:.2f} ms), {side['max_s'] * 1e3:.2f} ms side by side",
            d["max_s"] < 2e-3)
        add("stress: 0 infeasible steps", str(d["infeasible_steps"]), d["infeasible_steps"] == 0)
        add("stress: 0 violations at and between samples",
            f"{d['violation_steps']} steps, max {d['max_violation']:.3g}",
            d["violation_steps"] == 0)
        add("stress: fallback only where the plan check fails (expect 0)",
            f"{d['fallback_steps']} steps", d["fallback_steps"] == 0)
        if "osqp" in st["p99_ratio"]:
            r = st["p99_ratio"]["osqp"]
            add("stress: p99 >= 10x below OSQP's (same run)", f"{r:,.0f}x", r >= 10)
    b = result.get("batch", {}).get("numpy", {}).get("4096")
    if b:
        add("batch filter, 4,096 Panda robots on numpy: >= 14 M joint-steps/s",
            f"{b['joint_steps_per_s'] / 1e6:.1f} M ({b['step_s'] * 1e3:.2f} ms a step)",
            b["joint_steps_per_s"] >= 14e6)
        add("batch filter: step <= 1.5x a plain clip (numpy, 4,096 robots)",
            f"{b['clip_ratio']:.1f}x", b["clip_ratio"] <= 1.5)
    rt = result.get("realtime", {}).get("stress")
    if rt:
        add("compiled MPC step, stress: median <= 0.3x today's Python step (interleaved)",
            f"{rt['median_ratio']:.2f}x ({rt['median_s'] * 1e6:.0f} µs vs "
            f"{rt['python_median_s'] * 1e6:.0f} µs)", rt["median_ratio"] <= 0.3)
        add("compiled MPC step, stress: p99 <= 0.4x today's", f"{rt['p99_ratio']:.2f}x "
            f"({rt['p99_s'] * 1e6:.0f} µs vs {rt['python_p99_s'] * 1e6:.0f} µs)",
            rt["p99_ratio"] <= 0.4)
        add("compiled MPC step, stress: median within 2x DAQP's own C time",
            f"{rt['floor_ratio']:.2f}x (floor {rt['floor_median_s'] * 1e6:.0f} µs)",
            rt["floor_ratio"] <= 2.0)
        add("compiled MPC step, stress: 0 fallbacks, first inputs = the Python path's",
            f"{rt['fallback_steps']} fallbacks, max |du| {rt['max_abs_du']:.2g}",
            rt["fallback_steps"] == 0 and rt["max_abs_du"] <= 1e-12)
    rt_all = result.get("realtime", {})
    if "onestep7_s" in rt_all:
        add("compiled one-step bounds, Panda's 7 joints, one state: <= 5 µs",
            f"{rt_all['onestep7_s'] * 1e6:.2f} µs (Python {rt_all['onestep7_python_s'] * 1e6:.1f}"
            " µs)", rt_all["onestep7_s"] <= 5e-6)
    jk = rt_all.get("jerk")
    if jk:
        add("compiled jerk MPC, Panda, T = 1 ms: p99 <= 250 µs",
            f"{jk['p99_s'] * 1e6:.0f} µs (median {jk['median_s'] * 1e6:.0f} µs; the same "
            f"machine's fixed work: p99 {jk['control']['p99_s'] * 1e6:.0f} µs)",
            jk["p99_s"] <= 250e-6)
        add("compiled jerk MPC: worst step <= 500 µs", f"{jk['max_s'] * 1e6:.0f} µs",
            jk["max_s"] <= 500e-6)
    sc = result.get("scaling", {})
    if sc.get("largest_n") == 48:
        p = sc["largest_n_p99_s"]
        cpu = sc["rows"][-1]["daqp"]["cpu_p99_s"]
        add("n = 48, all joints constrained: p99 <= 2 ms",
            f"{p * 1e3:.2f} ms (CPU {cpu * 1e3:.2f} ms)", p <= 2e-3)
    return rows


def available_parts(quick: bool = False) -> tuple[str, ...]:
    """The parts run by default: all of :data:`PARTS`, ``jerk`` only in a full run.

    Args:
        quick: For a quick run (``--quick``, or sizes with ``quick`` set).
    """
    return tuple(p for p in PARTS if not (quick and p == "jerk"))


def sizes_name(sizes: Sizes) -> str:
    """``"full"``, ``"quick"`` or ``"smoke"`` for :data:`FULL`, :data:`QUICK`, :data:`SMOKE`.

    Args:
        sizes: The sizes of a run.

    Returns:
        The name, ``"custom"`` for any other sizes.

    Examples:
        >>> sizes_name(QUICK), sizes_name(Sizes(**{**SMOKE.__dict__, "batch": 7}))
        ('quick', 'custom')
    """
    return next((name for name, s in (("full", FULL), ("quick", QUICK), ("smoke", SMOKE))
                 if s == sizes), "custom")


def run_benchmarks(quick: bool = False, parts: tuple[str, ...] | None = None,
                   progress: Callable[[str], None] | None = None,
                   single_thread_blas: bool = True,
                   done: Callable[[str], None] | None = None,
                   sizes: Sizes | None = None,
                   command: Sequence[str] | None = None) -> dict[str, Any]:
    """Run the benchmark ``parts`` and return one JSON-ready dict.

    Args:
        quick: Run :data:`QUICK` instead of :data:`FULL` (fewer steps and repeats).
        parts: Subset of :data:`PARTS` (default :func:`available_parts`); recorded as the
            ``only`` option when given.
        progress: Called with a short message before each part (e.g. ``click.echo`` to stderr).
        single_thread_blas: Pin the loaded OpenBLAS libraries to one thread while running (see
            :mod:`viability.lab.bench.blas`: a multithreaded BLAS only slows these tiny problems,
            the SLSQP baseline most); both settings are recorded in ``machine`` and the
            previous one is restored at the end.
        done: Called with the part's name after each part (e.g. to advance a progress bar).
        sizes: Explicit sizes (overrides ``quick``; :data:`SMOKE` for tests).
        command: The command line that started the run (e.g. ``["viability", "bench",
            "--quick"]``), recorded in ``machine.command``.

    Returns:
        ``{"machine": …, "machine_line": …, "quick": …, "seconds": {part: s}, "<part>": …,
        "targets": …}``; a part whose optional package (cvxpy, casadi) is missing holds
        ``{"error": message}`` instead. ``machine`` is
        :func:`~viability.lab.bench.machine.machine_info` at the start (``load_average`` is the
        start's) plus ``blas_threads``, ``blas_threads_default``, ``started_utc`` and
        ``ended_utc`` (UTC, ISO 8601), ``load_average_end``, ``command`` (None when not
        given) and ``options`` (``quick``; ``only``: the parts asked for, None for the
        default; ``parts``: the parts run; ``sizes``: :func:`sizes_name`). ``seconds`` holds
        each part's wall time [s]. Main keys: ``mpc.stress.<backend>.{median_s, p99_s,
        max_s, cpu_p99_s, fallback_steps, infeasible_steps, max_violation}``,
        ``mpc.speedup_vs_cvxpy_param``, ``mpc.speedup_vs_cvxpy_param_screened``,
        ``mpc.daqp`` (iterations, cost per iteration, shift, screening, worst case),
        ``mpc.profile``, ``scaling.rows``, ``polygon.speedup``, ``polygon.speedup_fair``,
        ``polygon.batch``, ``quality.ceiling_rms``, ``quality.ratio.<mode>.<N>``.
    """
    from viability.lab.bench.blas import blas_threads, limit_blas_threads, set_blas_threads

    only = None if parts is None else list(parts)
    parts = available_parts(quick or (sizes is not None and sizes.quick)) if parts is None \
        else tuple(parts)
    bad = [p for p in parts if p not in _RUNNERS]
    if bad:
        raise ValueError(f"parts must be among {', '.join(PARTS)}, got {', '.join(bad)}")
    sz = sizes if sizes is not None else QUICK if quick else FULL
    info = machine_info()
    info["started_utc"] = utc_now()
    info["blas_threads_default"] = blas_threads()
    info["blas_threads"] = limit_blas_threads(1) if single_thread_blas else blas_threads()
    info["command"] = None if command is None else list(command)
    info["options"] = {"quick": sz.quick, "only": only, "parts": list(parts),
                       "sizes": sizes_name(sz)}
    out: dict[str, Any] = {"machine": info, "machine_line": machine_line(info),
                           "quick": sz.quick, "seconds": {}}
    try:
        for part in parts:
            if progress is not None:
                progress(f"bench: {part} ...")
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    out[part] = _RUNNERS[part](sz)
                except ImportError as e:
                    ours = (e.name or "").startswith("viability")
                    out[part] = {"error": f"{part} is not available here: {e}" if ours
                                 else f"{part} needs the 'bench' extra: {e}"}
            out["seconds"][part] = time.perf_counter() - t0
            if done is not None:
                done(part)
    finally:
        set_blas_threads(info["blas_threads_default"])
    info["ended_utc"] = utc_now()
    info["load_average_end"] = load_average()
    out["targets"] = targets(out)
    return out


def format_report(result: dict[str, Any]) -> str:
    """Readable tables of a :func:`run_benchmarks` result (:mod:`viability.lab.bench.report`)."""
    from viability.lab.bench.report import format_result

    return format_result(result)


def script_main(description: str, parts: tuple[str, ...] | None = None,
                argv: list[str] | None = None) -> None:
    """Command-line entry of the ``benchmarks/*.py`` scripts: ``[--quick] [--json] [--out F]``.

    Args:
        description: One line for ``--help``.
        parts: Which benchmark parts to run (see :data:`PARTS`; default all available).
        argv: Arguments (default: ``sys.argv[1:]``).
    """
    import argparse
    import json
    import sys

    from viability.lab.bench.results import json_ready, write_results

    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--quick", action="store_true", help="fewer steps and repeats")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--out", default=None, metavar="FILE.json",
                        help="also write the results file (JSON) here")
    args = parser.parse_args(argv)
    command = ["python", sys.argv[0], *(sys.argv[1:] if argv is None else argv)]
    result = json_ready(run_benchmarks(quick=args.quick, parts=parts,
                                       progress=lambda m: print(m, file=sys.stderr),
                                       command=command))
    if args.out:
        write_results(result, args.out)
    print(json.dumps(result, indent=2, allow_nan=False) if args.json
          else format_report(result))
