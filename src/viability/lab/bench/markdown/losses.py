"""*Where we lose*: statements computed from the numbers of the result only."""

from __future__ import annotations

from typing import Any

from ._format import _g, _pct, _q, _settings, _stress_side, _t, _x
from .batch import _batch_losses
from .realtime import _realtime_losses


def _losses(res: dict[str, Any]) -> list[str]:
    """Statements computed from the result: where a baseline wins, or a figure flatters us."""
    ok = {k: v for k, v in res.items() if isinstance(v, dict) and "error" not in v}
    mpc = ok.get("mpc", {})
    return [*_targets_missed(res.get("targets") or []), *_polygon_losses(ok.get("polygon")),
            *_stress_losses(mpc.get("stress")), *_cvxpy_losses(mpc.get("cvxpy", {})),
            *_daqp_losses(mpc.get("daqp")), *_profile_losses(mpc.get("profile", {})),
            *_scaling_losses(ok.get("scaling")), *_quality_losses(ok.get("quality")),
            *_onestep_losses(ok.get("onestep")), *_batch_losses(ok.get("batch")),
            *_realtime_losses(ok.get("realtime")), *_jerk_losses(ok.get("jerk"))]


def _targets_missed(targets: list[dict[str, Any]]) -> list[str]:
    missed = [t for t in targets if not t["met"]]
    if not missed:
        return []
    return ["Targets missed: " + "; ".join(f"{t['target']} (measured {t['measured']})"
                                           for t in missed) + "."]


def _polygon_losses(p: dict[str, Any] | None) -> list[str]:
    out: list[str] = []
    if not p:
        return out
    if p.get("fair_optimal"):
        out.append("A well-started SLSQP (one start on the braking parabola) reaches our "
                   "area on every polygon row: the closed form wins on time "
                   f"({_x(p['speedup_fair'])} at the median), not on the result.")
    lost = [r for r in p["rows"] if not r["area_ok"]]
    if lost:
        out.append("SLSQP found a larger area than ours on " + ", ".join(
            f"q̈ ±{r['a_max']:g}, h = {r['h']}" for r in lost) + ".")
    return out


def _stress_losses(st: dict[str, Any] | None) -> list[str]:
    out: list[str] = []
    if not st:
        return out
    side, alone = _stress_side(st)
    for label, d in (("side by side", side), ("alone", alone)):
        if d and (d["fallback_steps"] or d["infeasible_steps"] or d["violation_steps"]):
            out.append(f"Our MPC on the stress run ({label}): {d['fallback_steps']} "
                       f"fallback, {d['infeasible_steps']} infeasible and "
                       f"{d['violation_steps']} violating steps of {d['steps']}.")
    o = st.get("osqp")
    if o and o["fallback_steps"]:
        out.append(f"The OSQP backend fell back to the braking law on {o['fallback_steps']} "
                   f"of its {o['steps']} stress steps (its joint solves took "
                   f"{o['iterations_median']:g} iterations at the median, "
                   f"{o['iterations_max']} at most): the ratio to OSQP is against solves "
                   "whose answers were not used, not against an OSQP that solves these "
                   "QPs.")
    return out


def _cvxpy_losses(cv: dict[str, Any]) -> list[str]:
    out: list[str] = []
    for scen in ("stress", "exp2"):
        c = cv.get(scen)
        if not c:
            continue
        for name, d in c["cvxpy"].items():
            if d["ratio"] < 1:
                out.append(f"cvxpy + {name} is faster than our step on {scen}: "
                           f"{_t(d['median_s'])} against {_t(c['ours']['median_s'])}.")
            if not d["agrees"] and d["ratio"] < c["speedup"]:
                out.append(f"cvxpy + {name} ({_settings(d['settings'])}) is faster than the "
                           f"baseline we quote on {scen} (ours ÷ it: {_x(d['ratio'])} against "
                           f"{_x(c['speedup'])}), but its first inputs differ from ours by up "
                           f"to {_g(d['max_abs_du'], 2)} rad/s² (more than "
                           f"{cv['agree_tol']:g}), so it is not counted.")
        if c["speedup_screened"] < c["speedup"]:
            out.append(f"Screening makes our step slower against cvxpy on {scen}: "
                       f"{_x(c['speedup_screened'])} with screening on against "
                       f"{_x(c['speedup'])} off (ours {_t(c['ours_screened']['median_s'])} "
                       f"against {_t(c['ours']['median_s'])}).")
    return out


def _daqp_losses(dq: dict[str, Any] | None) -> list[str]:
    out: list[str] = []
    if not dq:
        return out
    slow = {s: v for s, v in dq.get("screen_speedup", {}).items() if v < 1}
    if slow:
        out.append("Screening costs time on " + ", ".join(
            f"{s} (median step {_x(1 / v)} the default's)" for s, v in slow.items())
            + ": it pays only where it spares the solver.")
    chk = dq["worst_case"]["check"]
    if not chk["holds_p99"] or not chk.get("holds_max", True):
        out.append(f"The worst-case bound's check at a cap of {chk['cap']} failed: CPU p99 "
                   f"{_t(chk['p99_s'])}, max {_t(chk['max_s'])}, bound {_t(chk['bound_s'])}.")
    return out


def _profile_losses(prof: dict[str, Any]) -> list[str]:
    if "screen" not in prof or "no_screen" not in prof:
        return []
    a, b = prof["screen"]["step_median_s"], prof["no_screen"]["step_median_s"]
    if a > b:
        return [f"In the step profile, screening on costs {_t(a - b)} per step at the "
                f"median ({_t(a)} against {_t(b)})."]
    return []


def _scaling_losses(sc: dict[str, Any] | None) -> list[str]:
    out: list[str] = []
    if not sc:
        return out
    fb = sum(r["osqp"]["fallback_steps"] for r in sc["rows"] if "osqp" in r)
    steps = sum(r["osqp"]["steps"] for r in sc["rows"] if "osqp" in r)
    if fb:
        out.append(f"In the scaling runs too, the OSQP backend fell back on {fb} of its "
                   f"{steps} steps.")
    s = sc.get("slope", {}).get("daqp")
    if s is not None and s > 1:
        out.append(f"Our step grows faster than linearly with the joints: log–log slope "
                   f"{s:.2f}.")
    return out


def _quality_losses(q: dict[str, Any] | None) -> list[str]:
    out: list[str] = []
    if not q:
        return out
    for name, ex in q["experiments"].items():
        best = min(((v, m, N) for m, by in ex.get("ratio", {}).items()
                    for N, v in by.items()), default=None)
        if best is None:
            continue
        out.append(f"Tracking on {name}: our best joint-1 RMS ({best[1]}, N = {best[2]}) is "
                   f"{_q(best[0])} the full-preview optimum's.")
        nm = min(((v, N) for N, v in ex.get("nmpc_ratio", {}).items()), default=None)
        if nm is not None and nm[0] < best[0]:
            step = ex["nmpc"][nm[1]]["step_median_s"][0]
            out.append(f"The exact NMPC (N = {nm[1]}) tracks joint 1 better on {name}: "
                       f"{_q(nm[0])} the optimum's against our {_q(best[0])}, at "
                       f"{_t(step)} a step.")
    return out


def _onestep_losses(o: dict[str, Any] | None) -> list[str]:
    out: list[str] = []
    if not o:
        return out
    for name, r in o["ratios"].items():
        if r < 1:
            out.append(f"One-step bounds: {name} is slower than the per-joint loop "
                       f"({_t(o['median_s'][name])} against "
                       f"{_t(o['median_s']['loop_admissible_interval'])}).")
    for name, met in o.get("met", {}).items():
        if not met:
            out.append(f"One-step bounds: {name} takes {_t(o['median_s'][name])}, over the "
                       f"target of {_t(o['target_s'])}.")
    return out


def _jerk_losses(j: dict[str, Any] | None) -> list[str]:
    if not j:
        return []
    out: list[str] = []
    vol = j.get("volume")
    if isinstance(vol, list) and vol:
        lo = min(r["volume_ratio"] for r in vol)
        hi = max(r["volume_ratio"] for r in vol)
        out.append(f"The certified jerk polytopes hold {lo:.3f} to {hi:.3f} of the maximal "
                   "set's volume: the viable states outside them are given up.")
    kl, demo = j.get("klimits"), j.get("demo")
    return [*out, *_klimits_losses(kl if isinstance(kl, list) else []),
            *_demo_losses(demo if isinstance(demo, list) else [])]


def _klimits_losses(kl: list[dict[str, Any]]) -> list[str]:
    out: list[str] = []
    for r in kl:
        if r["klimits_wider_frac"] > 0:
            out.append(f"klimits' one-step range is wider than ours on "
                       f"{_pct(r['klimits_wider_frac'])} of the states of {r['case']} "
                       f"(in its adversarial loop, episodes violating a limit: "
                       f"{r['klimits']['violating']} of {r['klimits']['accepted']}).")
        if r["klimits_us_per_call"] < r["ours_us_per_call"]:
            out.append(f"klimits is faster per call than ours on {r['case']}: "
                       f"{_t(r['klimits_us_per_call'] * 1e-6)} against "
                       f"{_t(r['ours_us_per_call'] * 1e-6)}.")
    return out


def _demo_losses(demo: list[dict[str, Any]]) -> list[str]:
    out: list[str] = []
    for ours in demo:
        if ours["variant"] != "jerk-viable":
            continue
        bad = sum(ours["violations"].values())
        if bad:
            out.append(f"In the Panda demo ({ours['scenario']}), the jerk-viable MPC "
                       f"violated a limit {bad} times (over step and joint).")
        for other in demo:
            if (other["scenario"] == ours["scenario"] and other is not ours
                    and not sum(other["violations"].values())
                    and other["rms_error"] < ours["rms_error"]):
                out.append(f"In the Panda demo ({ours['scenario']}), the {other['variant']} "
                           f"MPC tracks better without violating a limit: RMS error "
                           f"{other['rms_error']:.4f} rad against "
                           f"{ours['rms_error']:.4f}.")
    return out
