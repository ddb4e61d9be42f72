"""Readable tables of a :func:`~viability.lab.bench.run_benchmarks` result (``viability bench``)."""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

__all__ = ["format_result"]


def _us(x: float | None) -> str:
    return "-" if x is None else f"{x * 1e6:,.1f}"


def _ms(x: float | None) -> str:
    return "-" if x is None else f"{x * 1e3:,.2f}"


def _fmt_polygon(p: dict[str, Any]) -> list[str]:
    lines = [f"1. Polygon: ours (closed form) vs SLSQP on Eq. 23; {p['case']}",
             f"   baselines: {p['baseline']['starts']} random starts (the paper's method), and "
             "one start on the braking parabola (fair)",
             f"   {'a':>3} {'h':>3} {'ours/bound':>11} {'ours/poly':>10} {'SLSQP x20':>11} "
             f"{'fair':>9} {'speed-up':>9} {'fair':>7} {'ratio ours':>10} {'x20':>7} "
             f"{'fair':>7} ok",
             "   " + " " * 8 + "[µs]" + " " * 8 + "[µs]" + " " * 8 + "[ms]" + " " * 6 + "[ms]"]
    for r in p["rows"]:
        lines.append(
            f"   {r['a_max']:>3g} {r['h']:>3} {_us(r['chain_s']):>11} {_us(r['polygon_s']):>10} "
            f"{_ms(r['slsqp_s']):>11} {_ms(r['fair_s']):>9} {r['speedup']:>8,.0f}x "
            f"{r['speedup_fair']:>6,.0f}x {r['ours_ratio']:>10.4f} {r['slsqp_ratio']:>7.4f} "
            f"{r['fair_ratio']:>7.4f} {'yes' if r['area_ok'] else 'NO'}")
    lines.append(f"   median speed-up per bound: {p['speedup']:,.0f}x vs 20 starts, "
                 f"{p['speedup_fair']:,.0f}x vs the fair start (which reached our area on "
                 f"every row: {p['fair_optimal']}); area >= SLSQP's everywhere: {p['area_ok']}")
    for r in p.get("large_h", []):
        lines.append(f"   large h = {r['h']}: {_us(r['chain_s'])} µs per bound, "
                     f"{_us(r['polygon_s'])} µs per polygon, ratio {r['ours_ratio']:.4f}")
    b = p.get("batch")
    if b:
        lines.append(f"   batch of {b['joints']:,} random joints, h = {b['sides']}: "
                     f"{_us(b['per_joint_s'])} µs per joint (polygon_arrays, one call), "
                     f"{_us(b['loop_per_joint_s'])} µs per joint (loop of optimal_polygon), "
                     f"{_us(b['chain_per_bound_s'])} µs per bound (loop of optimal_chain)")
    return lines


def _stress_row(name: str, d: dict[str, Any]) -> str:
    return (f"   {name:<10}{d['steps']:>6} {_us(d['median_s']):>9} {_us(d['p99_s']):>11} "
            f"{_us(d['max_s']):>11} {_us(d['cpu_p99_s']):>11} {d['fallback_steps']:>5} "
            f"{d['infeasible_steps']:>5} {d['max_violation']:>9.2g} "
            f"{d['solver_joint_fraction']:>6.2f}")


def _fmt_mpc(m: dict[str, Any]) -> list[str]:
    return [*_fmt_stress(m["stress"]), *_fmt_cvxpy(m), *_fmt_daqp(m["daqp"]),
            *_fmt_profile(m["profile"])]


def _fmt_stress(st: dict[str, Any]) -> list[str]:
    sc = st["scenario"]
    lines = [f"2. MPC stress: {sc['robot']}, h = {sc['sides']}, N = {sc['horizon']}, "
             f"T = {sc['period_s'] * 1e3:g} ms, jumps every {sc['jump_s']} s ({sc['targets']}), "
             f"seed {sc['seed']}; backends interleaved",
             f"   {'backend':<10}{'steps':>6} {'median':>9} {'p99':>11} {'max':>11} "
             f"{'CPU p99':>11} {'fallb':>5} {'infs':>5} {'max viol':>9} {'solver':>6}",
             "   " + " " * 16 + "[µs]" + " " * 8 + "[µs]" + " " * 8 + "[µs]" + " " * 8 + "[µs]"]
    for b in ("daqp", "osqp", "daqp_side_by_side", "daqp_alone"):
        if b in st:
            lines.append(_stress_row(b, st[b]))
    lines.append("   side by side (" + str(st["side_by_side_steps"]) + " steps): p99 ratio "
                 + ", ".join(f"{b}/daqp {v:,.0f}x" for b, v in st["p99_ratio"].items()))
    if "machine_jitter" in st:
        j = st["machine_jitter"]
        lines.append(f"   machine jitter: identical numpy work of {_us(j['median_s'])} µs median "
                     f"has p99 {_us(j['p99_s'])} µs (p99/median "
                     f"{st['p99_over_median']['fixed_work']:.2f}; the step's: "
                     f"{st['p99_over_median']['ours']:.2f})")
    return lines


def _fmt_cvxpy(m: dict[str, Any]) -> list[str]:
    cv = m["cvxpy"]
    lines = []
    for scen in ("stress", "exp2"):
        c = cv[scen]
        lines.append(f"   vs cvxpy + Parameters ({scen}, {c['compared_steps']} steps): ours "
                     f"{_us(c['ours']['median_s'])} µs (screen off), "
                     f"{_us(c['ours_screened']['median_s'])} µs (screen on)")
        for name, d in c["cvxpy"].items():
            lines.append(f"      cvxpy+{name:<9} median {_us(d['median_s']):>9} µs, p99 "
                         f"{_us(d['p99_s']):>11} µs, x{d['ratio']:,.1f} (screened "
                         f"x{d['ratio_screened']:,.1f}), max |du| {d['max_abs_du']:.2g} "
                         f"rad/s^2, {d['statuses']}")
    fa = cv["stress"]["fastest_any"]
    lines.append(f"   speedup_vs_cvxpy_param {m['speedup_vs_cvxpy_param']:.1f}x, screened "
                 f"{m['speedup_vs_cvxpy_param_screened']:.1f}x (vs cvxpy+"
                 f"{cv['stress']['baseline']}, the fastest that agrees to "
                 f"{cv['agree_tol']:g} rad/s^2; fastest of all: {fa['name']}, x{fa['ratio']:.1f})")
    return lines


def _fmt_profile(profile: dict[str, Any]) -> list[str]:
    lines = []
    for key, prof in profile.items():
        stages = ", ".join(f"{k} {_us(v['median_s'])} ({100 * v['share']:.0f}%)"
                           for k, v in prof["stages"].items())
        lines.append(f"   profile ({key}): step {_us(prof['step_median_s'])} µs: {stages}")
    return lines


def _fmt_daqp(d: dict[str, Any]) -> list[str]:
    lines = ["   DAQP per joint solve: iterations median/p99/max, step median/p99 [µs] per "
             "variant (the default: neither screening nor shift)"]
    for scen, by in d["timing"].items():
        its = d["iterations"][scen]
        cells = "; ".join(
            f"{v}: {its[v]['iterations_median']:g}/{its[v]['iterations_p99']:g}/"
            f"{its[v]['iterations_max']} it, {_us(t['median_s'])}/{_us(t['p99_s'])}"
            for v, t in by.items())
        lines.append(f"   {scen:<10} {cells}")
    f, w = d["fit"], d["worst_case"]
    lines.append(f"   cost per iteration {_us(f['per_iteration_s'])} µs (fit), p99 "
                 f"{_us(f['per_iteration_p99_s'])} µs; fixed {_us(f['fixed_s'])} µs per solve; "
                 f"worst iterations {d['iterations_max']}")
    lines.append(f"   worst-case step (CPU) with cap {w['cap']}: {_ms(w['bound_s'])} ms (fallback "
                 f"step p99 {_ms(w['fallback_step']['p99_s'])} ms + {w['joints']} x ("
                 f"{_us(w['adapter_s'])} µs adapter + {w['cap']} x "
                 f"{_us(w['per_iteration_s'])} µs)); typical {_ms(w['bound_typical_s'])} ms; "
                 f"check at cap {w['check']['cap']}: p99 "
                 f"{_ms(w['check']['p99_s'])} ms (max {_ms(w['check']['max_s'])}) <= "
                 f"{_ms(w['check']['bound_s'])} ms: {w['check']['holds_p99']}")
    r = d["recommendation"]
    lines.append(f"   recommended iteration cap {r['iter_limit']} (1.5 x the worst; shipped "
                 f"{r.get('shipped', '-')}; bound "
                 f"{_ms(r['iter_limit_bound_s'])} ms); screening beats the solver on every "
                 f"scenario: {r['screen_beats_solver_everywhere']}")
    return lines


def _fmt_scaling(s: dict[str, Any]) -> list[str]:
    lines = [f"3. Scaling, every joint constrained ({s['targets']}): median / p99 [µs], "
             "solver share"]
    for r in s["rows"]:
        cells = "  ".join(f"{b} {_us(r[b]['median_s'])} / {_us(r[b]['p99_s'])} "
                          f"({r[b]['steps']} steps, {r[b]['solver_joint_fraction']:.2f})"
                          for b in ("daqp", "osqp") if b in r)
        lines.append(f"   n = {r['n']:>3}: {cells}")
    lines.append("   log-log slope vs n: " + ", ".join(f"{b} {v:.2f}"
                                                     for b, v in s["slope"].items()))
    return lines


def _fmt_quality(q: dict[str, Any]) -> list[str]:
    lines = [f"4. Quality: tracking RMS vs the full-preview optimum (one QP per joint over "
             f"the whole run, position at {q['subsamples']} instants per period, Clarabel)"]
    for name, ex in q["experiments"].items():
        c = ex["ceiling"]
        lines.append(f"   {name}: ceiling RMS per joint [mrad] "
                     + " ".join(f"{1e3 * v:.2f}" for v in c["rms"])
                     + " (restricted: " + " ".join(f"{1e3 * v:.2f}" for v in c["rms_upper"])
                     + ")")
        for N, d in ex["nmpc"].items():
            lines.append(f"      exact NMPC N = {N}: RMS " + " ".join(
                f"{1e3 * v:.2f}" for v in d["rms"]) + f" mrad, step "
                f"{_ms(d['step_median_s'][0])} ms")
        for mode, by in ex.get("ratio", {}).items():
            lines.append(f"      ours {mode:<4} joint 1 / ceiling: " + ", ".join(
                f"N = {N}: {v:.3f}" for N, v in by.items()))
        for N, v in ex.get("nmpc_ratio", {}).items():
            lines.append(f"      exact NMPC N = {N} joint 1 / ceiling: {v:.3f}")
    return lines


def _fmt_other(name: str, d: dict[str, Any]) -> list[str]:
    if name == "onestep":
        from viability.lab.bench.onestep import format_onestep

        return ["5. " + format_onestep(d)]
    if name == "batch":
        from viability.lab.bench.batch import format_batch

        return ["7. Many robots at once:", *("   " + line for line in format_batch(d))]
    if name == "realtime":
        from viability.lab.bench.realtime import format_realtime

        return ["8. The compiled MPC step (real time):",
                *("   " + line for line in format_realtime(d))]
    if name == "jerk":
        from viability.lab.bench.jerk import format_jerk

        return ["6. Jerk-limited joints:", *format_jerk(d)]
    return [f"{name}:", *("   " + line for line in json.dumps(d, indent=1).splitlines()[:40])]


_FORMATS: dict[str, Callable[[dict[str, Any]], list[str]]] = {
    "polygon": _fmt_polygon, "mpc": _fmt_mpc, "scaling": _fmt_scaling, "quality": _fmt_quality}


def format_result(result: dict[str, Any]) -> str:
    """Readable tables of a :func:`~viability.lab.bench.run_benchmarks` result.

    Args:
        result: The result (or a results file read back).

    Returns:
        The tables, starting with the machine, the run's start and end (UTC) and the load.
    """
    m = result["machine"]
    load = (m.get("load_average"), m.get("load_average_end"))
    blas = m.get("blas_threads") or {}
    lines = [f"machine: {result['machine_line']}",
             f"run: {' '.join(m.get('command') or ['(command not recorded)'])}; started "
             f"{m.get('started_utc', '?')}, ended {m.get('ended_utc', '?')}",
             f"load average (1/5/15 min) at start {load[0]}, at end {load[1]}; BLAS threads "
             + (", ".join(f"{k} {v}" for k, v in blas.items()) or "unknown"), ""]
    for part, d in result.items():
        if not isinstance(d, dict) or part in ("machine", "seconds", "targets"):
            continue
        if "error" in d:
            lines += [f"{part}: {d['error']}", ""]
        else:
            fmt = _FORMATS.get(part)
            lines += [*(fmt(d) if fmt else _fmt_other(part, d)), ""]
    if result.get("targets"):
        lines.append("Targets:")
        lines += [f"   {'met   ' if t['met'] else 'MISSED'} {t['target']}: {t['measured']}"
                  for t in result["targets"]]
        lines.append("")
    if result.get("non_finite"):
        lines.append("not finite (null in the JSON): " + "; ".join(result["non_finite"]))
    lines.append("seconds: " + ", ".join(f"{k} {v:.1f}" for k, v in result["seconds"].items()))
    return "\n".join(lines)
