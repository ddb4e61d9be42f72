"""Run every benchmark of issue 5 in one process and assemble one JSON-ready result.

``quick=True`` keeps each part but shrinks its repeats (one SLSQP run per polygon, one closed
loop of ours, cvxpy rebuilt on every 20th step only, experiment 1 only for the exact
reference, fewer scaling steps) so the whole run takes well under a minute; the full run takes
a few minutes on a 2-core machine. Every ratio is measured within the same run.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from typing import Any

from viability.bench.machine import machine_info, machine_line

__all__ = ["PARTS", "format_report", "run_benchmarks", "script_main"]

#: The benchmark parts, in run order.
PARTS: tuple[str, ...] = ("polygon", "mpc", "nmpc", "scaling")


def _polygon(quick: bool) -> dict[str, Any]:
    from viability.bench.polygon import bench_batch, bench_large_h, bench_polygon

    out = bench_polygon(repeats=1 if quick else 3, paper_variant=not quick,
                        count_hits=not quick, number=50 if quick else 200)
    out["large_h"] = bench_large_h(sides=(12, 20, 50) if quick else (12, 16, 20, 30, 40, 50),
                                   number=50 if quick else 100)
    out["batch"] = bench_batch(count=1_000 if quick else 10_000)
    return out


def _mpc(quick: bool) -> dict[str, Any]:
    from viability.bench.mpc_step import bench_mpc_step

    out = bench_mpc_step(repeats=1 if quick else 3, rebuild_every=20 if quick else 2)
    if not quick and _has_screen():
        out["no_screen"] = bench_mpc_step(repeats=3, baselines=False, screen=False)
    return out


def _has_screen() -> bool:
    from viability.mpc import MPCConfig

    return hasattr(MPCConfig(), "screen")


def _nmpc(quick: bool) -> dict[str, Any]:
    from viability.bench.exact import bench_exact

    return bench_exact(experiments=(1,) if quick else (1, 2))


def _scaling(quick: bool) -> dict[str, Any]:
    from viability.bench.scaling import bench_scaling

    out = bench_scaling(steps=40 if quick else 456)
    if not quick and _has_screen():
        out["no_screen"] = bench_scaling(steps=120, screen=False)
    return out


_RUNNERS: dict[str, Callable[[bool], dict[str, Any]]] = {
    "polygon": _polygon, "mpc": _mpc, "nmpc": _nmpc, "scaling": _scaling}


def run_benchmarks(quick: bool = False, parts: tuple[str, ...] = PARTS,
                   progress: Callable[[str], None] | None = None,
                   single_thread_blas: bool = True,
                   done: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the benchmark ``parts`` and return one JSON-ready dict.

    Args:
        quick: Shrink repeats so the run takes well under a minute.
        parts: Subset of :data:`PARTS`.
        progress: Called with a short message before each part (e.g. ``click.echo`` to stderr).
        single_thread_blas: Pin the loaded OpenBLAS libraries to one thread while running (see
            :mod:`viability.bench.blas`: a multithreaded BLAS only slows these tiny problems,
            the SLSQP baseline most); both settings are recorded in ``machine`` and the
            previous one is restored at the end.
        done: Called with the part's name after each part (e.g. to advance a progress bar).

    Returns:
        ``{"machine": …, "quick": …, "seconds": {part: s}, "polygon": …, "mpc": …,
        "nmpc": …, "scaling": …}``; a part whose optional package (cvxpy, casadi) is missing
        holds ``{"error": message}`` instead.
        Top-level keys of issue 5: ``polygon.speedup``, ``polygon.area_ok``,
        ``mpc.median_s``, ``mpc.p99_s``, ``mpc.speedup_vs_cvxpy_param``,
        ``nmpc.rms_ratio``, ``scaling.rows``, ``machine``.
    """
    from viability.bench.blas import blas_threads, limit_blas_threads, set_blas_threads

    bad = [p for p in parts if p not in _RUNNERS]
    if bad:
        raise ValueError(f"parts must be among {', '.join(PARTS)}, got {', '.join(bad)}")
    info = machine_info()
    info["blas_threads_default"] = blas_threads()
    info["blas_threads"] = limit_blas_threads(1) if single_thread_blas else blas_threads()
    out: dict[str, Any] = {"machine": info, "machine_line": machine_line(info), "quick": quick,
                           "seconds": {}}
    try:
        for part in parts:
            if progress is not None:
                progress(f"bench: {part} ...")
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    out[part] = _RUNNERS[part](quick)
                except ImportError as e:
                    out[part] = {"error": f"{part} needs the 'bench' extra: {e}"}
            out["seconds"][part] = time.perf_counter() - t0
            if done is not None:
                done(part)
    finally:
        set_blas_threads(info["blas_threads_default"])
    out["load_average_end"] = machine_info()["load_average"]
    return out


def _us(x: float | None) -> str:
    return "-" if x is None else f"{x * 1e6:,.1f}"


def _fmt_polygon(p: dict[str, Any]) -> list[str]:
    base = p["baseline"]
    lines = [f"1. Polygon: ours (closed form) vs multistart SLSQP on Eq. 23 ({base['starts']} "
             f"starts, ftol={base['options']['ftol']:g}, maxiter={base['options']['maxiter']}, "
             f"exact gradients); {p['case']}",
             "   time per polygon [µs]: ours per bound (optimal_chain, cache cleared), ours "
             "whole polygon (optimal_polygon), SLSQP per bound",
             f"   {'a':>3} {'h':>3} {'ours/bound':>11} {'ours/poly':>10} {'SLSQP':>12} "
             f"{'speed-up':>9} {'(poly)':>7} {'ratio ours':>10} {'ratio SLSQP':>11} "
             f"{'paper var.':>10} {'hits':>5} ok"]
    for r in p["rows"]:
        pv = r.get("slsqp_paper_ratio")
        hits = r.get("slsqp_hits")
        lines.append(
            f"   {r['a_max']:>3g} {r['h']:>3} {_us(r['chain_s']):>11} {_us(r['polygon_s']):>10} "
            f"{_us(r['slsqp_s']):>12} {r['speedup']:>8,.0f}x {r['speedup_polygon']:>6,.0f}x "
            f"{r['ours_ratio']:>10.4f} {r['slsqp_ratio']:>11.4f} "
            f"{'-' if pv is None else f'{pv:.4f}':>10} {'-' if hits is None else hits:>5} "
            f"{'yes' if r['area_ok'] else 'NO'}")
    lines.append(f"   median speed-up: {p['speedup']:,.0f}x per bound, "
                 f"{p['speedup_polygon']:,.0f}x whole polygon; "
                 f"area >= SLSQP's for every h: {p['area_ok']}")
    lines.append("   ours for large h:  h  per bound [µs]  polygon [µs]  ratio")
    for r in p.get("large_h", []):
        lines.append(f"   {'':>17}{r['h']:>3} {_us(r['chain_s']):>15} {_us(r['polygon_s']):>13} "
                     f"{r['ours_ratio']:.4f}")
    b = p.get("batch")
    if b:
        lines.append(f"   batch of {b['joints']:,} random joints, h={b['sides']}: "
                     f"{_us(b['per_joint_s'])} µs per joint (polygon), "
                     f"{_us(b['chain_per_bound_s'])} µs per bound (chain); "
                     f"{b['short_range_joints']} short-range joints")
    return lines


def _fmt_mpc(m: dict[str, Any]) -> list[str]:
    cp, cr = m["cvxpy_param"], m["cvxpy_rebuild"]
    lines = [f"2. MPC step: experiment 2, {m['joints']} joints, N={m['horizon']}, polygon "
             f"h={m['sides']}, {m['steps']} steps x {m['repeats']} runs",
             f"   {'':<26}{'median [µs]':>12}{'p99 [µs]':>12}{'OSQP median':>13}{'ratio':>9}",
             f"   {'ours (whole step)':<26}{_us(m['median_s']):>12}{_us(m['p99_s']):>12}"
             f"{_us(m['osqp']['median_s']):>13}{1.0:>8.1f}x"]
    ns = m.get("no_screen")
    if ns:
        lines.append(f"   {'ours, screen off':<26}{_us(ns['median_s']):>12}{_us(ns['p99_s']):>12}"
                     f"{_us(ns['osqp']['median_s']):>13}"
                     f"{ns['median_s'] / m['median_s']:>8.1f}x")
    for name, d in (("cvxpy + Parameters", cp), ("cvxpy rebuilt each step", cr)):
        osqp = d.get("osqp", {}).get("median_s")
        lines.append(f"   {name:<26}{_us(d['median_s']):>12}{_us(d['p99_s']):>12}{_us(osqp):>13}"
                     f"{d['median_s'] / m['median_s']:>8.1f}x")
    lines.append(f"   OSQP called on {m['osqp_called_steps']} of "
                 f"{m['steps'] * m['repeats']} steps; max |u_cvxpy - u_ours| = "
                 f"{cp['max_abs_du']:.2g} rad/s^2 (param), "
                 f"{cr['max_abs_du']:.2g} (rebuild)")
    return lines


def _fmt_nmpc(x: dict[str, Any]) -> list[str]:
    lines = ["3. Exact reference: NMPC with Eq. 7 on every predicted state (CasADi + IPOPT)"]
    for e, ex in x["experiments"].items():
        lines.append(f"   experiment {e} (t_end = {ex['t_end']} s): tracking RMS / max of "
                     "q - q_des per joint [mrad], step time")
        for r in ex["rows"]:
            rms = " ".join(f"{v * 1e3:6.1f}" for v in r["rms"])
            mx = " ".join(f"{v * 1e3:6.1f}" for v in r["max"])
            ratio = r.get("rms_ratio")
            win = r.get("rms_ratio_reference_window")
            rr = ("" if ratio is None or win is None else
                  f"  j1 RMS/exact {ratio[0]:.3f} (t<=t_end: {win[0]:.3f})")
            tr = "" if "time_ratio" not in r else f"  time/exact {r['time_ratio']:.3f}"
            lines.append(f"   {r['controller']:>6} RMS {rms} | max {mx} | "
                         f"{_us(r['median_s'])} µs{rr}{tr}")
    return lines


def _fmt_scaling(s: dict[str, Any]) -> list[str]:
    def table(d: dict[str, Any], title: str) -> list[str]:
        hs = sorted({r["h"] for r in d["rows"]})
        out = [title, "   " + f"{'n':>4}" + "".join(f"{'h=' + str(h):>11}" for h in hs)]
        for n in sorted({r["n"] for r in d["rows"]}):
            cells = {r["h"]: r["median_s"] for r in d["rows"] if r["n"] == n}
            out.append("   " + f"{n:>4}" + "".join(f"{_us(cells[h]):>11}" for h in hs))
        out.append("   slope of log t vs log n per h: " + ", ".join(
            f"h={h}: {v:.2f}" for h, v in d["slope_n"].items()))
        out.append("   slope of log t vs log h per n: " + ", ".join(
            f"n={n}: {v:.2f}" for n, v in d["slope_h"].items()))
        return out

    lines = table(s, f"4. Scaling: our median step time [µs], experiment 2, first {s['steps']} "
                     "steps")
    if s.get("no_screen"):
        lines += table(s["no_screen"], "   with screen=False (OSQP on every step)")
    return lines


def format_report(result: dict[str, Any]) -> str:
    """Readable tables of a :func:`run_benchmarks` result."""
    load = (result["machine"].get("load_average"), result.get("load_average_end"))
    blas = result["machine"].get("blas_threads") or {}
    lines = [f"machine: {result['machine_line']}",
             f"load average (1/5/15 min) at start {load[0]}, at end {load[1]}; BLAS threads "
             + (", ".join(f"{k} {v}" for k, v in blas.items()) or "unknown"), ""]
    fmts = {"polygon": _fmt_polygon, "mpc": _fmt_mpc, "nmpc": _fmt_nmpc,
            "scaling": _fmt_scaling}
    for part in PARTS:
        if part in result and "error" in result[part]:
            lines += [f"{part}: {result[part]['error']}", ""]
        elif part in result:
            lines += [*fmts[part](result[part]), ""]
    lines.append("seconds: " + ", ".join(f"{k} {v:.1f}" for k, v in result["seconds"].items()))
    return "\n".join(lines)


def script_main(description: str, parts: tuple[str, ...] = PARTS,
                argv: list[str] | None = None) -> None:
    """Command-line entry of the ``benchmarks/*.py`` scripts: ``[--quick] [--json]``.

    Args:
        description: One line for ``--help``.
        parts: Which benchmark parts to run (see :data:`PARTS`).
        argv: Arguments (default: ``sys.argv[1:]``).
    """
    import argparse
    import json
    import sys

    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    result = run_benchmarks(quick=args.quick, parts=parts,
                            progress=lambda m: print(m, file=sys.stderr))
    print(json.dumps(result, indent=2) if args.json else format_report(result))
