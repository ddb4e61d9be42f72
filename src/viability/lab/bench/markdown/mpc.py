"""The MPC sections: the stress test, cvxpy, the DAQP backend, the step profile."""

from __future__ import annotations

from typing import Any

from ._format import _g, _pct, _ratio, _settings, _statuses, _stress_side, _t, _table, _x, _yes

_STRESS_ROWS: tuple[tuple[str, str, bool], ...] = (
    ("median step", "median_s", True), ("p99 step", "p99_s", True),
    ("max step", "max_s", True), ("CPU time, median", "cpu_median_s", True),
    ("CPU time, p99", "cpu_p99_s", True), ("CPU time, max", "cpu_max_s", True),
    ("solver's own time, median", "solver_median_s", True),
    ("fallback steps", "fallback_steps", False), ("infeasible steps", "infeasible_steps", False),
    ("steps violating a limit, at or between samples", "violation_steps", False),
    ("worst violation", "max_violation", False),
    ("joint-steps that needed the solver", "solver_joint_fraction", False),
    ("iterations per joint solve, median", "iterations_median", False),
    ("iterations per joint solve, max", "iterations_max", False))


def _stress_cell(d: dict[str, Any] | None, key: str, is_time: bool) -> str:
    if d is None or key not in d:
        return "–"
    v = d[key]
    if is_time:
        return _t(v)
    if key == "solver_joint_fraction":
        return _pct(v)
    if key == "max_violation":
        return _g(v)
    return f"{v:g}" if isinstance(v, float) else str(v)


def _stress(st: dict[str, Any]) -> list[str]:
    sc = st["scenario"]
    side, alone = _stress_side(st)
    osqp = st.get("osqp")
    m = st["side_by_side_steps"]
    rows = [["steps", side["steps"], osqp["steps"] if osqp else "–", "–",
             alone["steps"] if alone else "–"]]
    for label, key, is_time in _STRESS_ROWS:
        ratio = (_x(_ratio(osqp.get(key), side.get(key))) if is_time and osqp else "–")
        rows.append([label, _stress_cell(side, key, is_time), _stress_cell(osqp, key, is_time),
                     ratio, _stress_cell(alone, key, is_time)])
    return ["## MPC stress test: ours (DAQP) vs the OSQP backend", "",
            f"{sc['robot']}, polygons h = {sc['sides']}, horizon N = {sc['horizon']}, "
            f"T = {sc['period_s'] * 1e3:g} ms; each joint's reference jumps every "
            f"{sc['jump_s']:g} s to a target {sc['targets']} (seed {sc['seed']}), "
            f"{sc['plant']}. Both backends ran interleaved step by step for {m} steps, each on "
            f"its own plant; then ours ran alone for {alone['steps'] if alone else m} steps "
            "(nothing else between its steps). The time is that of the whole `step` call.", "",
            *_table(["", "ours, side by side", "OSQP, side by side", "OSQP ÷ ours",
                     "ours alone"], rows, right=(1, 2, 3, 4)), ""]


def _cvxpy(cv: dict[str, Any]) -> list[str]:
    lines = ["## MPC: ours vs cvxpy with Parameters", "",
             "cvxpy holds the same QP (the sparse state-space form), compiled once with "
             "Parameters; on the states of our closed loop, every configuration is handed the "
             "same state and reference window, the calls interleaved. Our time is the whole "
             "step (screening off, the default, and on); cvxpy's is assigning the Parameters "
             "and `solve`. First inputs *agree* when they differ from ours by at most "
             f"{cv['agree_tol']:g} rad/s² on every compared step.", ""]
    for scen, title in (("stress", "the stress scenario"), ("exp2", "experiment 2, h = 4")):
        c = cv.get(scen)
        if not c:
            continue
        ours, scr = c["ours"], c["ours_screened"]
        rows = [[name, f"{d['solver']}, {_settings(d['settings'])}", d["count"],
                 _t(ours["median_s"]), _t(d["median_s"]), _x(d["ratio"]),
                 _t(scr["median_s"]), _x(d["ratio_screened"]), _t(d["p99_s"]),
                 _x(d["p99_ratio"]), _g(d["max_abs_du"], 2), _yes(d["agrees"]),
                 _statuses(d["statuses"]), _t(c["compile_s"].get(name))]
                for name, d in c["cvxpy"].items()]
        base = c["baseline"]
        lines += [f"On {title} ({c['steps']} steps; ours timed on {c['compared_steps']}, each "
                  "cvxpy configuration on the steps counted below):", "",
                  *_table(["cvxpy +", "solver, settings", "steps", "ours", "cvxpy",
                           "cvxpy ÷ ours", "ours, screen on", "cvxpy ÷ ours, screen on",
                           "cvxpy p99", "p99 cvxpy ÷ ours", "max |Δu| [rad/s²]", "agrees",
                           "statuses", "first call (compiles)"], rows,
                          right=(2, 3, 4, 5, 6, 7, 8, 9, 10)), "",
                  (f"Against the fastest configuration that agrees, cvxpy + {base}: "
                   if c["baseline_agrees"] else
                   f"No configuration agrees; against the fastest, cvxpy + {base}: ")
                  + f"{_x(c['speedup'])} (screen on: {_x(c['speedup_screened'])}).", ""]
    return lines


def _daqp(d: dict[str, Any]) -> list[str]:
    rows = []
    for scen, by in d["timing"].items():
        its = d["iterations"].get(scen, {})
        for v, t in by.items():
            it = its.get(v)
            rows.append([scen, v, _t(t["median_s"]), _t(t["p99_s"]), _x(t["median_ratio"]),
                         _x(t["p99_ratio"]),
                         (f"{it['iterations_median']:g} / {it['iterations_p99']:g} / "
                          f"{it['iterations_max']}") if it else "–",
                         t["fallback_steps"]])
    f, w, r = d["fit"], d["worst_case"], d["recommendation"]
    chk = w["check"]
    return ["## MPC: the DAQP backend", "",
            "Variants of our MPC side by side on each scenario (screening on/off, shifted hot "
            "start on/off; the default has neither). The ratio is the variant's time over the "
            "default's, from the same interleaved run: above 1, the variant is slower.", "",
            *_table(["scenario", "variant", "median step", "p99 step", "median ÷ default",
                     "p99 ÷ default", "iterations per joint solve: median / p99 / max",
                     "fallback steps"], rows, right=(2, 3, 4, 5, 7)), "",
            f"One DAQP iteration costs {_t(f['per_iteration_s'])} (least-squares fit over "
            f"{f['solves']:,} solves; {_t(f['fixed_s'])} fixed per solve; the conservative "
            f"cost, the p99 of time over iterations, {_t(f['per_iteration_p99_s'])}). The "
            f"most iterations of any solve: {d['iterations_max']}; the cap this recommends "
            f"(1.5 × that, rounded up to 25): {r['iter_limit']} (shipped: "
            f"{r.get('shipped', '–')}).", "",
            f"Worst-case step in CPU time at the cap of {w['cap']} iterations: at most "
            f"{_t(w['bound_s'])} (the all-fallback step's p99 "
            f"{_t(w['fallback_step']['p99_s'])} + {w['joints']} × ({_t(w['adapter_s'])} "
            f"adapter + {w['cap']} × {_t(w['per_iteration_s'])})); typical "
            f"{_t(w['bound_typical_s'])}. Check with a cap of {chk['cap']}: CPU p99 "
            f"{_t(chk['p99_s'])} and max {_t(chk['max_s'])} against its bound "
            f"{_t(chk['bound_s'])}: the p99 {'holds' if chk['holds_p99'] else '**exceeds it**'}"
            f", the max {'holds' if chk.get('holds_max') else '**exceeds it**'}.", ""]


def _profile(prof: dict[str, Any]) -> list[str]:
    keys = [k for k in ("no_screen", "screen") if k in prof]
    if not keys:
        return []
    stages = list(prof[keys[0]]["stages"])
    head = ["stage"]
    for k in keys:
        label = "screen off" if k == "no_screen" else "screen on"
        head += [f"{label}: median", "share of the mean step"]
    rows = []
    for s in stages:
        row: list[Any] = [s]
        for k in keys:
            st = prof[k]["stages"].get(s)
            row += [_t(st["median_s"]), _pct(st["share"])] if st else ["–", "–"]
        rows.append(row)
    total: list[Any] = ["whole step"]
    for k in keys:
        total += [_t(prof[k]["step_median_s"]), ""]
    rows.append(total)
    steps = prof[keys[0]]["steps"]
    return ["## MPC: where a step's time goes", "",
            f"The default MPC's step replayed stage by stage on {steps} steps of the stress "
            "scenario (the stages sum to one step, plus the timers' cost). The two profiles "
            "ran one after the other, not interleaved: a change of load between them shows "
            "in their difference.", "",
            *_table(head, rows, right=tuple(range(1, len(head)))), ""]


def _mpc(m: dict[str, Any]) -> list[str]:
    lines: list[str] = []
    if m.get("stress"):
        lines += _stress(m["stress"])
    if m.get("cvxpy"):
        lines += _cvxpy(m["cvxpy"])
    if m.get("daqp"):
        lines += _daqp(m["daqp"])
    if m.get("profile"):
        lines += _profile(m["profile"])
    return lines

