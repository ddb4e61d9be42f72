"""The report's prose: every paragraph and phrase of ``report.md``, read from its data.

Each paragraph takes the data ``results.json`` holds (or a part of it) and says what the runs
did: the setting, joint 6 and the runs of joint 1, where our Tables 1–2 differ from the
paper's, the polygons the MPC used, the choice of f and the sensitivity re-runs. No number is
written here that the data does not hold. :mod:`.markdown` lays them out as the page.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from viability.lab.paper.experiments import (
    EXCEED_TOL,
    NEVER_TOL,
    accel_fraction_windows,
    reference_exit,
)
from viability.lab.paper.report.captions import _and, _exit_sentence
from viability.lab.paper.report.figures import JOINTS
from viability.paper import ur10_limits

#: Two RMS errors within this fraction of the larger one "track alike".
_ALIKE = 0.25
#: A joint "settles" when it ends within EXCEED_TOL [rad] of its target and slower than this
#: [rad/s].
_SETTLED_V = 1e-2
#: The QP solvers the report can describe, by backend name.
_SOLVERS = {"daqp": "DAQP (dual active set, hot-started, vectors updated each step)",
            "osqp": "OSQP (ADMM)"}


def _fmt_m(x: float) -> str:
    return "0" if x == 0 else f"{1e3 * x:.3f}"


def _range(w: tuple[float, float]) -> str:
    return f"{w[0]:g} ≤ f ≤ {w[1]:g}" if w[0] != w[1] else f"f = {w[0]:g}"


def _window_of(f: float, windows: list[tuple[float, float]]) -> str:
    for lo, hi in windows:
        if lo - 1e-9 <= f <= hi + 1e-9:
            return f"in the window {lo:g}–{hi:g}"
    return "outside the windows"


def _tables_paragraph(tables: list[dict[str, Any]]) -> str:
    """Where our Tables 1–2 differ from the paper's (by more than 5e-5), and why."""
    parts, larger = [], True
    for num, tab in enumerate(tables, start=1):
        cols = [c for c in tab["diff"] if abs(tab["diff"][c]) > 5e-5]
        larger = larger and all(tab["diff"][c] > 0 for c in cols)
        if cols:
            parts.append(f"Table {num} at h = {', '.join(cols)}")
    if not parts:
        return "Ours match the paper to ±5e-5 everywhere."
    repeats = [f"the h = {a} value at h = {b}" for tab in tables
               for a, b in zip(list(tab["paper"])[1:-2], list(tab["paper"])[2:-1], strict=True)
               if tab["paper"][a] == tab["paper"][b]]
    why = (" Our polygons are the global optimum of Eq. 23 in closed form, so the paper's "
           "multi-start search stopped at local optima there"
           + (f" (its tables repeat {' and '.join(repeats)})" if repeats else "") + ".")
    return (f"Ours match the paper to ±5e-5 except {' and '.join(parts)}, where ours are "
            + ("larger." + why if larger else "different."))


def _polygons_paragraph(rows: list[dict[str, Any]], period: float, kind: str = "sampled"
                        ) -> str:
    """Which polygons the runs used, and what the certifier says of the paper's.

    Args:
        rows: :func:`_certification` rows (the paper's continuous-time sets).
        period: Sampling period [s].
        kind: ``polygon_kind`` of the polygon runs (``sampled`` or ``continuous``).
    """
    ok = sum(r["viable_at_T"] for r in rows)
    loss = max((r["area_loss_sampled"] for r in rows if "area_loss_sampled" in r), default=0.0)
    cost = ("returns the same polygons" if loss == 0 else
            f"loses at most {100 * loss:.3g} % of their area")
    used = {"sampled": "`sampled_polygon`, the largest polygon certified for the sampled "
                       f"system at T = {period * 1e3:g} ms",
            "continuous": "the paper's continuous-time optimal polygons"}.get(kind, kind)
    return (f"The h = 3 and h = 4 runs use {used}. Of the paper's continuous-time sets (Eq. 8 "
            f"and the optimal polygons, below), the certifier finds {ok} of the {len(rows)} "
            f"viable for the sampled system at T = {period * 1e3:g} ms, and `sampled_polygon` "
            f"{cost}.")


def _f_paragraph(data: dict[str, Any]) -> str:
    scan, f = data["accel_fraction_scan"], data["settings"]["f"]
    windows = [(float(a), float(b)) for a, b in data["f_windows"]]
    step = round(scan[1]["f"] - scan[0]["f"], 6) if len(scan) > 1 else 0.0
    j6 = accel_fraction_windows(scan, "exp1_j6_outside_maximal")
    j3 = accel_fraction_windows(scan, "exp2_j3_between_eq7_eq8")
    both = accel_fraction_windows([{"f": r["f"], "j": r["all"] and r["exp1_j6_outside_maximal"]}
                                   for r in scan], "j")
    with_rest = ("never together with joint 1's statements" if not both else
                 "together with joint 1's statements for " + " and ".join(_range(w)
                                                                         for w in both))
    return ("The paper does not give the trapezoid's acceleration fraction f. We fixed it from "
            "the paper's statements about the reference itself (not from closed-loop results): "
            "in experiment 2 joint 1's reference lies between Eq. 7 and Eq. 8 and inside h = 4 "
            "but not h = 3; in experiment 1 it leaves the maximal set. On the scan below (f from "
            f"{scan[0]['f']:g} to {scan[-1]['f']:g}, step {step:g}) both hold only for "
            + (" and ".join(_range(w) for w in windows) or "no f")
            + f". We use f = {f:g} ({_window_of(f, windows)}). Joint 6 leaves the maximal set in "
            "experiment 1 only for " + (" and ".join(_range(w) for w in j6) or "no f")
            + f", {with_rest}; joint 3 lies between Eq. 7 and Eq. 8 for "
            + (" and ".join(_range(w) for w in j3) or "no f") + ".")


def _sensitivity_paragraph(data: dict[str, Any]) -> str:
    """What the closed-loop claims give at each f, with the numbers behind the failures."""
    windows = [(float(a), float(b)) for a, b in data["f_windows"]]
    ids = [c["id"] for c in data["claims"] if c["kind"] == "claim"]
    rows = {}
    for f, row in [(data["settings"]["f"], data["main_run"]), *data["sensitivity"]["f"].items()]:
        rows[float(f)] = ([i for i in ids if not row["claims"][i]], row["exp1_none_peak_q_j1"])
    q_max = float(ur10_limits().q_max[0])
    out = []
    for f in sorted(rows):
        fails, peak_q = rows[f]
        ex = reference_exit(f)
        verdict = ("every closed-loop claim holds" if not fails else
                   f"{', '.join(fails)} fail{'s' if len(fails) == 1 else ''}")
        gap = 1e3 * abs(peak_q - q_max)
        out.append(f"- f = {f:g} ({_window_of(f, windows)}): {verdict}; experiment 1's reference "
                   f"peaks at {ex['peak_velocity']:.4f} rad/s (cap {ex['velocity_cap']:g}) and "
                   f"the unbounded MPC reaches {peak_q:.4f} rad, {gap:.1f} mrad "
                   f"{'past' if peak_q > q_max else 'short of'} q_max.")
    for f, row in data["sensitivity"]["f"].items():
        if row["exp2_ref_inside_h3_j1"]:
            rms = row["exp2_rms_j1"]
            h3, h4 = 1e3 * rms["h3"], 1e3 * rms["h4"]
            alike = abs(h3 - h4) <= _ALIKE * max(h3, h4)
            out.append(f"- At f = {f} the h = 3 polygon already contains experiment 2's reference "
                       "of joint 1" + (", so h = 3 and h = 4 track alike" if alike else "")
                       + f" (RMS {h3:.3f} mrad with h = 3, {h4:.3f} mrad with h = 4).")
    return "\n".join(out)


def _lag_gap(lags: dict[str, dict[str, Any]]) -> str:
    """How far the measured position strays from the MPC's with each joint lag."""
    gaps = [f"{1e3 * row['max_measured_minus_mpc']:.3f} mrad with τ = {lag} s"
            for lag, row in lags.items() if "max_measured_minus_mpc" in row]
    return ("the measured position then differs from the MPC's by up to " + _and(gaps)
            if gaps else "the measured position then differs from the MPC's")


def _lag_paragraph(lags: dict[str, dict[str, Any]]) -> str:
    out = []
    for lag, row in lags.items():
        h3, h4 = (1e3 * row["exp2_rms_j1"][k] for k in ("h3", "h4"))
        viol = row["max_violation_viable_modes"]
        out.append(f"With τ = {lag} s the measured RMS error of joint 1 in experiment 2 is "
                   f"{h3:.3f} mrad with h = 3 and {h4:.3f} mrad with h = 4"
                   + (": with the lag, h = 4 no longer tracks better than h = 3"
                      if h4 >= h3 else "") + "; the measured position "
                   + ("never exceeds a limit" if viol <= NEVER_TOL else
                      f"exceeds a limit by up to {1e3 * viol:.3f} mrad")
                   + " in the viable modes (Eq. 8, h = 3, h = 4).")
    return " ".join(out)


def _sci(x: float) -> str:
    """``x`` to two significant digits, exponents unpadded (``1e-9``, not ``1e-09``)."""
    return f"{x:.2g}".replace("e-0", "e-").replace("e+0", "e+")


def _pm(lo: Sequence[float], hi: Sequence[float], unit: str) -> str:
    """``"±3 rad"``, ``"±(2, 2, 3) rad/s"`` or ``"[-1, 2] rad"`` per joint, from the limits."""
    if all(a == -b for a, b in zip(lo, hi, strict=True)):
        if len(set(hi)) == 1:
            return f"±{hi[0]:g} {unit}"
        return f"±({', '.join(f'{x:g}' for x in hi)}) {unit}"
    return ", ".join(f"[{a:g}, {b:g}]" for a, b in zip(lo, hi, strict=True)) + f" {unit}"


def _setting_lines(data: dict[str, Any]) -> list[str]:
    """The 'Setting' section's bullets, from the settings and the runs' data."""
    s, runs = data["settings"], [m for b in data["experiments"].values()
                                 for m in b["runs"].values()]
    lim = s["limits"]
    n = len(lim["q_max"])
    steps, solves = sum(m["steps"] for m in runs), sum(m["joint_solves"] for m in runs)
    solved = (f"every joint's QP went to the solver at every step ({steps} steps × {n} joints)"
              if solves == n * steps else
              f"{solves} of the {n * steps} joint QPs of the {steps} steps went to the solver")
    screen = "on" if s["screen"] else "off"
    diff = data["main_run"]["max_measured_minus_mpc"]
    lag = s["lag"]
    track = ("ideal velocity tracking (joint lag 0"
             + ("" if data["quick"] else "; other lags in 'Sensitivity'") + ")" if lag == 0 else
             f"a first-order lag τ = {lag:g} s in the velocity tracking")
    meas = (f"the measured positions equal the MPC's (largest difference {_sci(diff)} rad), so the "
            "measured curves lie on the MPC ones" if diff <= NEVER_TOL else
            f"the measured positions differ from the MPC's by up to {1e3 * diff:.3f} mrad")
    return [
        f"- MPC of Eq. 34: double integrator per joint, T = {s['period'] * 1e3:g} ms, "
        f"N = {s['horizon']}, λ = {_sci(s['lam'])}, velocity and acceleration bounds; condensed "
        f"QP per joint (the {s['horizon']} accelerations) built once, solved by "
        f"{_SOLVERS.get(s['solver'], s['solver'])}; the first input bounded by its exact "
        "admissible interval (position between samples included), every plan checked at "
        f"{_sci(s['plan_tol'])}, the set rows and limits given the round-off allowance of the "
        f"certificate (ε_q = {s['allowance_q'] * 1e9:.2g} nrad for joint 1). Screening (no "
        "solver call for a joint whose unconstrained minimiser meets every row) was "
        f"{screen}: {solved}.",
        f"- UR10 limits of Eqs. 31–32: Q {_pm(lim['q_min'], lim['q_max'], 'rad')}, "
        f"Q̇ {_pm(lim['v_min'], lim['v_max'], 'rad/s')}, "
        f"Q̈ {_pm(lim['a_min'], lim['a_max'], 'rad/s²')}.",
        f"- Reference of Eq. 33 from Q_start = ({', '.join(f'{x:g}' for x in s['q_start'])}) "
        f"to Q_end = ({', '.join(f'{x:g}' for x in s['q_end'])}) rad, trapezoidal timing law "
        f"with acceleration phase f = {s['f']} · t_end (see 'Choice of f').",
        f"- Low-level loop: q̇_cmd = q̇_mpc + {s['kp']:g} (q_mpc − q_meas), continuous time, "
        f"{track}. The MPC predicts from its own state, as in the paper; {meas}.",
        f"- Each run lasts t_end + {s['settle']:g} s. 'Exceeds' means by more than "
        f"{EXCEED_TOL:g} rad, 'never exceeds' by at most {_sci(NEVER_TOL)} rad (measured).",
    ]


def _end_phrase(joint: int, m: dict[str, Any], start: float, target: float) -> str:
    """Where joint ``joint`` (0-based) of the run with metrics ``m`` ends, against ``target``."""
    q, v = m["final_position_per_joint"][joint], m["final_velocity_per_joint"][joint]
    t, gap = m["duration_s"], q - target
    if abs(gap) <= EXCEED_TOL and abs(v) <= _SETTLED_V:
        return (f"joint {joint + 1} settles on Q_end = {target:g} rad ({q:.4f} rad at "
                f"t = {t:.3f} s)")
    side = "short of" if (gap < 0) == (target >= start) else "past"
    moving = f", still moving at {v:.3f} rad/s" if abs(v) > _SETTLED_V else ""
    return (f"joint {joint + 1} ends the run (t = {t:.3f} s) at {q:.4f} rad, "
            f"{1e3 * abs(gap):.1f} mrad {side} Q_end = {target:g} rad{moving}")


def _beyond(v: float, q_max: float) -> str:
    """``"within q_max = 3 rad"`` or ``"88.000 mrad past q_max = 3 rad"`` for violation ``v``."""
    return (f"within q_max = {q_max:g} rad" if v <= NEVER_TOL else
            f"{1e3 * v:.3f} mrad past q_max = {q_max:g} rad")


def _runs_paragraph(data: dict[str, Any]) -> str:
    """What the runs of joint 1 (and joint 6 with Eq. 8) did, from ``results.json``'s data."""
    s = data["settings"]
    e1, e2 = data["experiments"]["exp1"]["runs"], data["experiments"]["exp2"]["runs"]
    q_max, target = s["limits"]["q_max"][0], s["q_end"][0]
    none, box, eq8 = e1["none"], e1["box"], e1["eq8"]
    peak = none["max_position_per_joint"][0]
    out = [f"In experiment 1 joint 1's reference ends at Q_end = {target:g} rad; the unbounded "
           f"MPC {'overshoots it to' if peak > target + EXCEED_TOL else 'reaches'} "
           f"{peak:.4f} rad, {_beyond(none['max_violation_per_joint'][0], q_max)}"]
    vb = box["max_violation_per_joint"][0]
    if box["infeasible_steps"]:
        out.append(f"the box MPC's QP becomes infeasible at t = "
                   f"{box['first_infeasible_time_s']:.3f} s and it falls back to braking for "
                   f"{box['fallback_steps']} steps, reaching "
                   f"{box['max_position_per_joint'][0]:.4f} rad, {_beyond(vb, q_max)}")
    else:
        out.append(f"the box MPC's QP stays feasible, reaching "
                   f"{box['max_position_per_joint'][0]:.4f} rad, {_beyond(vb, q_max)}")
    v8 = eq8["max_violation"]
    safe = ("never exceeds a limit" if v8 <= NEVER_TOL else
            f"exceeds a limit by up to {1e3 * v8:.3f} mrad")
    ends = [_end_phrase(j, eq8, s["q_start"][j], s["q_end"][j]) for j in (0, 5)]
    out.append(f"the Eq. 8 MPC {safe} ({eq8['infeasible_steps']} infeasible steps): "
               + " and ".join(ends))
    exp1 = "; ".join(out) + "."
    labels = {"eq8": "the Eq. 8 set", "h3": "the h = 3 polygon", "h4": "the h = 4 polygon"}
    parts = []
    for k, label in labels.items():
        x = e2[k]["reference_exit_position_per_joint"][0]
        parts.append(f"stays inside {label}" if x is None else
                     f"leaves {label} at q = {x:.3f} rad ({q_max - x:.3f} rad before q_max)")
    rms = {k: 1e3 * e2[k]["rms_tracking_error"][0] for k in labels}
    exp2 = (f"In experiment 2 joint 1's reference {_and(parts)}; the measured RMS tracking "
            f"error of joint 1 is {rms['eq8']:.3f} mrad with Eq. 8, {rms['h3']:.3f} mrad with "
            f"h = 3 and {rms['h4']:.3f} mrad with h = 4.")
    return f"{exp1} {exp2}"


def _joint6_paragraph(data: dict[str, Any]) -> str:
    """Joint 6 without position bounds, joint 3's reference and the joints drawn."""
    s, j = data["settings"], 5
    m = data["experiments"]["exp1"]["runs"]["none"]
    v, q_end = m["max_violation_per_joint"][j], s["q_end"][j]
    verdict = ("does not exceed its limit" if v <= NEVER_TOL else
               f"exceeds its limit by {1e3 * v:.3f} mrad")
    ref = ("stays inside the maximal set, so the MPC can brake in time"
           if m["reference_inside_maximal"][j] else "leaves the maximal set")
    j3_any = any(r["exp2_j3_between_eq7_eq8"] for r in data["accel_fraction_scan"])
    return (f"Joint 6 {verdict} without position bounds: its reference ends at {q_end:g} rad and "
            f"{ref}; the unbounded MPC peaks at {m['max_position_per_joint'][j]:.4f} rad "
            f"(q_max = {s['limits']['q_max'][j]:g} rad) and ends at "
            f"{m['final_position_per_joint'][j]:.4f} rad. The paper's Figs. 7b–10b show joint 3 "
            "in their captions but the text speaks of joint 6; joint 3's reference "
            f"({s['q_start'][2]:g} → {s['q_end'][2]:g} rad) "
            + ("lies between Eq. 7 and Eq. 8 for some f of the scan" if j3_any else
               "never comes between Eq. 7 and Eq. 8 for any f of the scan")
            + f". We draw joints {_and([i + 1 for i in JOINTS])}. "
            + _exit_sentence(data["reference_exit"]))
