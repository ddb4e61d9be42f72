"""The performance page: a results file of ``viability bench`` rendered as Markdown.

:func:`render_markdown` is a pure function of the result (no clock, no machine, no file): the
page is regenerable byte for byte from the JSON (``viability bench --markdown RESULTS.json
--out PAGE.md``). It opens with the run (its command, start and end in UTC, quick or full),
the machine (CPU, logical cores, platform, Python, library versions, BLAS threads) and the
load average at start and end, then gives one section per part the result holds, in run order
(a part that did not run is left out; one that failed shows its message):

* ``polygon``: the closed form against SLSQP on Eq. 23;
* ``mpc``: the stress test against the OSQP backend, ours against cvxpy with Parameters,
  DAQP's variants, iterations and worst case, the step profile;
* ``scaling``: step time against the number of joints, against OSQP;
* ``quality``: tracking RMS against the full-preview optimum and the exact NMPC;
* ``onestep``: the one-step robot bounds against a per-joint loop;
* ``jerk``: jerk-limited joints (volume, Ruckig, klimits, the Panda demo);

then the targets met or missed, and *Where we lose*: statements computed from the numbers of
the result only (a baseline that is faster or more accurate, fallbacks, the cost of screening,
the load), each present only when the numbers say so. Each row shows ours, the baseline and
their ratio from the same run; times are wall-clock medians unless a column says otherwise.
"""

from __future__ import annotations

import datetime
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["render_markdown"]

_Part = Callable[[dict[str, Any]], list[str]]

#: Library keys of the machine block, in the order shown.
_LIBS: tuple[str, ...] = ("numpy", "scipy", "daqp", "osqp", "clarabel", "cvxpy", "casadi")


# ---------------------------------------------------------------------------- formatting


def _t(s: float | None) -> str:
    """A duration [s] in µs, ms or s, three to four significant digits ('–' for None)."""
    if s is None:
        return "–"
    a = abs(s)
    if a < 1e-3:
        return f"{s * 1e6:,.1f} µs"
    if a < 1.0:
        return f"{s * 1e3:,.2f} ms"
    return f"{s:,.2f} s"


def _x(r: float | None) -> str:
    """A ratio: ``6,868×``, ``13.5×``, ``1.07×`` ('–' for None)."""
    if r is None:
        return "–"
    if abs(r) >= 100:
        return f"{r:,.0f}×"
    if abs(r) >= 10:
        return f"{r:.1f}×"
    return f"{r:.2f}×"


def _q(r: float | None) -> str:
    """A tracking ratio (RMS over the ceiling's): three decimals below 10, ``1.003×``."""
    return _x(r) if r is None or abs(r) >= 10 else f"{r:.3f}×"


def _g(v: float | None, digits: int = 3) -> str:
    """A number to ``digits`` significant digits ('–' for None)."""
    return "–" if v is None else f"{v:.{digits}g}"


def _pct(v: float | None) -> str:
    return "–" if v is None else f"{100 * v:.0f} %"


def _ratio(num: float | None, den: float | None) -> float | None:
    return None if num is None or den is None or den == 0 else num / den


def _yes(v: Any) -> str:
    return "yes" if v else "**no**"


def _cell(v: Any) -> str:
    return str(v).replace("|", "\\|").replace("\n", " ")


def _table(head: Sequence[str], rows: Sequence[Sequence[Any]],
           right: Sequence[int] = ()) -> list[str]:
    """A Markdown table; columns in ``right`` are right-aligned."""
    sep = ["---:" if i in right else "---" for i in range(len(head))]
    return ["| " + " | ".join(_cell(h) for h in head) + " |", "| " + " | ".join(sep) + " |",
            *["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]]


def _load(la: Sequence[float] | None) -> str:
    return "not available" if not la else " / ".join(f"{v:.2f}" for v in la)


def _duration(start: str | None, end: str | None) -> str | None:
    """``"24 min 10 s"`` between two ISO 8601 date-times (None if either is missing)."""
    if not start or not end:
        return None
    try:
        s = (datetime.datetime.fromisoformat(end)
             - datetime.datetime.fromisoformat(start)).total_seconds()
    except ValueError:
        return None
    m, sec = divmod(round(s), 60)
    h, m = divmod(m, 60)
    return (f"{h} h {m} min {sec} s" if h else f"{m} min {sec} s" if m else f"{sec} s")


def _utc(iso: str | None) -> str:
    """``2026-12-21T19:22:39+00:00`` -> ``2026-12-21 19:22:39 UTC``."""
    if not iso:
        return "not recorded"
    try:
        d = datetime.datetime.fromisoformat(iso)
    except ValueError:
        return iso
    if d.utcoffset() == datetime.timedelta(0):
        return d.strftime("%Y-%m-%d %H:%M:%S UTC")
    return iso


def _settings(d: dict[str, Any]) -> str:
    return ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}"
                     for k, v in d.items()) or "defaults"


def _statuses(d: dict[str, int]) -> str:
    return ", ".join(f"{k} {v}" for k, v in d.items())


def _mrad(v: float | None) -> str:
    """Radians in mrad, four significant digits."""
    return "–" if v is None else f"{v * 1e3:.4g}"


# ---------------------------------------------------------------------------- header


def _header(res: dict[str, Any]) -> list[str]:
    m = res["machine"]
    opts = m.get("options") or {}
    quick = bool(opts.get("quick", res.get("quick", False)))
    cmd = m.get("command")
    took = _duration(m.get("started_utc"), m.get("ended_utc"))
    lines = ["# Performance", "",
             "<!-- Generated by `viability bench --markdown RESULTS.json` from a results file "
             "of `viability bench`; rerun it rather than edit this page. -->", "",
             "Every figure on this page comes from one run of `viability bench`, written to a "
             "results file and rendered by `viability bench --markdown`. Each row shows ours, "
             "the baseline and their ratio, measured in that run on the machine below. Times "
             "are wall-clock medians unless a column says otherwise; a ratio *baseline ÷ ours* "
             "above 1 means ours is faster.", ""]
    lines.append("The run: `" + (" ".join(cmd) if cmd else "viability bench") + "`"
                 + ("" if cmd else " (the exact command was not recorded)") + ", "
                 + ("a **smoke run** (the test suite's sizes, the smallest: its figures "
                    "rest on a few samples each)" if opts.get("sizes") == "smoke"
                    else "a **quick run** (`--quick`: fewer steps and repeats than the full "
                    "run, so the tails, p99 and max, rest on fewer samples)" if quick
                    else "a full run") + ".")
    if opts.get("only"):
        lines.append("Only the parts " + ", ".join(f"`{p}`" for p in opts["only"])
                     + " were asked for.")
    lines += ["", *_table(["", "this run"], [
        ["started", _utc(m.get("started_utc"))],
        ["ended", _utc(m.get("ended_utc")) + (f" ({took})" if took else "")],
        ["CPU", m.get("cpu", "unknown")],
        ["logical cores", m.get("cores", "unknown")],
        ["platform", m.get("platform", "unknown")],
        ["Python", m.get("python", "unknown")],
        ["libraries", ", ".join(f"{p} {m[p]}" for p in _LIBS if m.get(p)) or "not recorded"],
        ["viability", m.get("viability") or "not recorded"],
        ["BLAS threads while measuring", _blas(m)],
        ["load average (1 / 5 / 15 min) at start", _load(m.get("load_average"))],
        ["load average (1 / 5 / 15 min) at end", _load(m.get("load_average_end"))],
    ]), ""]
    note = _load_note(res)
    if note:
        lines += [note, ""]
    return lines


def _blas(m: dict[str, Any]) -> str:
    now, before = m.get("blas_threads") or {}, m.get("blas_threads_default") or {}
    if not now:
        return "not recorded"
    vals = sorted(set(now.values()))
    old = sorted(set(before.values()))
    return (", ".join(str(v) for v in vals)
            + (f" (default {', '.join(str(v) for v in old)})" if old and old != vals else ""))


def _load_note(res: dict[str, Any]) -> str | None:
    """What the load and the machine's own jitter say about every time on the page."""
    m = res["machine"]
    cores = m.get("cores")
    ones = [la[0] for la in (m.get("load_average"), m.get("load_average_end")) if la]
    parts = []
    if cores and ones and max(ones) >= 0.5 * cores:
        parts.append(f"The 1-minute load average was {max(ones):.2f} at its highest reading "
                     f"(start or end) on {cores} logical cores: other work shared the machine, "
                     "and every time below includes its interference.")
    jit = (res.get("mpc") or {}).get("stress", {}).get("machine_jitter")
    if jit:
        parts.append(f"The machine's own jitter, measured in this run: identical numpy work of "
                     f"{_t(jit['median_s'])} at the median took {_t(jit['p99_s'])} at the p99 "
                     f"({_x(jit['p99_over_median'])} the median) and {_t(jit['max_s'])} at "
                     "the max.")
    return " ".join(parts) or None


# ---------------------------------------------------------------------------- parts


def _polygon(p: dict[str, Any]) -> list[str]:
    base, fair = p["baseline"], p.get("fair_baseline", {})
    starts = base["starts"]
    rows = p["rows"]
    hits = any("slsqp_hits" in r for r in rows)
    printed = any("slsqp_paper_ratio" in r for r in rows)
    head = ["q̈ max [rad/s²]", "h", "ours, one bound", f"SLSQP, {starts} starts", "ratio",
            "SLSQP, one good start", "ratio", "area ratio: ours", f"{starts} starts",
            "one start", "ours ≥ SLSQP"]
    if printed:
        head.append("area, Eq. 23 as printed")
    if hits:
        head.append(f"single starts reaching ours (of {starts})")
    body = []
    for r in rows:
        row = [f"{r['a_max']:g}", r["h"], _t(r["chain_s"]), _t(r["slsqp_s"]), _x(r["speedup"]),
               _t(r["fair_s"]), _x(r["speedup_fair"]), f"{r['ours_ratio']:.4f}",
               f"{r['slsqp_ratio']:.4f}", f"{r['fair_ratio']:.4f}", _yes(r["area_ok"])]
        if printed:
            row.append(f"{r['slsqp_paper_ratio']:.4f}" if "slsqp_paper_ratio" in r else "–")
        if hits:
            row.append(r.get("slsqp_hits", "–"))
        body.append(row)
    lines = ["## Optimal polygon: closed form vs SLSQP on Eq. 23", "",
             f"{p['case']}. Ours: the closed-form braking chain of one bound "
             "(`optimal_chain`, its shape cache cleared before every call). Baselines: "
             f"{base['method']} ({starts} starts, the paper's method; median of "
             f"{base.get('repeats', 1)} timed runs), and "
             f"{fair.get('method', 'SLSQP from one start')} (median of "
             f"{fair.get('repeats', 1)}). Area ratio: the polygon's area over the "
             "maximal set's (`quarter_area_ratio`).", "",
             *_table(head, body, right=tuple(range(2, len(head)))), "",
             f"Median ratio over the rows: {_x(p['speedup'])} against {starts} starts, "
             f"{_x(p['speedup_fair'])} against one good start; the whole polygon (both bounds "
             f"and the half-planes) against {starts}-start SLSQP of one bound: "
             f"{_x(p.get('speedup_polygon'))}. Ours has at least SLSQP's area on every row: "
             f"{_yes(p['area_ok'])}; the one-start baseline reaches our area on every row: "
             f"{_yes(p['fair_optimal'])}.", ""]
    large = p.get("large_h") or []
    if large:
        lines += ["Large h (ours only; no baseline was run):", "", *_table(
            ["h", "one bound", "whole polygon", "area ratio"],
            [[r["h"], _t(r["chain_s"]), _t(r["polygon_s"]), f"{r['ours_ratio']:.4f}"]
             for r in large], right=(0, 1, 2, 3)), ""]
    b = p.get("batch")
    if b:
        lines += [f"Batch of {b['joints']:,} random joints, h = {b['sides']} (total time of one "
                  "run, median of 3, per joint):", "", *_table(
                      ["ours: `polygon_arrays`, one call", "a loop of `optimal_polygon`",
                       "loop ÷ ours", "a loop of `optimal_chain`, per bound"],
                      [[_t(b["per_joint_s"]), _t(b["loop_per_joint_s"]),
                        _x(b["loop_over_arrays"]), _t(b["chain_per_bound_s"])]],
                      right=(0, 1, 2, 3)), ""]
    return lines


def _stress_side(st: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """(ours side by side, ours alone) of a stress or scaling row."""
    side = st.get("daqp_side_by_side", st["daqp"])
    alone = st.get("daqp_alone")
    return side, alone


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


def _scaling(s: dict[str, Any]) -> list[str]:
    rows = []
    for r in s["rows"]:
        side, alone = _stress_side(r)
        o = r.get("osqp")
        rows.append([r["n"], _t(side["median_s"]), _t(o["median_s"]) if o else "–",
                     _x(_ratio(o["median_s"], side["median_s"])) if o else "–",
                     r["side_by_side_steps"],
                     _t(alone["median_s"]) if alone else "–", _t(alone["p99_s"]) if alone else "–",
                     _t(alone["cpu_p99_s"]) if alone else "–", alone["steps"] if alone else "–",
                     _pct(side["solver_joint_fraction"])])
    slope = ", ".join(f"{'ours' if b == 'daqp' else b.upper() if b == 'osqp' else b} "
                      f"{v:.2f}" for b, v in s.get("slope", {}).items())
    return ["## Scaling with the number of joints", "",
            "The UR10's joints replicated n / 6 times on the stress scenario with every "
            "target beyond a limit, so that the joints are constrained (the last column: the "
            "share of joint-steps that needed the solver). Ours and OSQP side by side for the "
            f"steps given, then ours alone for {s['steps']} steps.", "",
            *_table(["n", "ours, side by side", "OSQP, side by side", "OSQP ÷ ours",
                     "side-by-side steps", "ours alone: median", "p99", "CPU p99", "steps",
                     "joint-steps that needed the solver"], rows, right=tuple(range(10))),
            "", *([f"Log–log slope of the median step against n (1 is linear): {slope}.", ""]
                  if slope else [])]


def _quality(q: dict[str, Any]) -> list[str]:
    lines = ["## Tracking quality", "",
             "Tracking RMS of joint 1 against the full-preview optimum: one QP per joint over "
             f"the whole run, position checked at {q['subsamples']} instants per period "
             f"({q['solver']}), the lower bound of any causal controller's RMS (the *ceiling*). "
             "Ratio: RMS ÷ the ceiling's (1 is the best possible; above 1, worse).", ""]
    for name, ex in q["experiments"].items():
        c = ex["ceiling"]
        joints = c.get("joints", [])
        if 1 not in joints and "ceiling_rms_joint1" not in ex:
            continue
        c1 = ex.get("ceiling_rms_joint1", c["rms"][joints.index(1)] if 1 in joints else None)
        rows: list[list[Any]] = []
        for mode, by in ex.get("ours", {}).items():
            for N, d in by.items():
                rows.append([f"ours, {mode}", N, _mrad(d["rms"][0]), _mrad(c1),
                             _q(_ratio(d["rms"][0], c1)), d["fallback_steps"],
                             d["infeasible_steps"], _g(d["max_violation"]), "–"])
        for N, d in ex.get("nmpc", {}).items():
            if 1 in d.get("joints", []):
                k = d["joints"].index(1)
                rms, step = d["rms"][k], d["step_median_s"][k]
            elif N in ex.get("nmpc_ratio", {}):  # a file without the NMPC's joints
                rms, step = ex["nmpc_ratio"][N] * c1, None
            else:
                continue
            rows.append(["exact NMPC", N, _mrad(rms), _mrad(c1), _q(_ratio(rms, c1)), "–",
                         "–", "–", _t(step)])
        lines += [f"Experiment {name.removeprefix('exp')} (ceiling RMS of joint 1: "
                  f"{_mrad(c1)} mrad):", "",
                  *_table(["controller", "N", "RMS [mrad]", "ceiling [mrad]", "÷ ceiling",
                           "fallback steps", "infeasible steps", "worst violation",
                           "step, median"], rows, right=(1, 2, 3, 4, 5, 6, 7, 8)), ""]
    return lines


def _onestep(o: dict[str, Any]) -> list[str]:
    base = o["median_s"]["loop_admissible_interval"]
    rows = [[name, _t(t), _t(base), "baseline" if name == "loop_admissible_interval"
             else _x(o["ratios"].get(name)),
             ("met" if o["met"][name] else "**missed**") if name in o.get("met", {}) else ""]
            for name, t in o["median_s"].items()]
    return ["## One-step robot bounds", "",
            f"{o['robot']}: {o['joints']} joints, h = {o['sides']}, T = "
            f"{o['period'] * 1e3:g} ms, on {o['states']} states inside the certified sets; "
            f"median over {o['rounds']} interleaved rounds of the mean of "
            f"{o['calls_per_round']} calls. Baseline: `admissible_interval` called once per "
            "joint.", "",
            *_table(["candidate", "per call", "baseline per call", "baseline ÷ this",
                     f"target {_t(o['target_s'])}"], rows, right=(1, 2, 3)), "",
            f"`acceleration_box` agrees with the per-joint loop on {o['checked']} states.", ""]


def _jerk(j: dict[str, Any]) -> list[str]:
    lines = ["## Jerk-limited joints", ""]
    vol = j.get("volume")
    if isinstance(vol, list) and vol:
        lines += ["Certified polytopes by family member (sides, rings): volume over the "
                  "maximal set's (1 would be all of it).", "", *_table(
                      ["case", "sides", "rings", "facets per bound", "rows", "volume ratio",
                       "certified", "build", "certify"],
                      [[r["case"], r["sides"], r["rings"], r["facets_per_bound"], r["rows"],
                        f"{r['volume_ratio']:.4f}", _yes(r["certified"]), _t(r["build_s"]),
                        _t(r["certify_s"])] for r in vol], right=(1, 2, 3, 4, 5, 7, 8)), ""]
    rk = j.get("ruckig")
    if isinstance(rk, list) and rk:
        lines += ["Our closed-form stop to rest against Ruckig's time-optimal one on random "
                  "states (Ruckig with a symmetric jerk limit); our peak bound D+ timed "
                  "against Ruckig per state.", "", *_table(
                      ["case", "states", "max Δduration [s]", "max Δdistance [rad]",
                       "Ruckig peak − D+ [rad]", "Ruckig per state", "ours (D+) per state",
                       "Ruckig ÷ ours"],
                      [[r["case"], r["states"], f"{r['max_dt_s']:.1e}", f"{r['max_dq_rad']:.1e}",
                        f"{r['peak_gap_min_rad']:.1e} … {r['peak_gap_max_rad']:.1e}",
                        _t(r["ruckig_us"] * 1e-6), _t(r["peak_gain_us"] * 1e-6),
                        _x(_ratio(r["ruckig_us"], r["peak_gain_us"]))] for r in rk],
                      right=(1, 2, 3, 5, 6, 7)), ""]
    elif isinstance(rk, dict) and "error" in rk:
        lines += [f"Ruckig: {rk['error']}", ""]
    kl = j.get("klimits")
    if isinstance(kl, list) and kl:
        def adv(a: dict[str, Any]) -> str:
            return f"{a['accepted']} / {a['violating']} / {a['worst_violation']:.1e}"

        lines += ["One-step jerk ranges of klimits against ours on the same states, then an "
                  "adversarial closed loop (the end of the range that pushes along the motion) "
                  "from random states of the maximal set: starts accepted / episodes violating "
                  "a limit at or between samples / worst violation.", "", *_table(
                      ["case", "states", "mean width, klimits [rad/s³]", "ours",
                       "klimits wider", "klimits ⊇ ours", "klimits: adversarial loop",
                       "ours: adversarial loop", "klimits per call", "ours per call",
                       "klimits ÷ ours"],
                      [[r["case"], r["states"], f"{r['klimits_width_mean']:.0f}",
                        f"{r['ours_width_mean']:.0f}", _pct(r["klimits_wider_frac"]),
                        _pct(r["klimits_contains_ours_frac"]), adv(r["klimits"]), adv(r["ours"]),
                        _t(r["klimits_us_per_call"] * 1e-6), _t(r["ours_us_per_call"] * 1e-6),
                        _x(_ratio(r["klimits_us_per_call"], r["ours_us_per_call"]))]
                       for r in kl], right=(1, 2, 3, 4, 5, 8, 9, 10)), ""]
    elif isinstance(kl, dict) and "error" in kl:
        lines += [f"klimits: {kl['error']}", ""]
    demo = j.get("demo")
    if isinstance(demo, list) and demo:
        lines += ["The Panda demo, every variant: violations counted over (step, joint).", "",
                  *_table(["scenario", "variant", "q", "q̇", "q̈", "jerk", "max jerk ÷ limit",
                           "infeasible steps", "fallback steps", "RMS error [rad]", "setup",
                           "step, mean", "step, max"],
                          [[r["scenario"], r["variant"],
                            *(r["violations"][k] for k in ("q", "qd", "qdd", "jerk")),
                            f"{r['max_jerk_ratio']:.2f}", r["infeasible_steps"],
                            r["fallback_steps"], f"{r['rms_error']:.4f}", _t(r["setup_s"]),
                            _t(r["step_mean_s"]), _t(r["step_max_s"])] for r in demo],
                          right=tuple(range(2, 13))), ""]
    return lines


_PARTS: dict[str, tuple[str, _Part]] = {
    "polygon": ("Optimal polygon", _polygon), "mpc": ("MPC", _mpc),
    "scaling": ("Scaling", _scaling), "quality": ("Tracking quality", _quality),
    "onestep": ("One-step robot bounds", _onestep), "jerk": ("Jerk-limited joints", _jerk)}


# ---------------------------------------------------------------------------- where we lose


def _losses(res: dict[str, Any]) -> list[str]:
    """Statements computed from the result: where a baseline wins, or a figure flatters us."""
    out: list[str] = []
    ok = {k: v for k, v in res.items() if isinstance(v, dict) and "error" not in v}
    missed = [t for t in res.get("targets") or [] if not t["met"]]
    if missed:
        out.append("Targets missed: " + "; ".join(f"{t['target']} (measured {t['measured']})"
                                                   for t in missed) + ".")
    p = ok.get("polygon")
    if p:
        if p.get("fair_optimal"):
            out.append("A well-started SLSQP (one start on the braking parabola) reaches our "
                       "area on every polygon row: the closed form wins on time "
                       f"({_x(p['speedup_fair'])} at the median), not on the result.")
        lost = [r for r in p["rows"] if not r["area_ok"]]
        if lost:
            out.append("SLSQP found a larger area than ours on " + ", ".join(
                f"q̈ ±{r['a_max']:g}, h = {r['h']}" for r in lost) + ".")
    mpc = ok.get("mpc", {})
    st = mpc.get("stress")
    if st:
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
    cv = mpc.get("cvxpy", {})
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
    dq = mpc.get("daqp")
    if dq:
        slow = {s: v for s, v in dq.get("screen_speedup", {}).items() if v < 1}
        if slow:
            out.append("Screening costs time on " + ", ".join(
                f"{s} (median step {_x(1 / v)} the default's)" for s, v in slow.items())
                + ": it pays only where it spares the solver.")
        chk = dq["worst_case"]["check"]
        if not chk["holds_p99"] or not chk.get("holds_max", True):
            out.append(f"The worst-case bound's check at a cap of {chk['cap']} failed: CPU p99 "
                       f"{_t(chk['p99_s'])}, max {_t(chk['max_s'])}, bound {_t(chk['bound_s'])}.")
    prof = mpc.get("profile", {})
    if "screen" in prof and "no_screen" in prof:
        a, b = prof["screen"]["step_median_s"], prof["no_screen"]["step_median_s"]
        if a > b:
            out.append(f"In the step profile, screening on costs {_t(a - b)} per step at the "
                       f"median ({_t(a)} against {_t(b)}).")
    sc = ok.get("scaling")
    if sc:
        fb = sum(r["osqp"]["fallback_steps"] for r in sc["rows"] if "osqp" in r)
        steps = sum(r["osqp"]["steps"] for r in sc["rows"] if "osqp" in r)
        if fb:
            out.append(f"In the scaling runs too, the OSQP backend fell back on {fb} of its "
                       f"{steps} steps.")
        s = sc.get("slope", {}).get("daqp")
        if s is not None and s > 1:
            out.append(f"Our step grows faster than linearly with the joints: log–log slope "
                       f"{s:.2f}.")
    q = ok.get("quality")
    if q:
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
    o = ok.get("onestep")
    if o:
        for name, r in o["ratios"].items():
            if r < 1:
                out.append(f"One-step bounds: {name} is slower than the per-joint loop "
                           f"({_t(o['median_s'][name])} against "
                           f"{_t(o['median_s']['loop_admissible_interval'])}).")
        for name, met in o.get("met", {}).items():
            if not met:
                out.append(f"One-step bounds: {name} takes {_t(o['median_s'][name])}, over the "
                           f"target of {_t(o['target_s'])}.")
    j = ok.get("jerk")
    if j:
        vol = j.get("volume")
        if isinstance(vol, list) and vol:
            lo = min(r["volume_ratio"] for r in vol)
            hi = max(r["volume_ratio"] for r in vol)
            out.append(f"The certified jerk polytopes hold {lo:.3f} to {hi:.3f} of the maximal "
                       "set's volume: the viable states outside them are given up.")
        kl = j.get("klimits")
        for r in kl if isinstance(kl, list) else []:
            if r["klimits_wider_frac"] > 0:
                out.append(f"klimits' one-step range is wider than ours on "
                           f"{_pct(r['klimits_wider_frac'])} of the states of {r['case']} "
                           f"(in its adversarial loop, episodes violating a limit: "
                           f"{r['klimits']['violating']} of {r['klimits']['accepted']}).")
            if r["klimits_us_per_call"] < r["ours_us_per_call"]:
                out.append(f"klimits is faster per call than ours on {r['case']}: "
                           f"{_t(r['klimits_us_per_call'] * 1e-6)} against "
                           f"{_t(r['ours_us_per_call'] * 1e-6)}.")
        demo = j.get("demo")
        demo = demo if isinstance(demo, list) else []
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


# ---------------------------------------------------------------------------- page


def render_markdown(result: dict[str, Any]) -> str:
    """The performance page of a ``viability bench`` result (module docstring).

    Args:
        result: A :func:`~viability.lab.bench.run_benchmarks` result, or a results file read back
            (:func:`~viability.lab.bench.results.read_results`).

    Returns:
        The page, Markdown, ending with one newline; the same result gives the same text.

    Raises:
        KeyError: ``result`` lacks the ``machine`` block or a key that a part it holds needs.

    Examples:
        >>> page = render_markdown({"machine": {"cpu": "X", "cores": 2}, "seconds": {}})
        >>> page.splitlines()[0], "| logical cores | 2 |" in page
        ('# Performance', True)
    """
    lines = _header(result)
    for part, (title, render) in _PARTS.items():
        d = result.get(part)
        if not isinstance(d, dict):
            continue
        if "error" in d:
            lines += [f"## {title}", "", f"Not measured in this run: {d['error']}", ""]
        else:
            lines += render(d)
    targets = result.get("targets") or []
    if targets:
        lines += ["## Targets", "", *_table(
            ["target", "measured", "met"],
            [[t["target"], t["measured"], "met" if t["met"] else "**missed**"]
             for t in targets]), ""]
    losses = _losses(result)
    if losses:
        lines += ["## Where we lose", "",
                  "Computed from the numbers above; each line appears only when they say so.",
                  "", *(f"- {s}" for s in losses), ""]
    secs = result.get("seconds") or {}
    if secs:
        lines += ["## Run time", "", *_table(
            ["part", "wall time"], [[k, f"{v:,.0f} s" if v >= 10 else f"{v:.1f} s"]
                                    for k, v in secs.items()], right=(1,)), ""]
    bad = result.get("non_finite")
    if bad:
        lines += ["Numbers that were not finite (null in the results file): "
                  + "; ".join(f"`{b}`" for b in bad) + ".", ""]
    return "\n".join(lines).rstrip("\n") + "\n"
