"""The real-time sections: the compiled MPC step, the compiled one-step bounds, the jerk MPC."""

from __future__ import annotations

from typing import Any

from ._format import _g, _ratio, _t, _table, _x, _yes

#: ``(label, compiled key, Python key, ratio key, target key)`` of the stress table's time rows.
_STEP_ROWS: tuple[tuple[str, str, str, str | None, str | None], ...] = (
    ("median step", "median_s", "python_median_s", "median_ratio", "median_ratio"),
    ("p99 step", "p99_s", "python_p99_s", "p99_ratio", "p99_ratio"),
    ("max step", "max_s", "python_max_s", "max_ratio", None),
    ("CPU time, p99", "cpu_p99_s", "python_cpu_p99_s", "cpu_p99_ratio", None),
    ("alone: median step", "alone_median_s", "python_alone_median_s", None, None),
    ("alone: p99 step", "alone_p99_s", "python_alone_p99_s", None, None))


def _r(r: float | None) -> str:
    """A ratio as :func:`_x` writes it, below 0.1 to two significant digits (``0.015×``)."""
    return f"{r:.2g}×" if r is not None and 0 < abs(r) < 0.1 else _x(r)


def _met(value: float | None, target: float | None) -> str:
    """``≤ 0.30×: met`` (or ``**missed**``) of a ratio against its upper target."""
    if value is None or target is None:
        return ""
    return f"≤ {_x(target)}: " + ("met" if value <= target else "**missed**")


def _checked(s: Any) -> tuple[int, int] | None:
    """``"62/64"`` -> ``(62, 64)`` (None for anything else)."""
    try:
        a, b = str(s).split("/")
        return int(a), int(b)
    except ValueError:
        return None


def _realtime(d: dict[str, Any]) -> list[str]:
    lines: list[str] = []
    if isinstance(d.get("stress"), dict):
        lines += _stress(d["stress"], d.get("targets") or {})
        lines += _construction(d)
    if "onestep7_s" in d:
        lines += _onestep7(d, d.get("targets_s") or {})
    lines += ["## Real-time: the compiled jerk MPC", ""]
    j = d.get("jerk")
    if isinstance(j, dict) and "error" in j:
        lines += [f"Not measured in this run: {j['error']}", ""]
    elif isinstance(j, dict):
        lines += _jerk_mpc(j, d.get("targets_s") or {})
    else:
        lines += ["Measured only in a full run; not in this one.", ""]
    return lines


def _stress(s: dict[str, Any], targets: dict[str, float]) -> list[str]:
    rows: list[list[Any]] = []
    for label, c, p, r, tk in _STEP_ROWS:
        if c not in s:
            continue
        ratio = s.get(r) if r else _ratio(s[c], s.get(p))
        rows.append([label, _t(s[c]), _t(s.get(p)), _r(ratio),
                     _met(ratio, targets.get(tk)) if tk else ""])
    rows.append(["fallback steps", s["fallback_steps"], s.get("python_fallback_steps", "–"),
                 "–", ""])
    floor = [[label, _t(s[c]), _t(s.get(f)), _x(s["floor_ratio"] if k == "median"
                                             else _ratio(s[c], s.get(f))),
              _met(s["floor_ratio"], targets.get("floor_ratio")) if k == "median" else ""]
             for k, label, c, f in (("median", "median", "median_s", "floor_median_s"),
                                    ("p99", "p99", "p99_s", "floor_p99_s"),
                                    ("max", "max", "max_s", "floor_max_s"))
             if s.get(f) is not None]
    same = "the same on every step" if s.get("same_status") else "**not** the same on every step"
    return ["## Real-time: the compiled MPC step against the Python step", "",
            "The stress scenario (the UR10, a reference that jumps to a new target for every "
            "joint at once, a third of them beyond the limits). Two controllers of the same "
            "configuration, `MPCConfig(core=\"compiled\")` (numba kernels driving DAQP's C "
            "functions) and `core=\"python\"` (the reference: the step as it was), stepped "
            "interleaved from the same state, their order alternating, so that both see the "
            f"same problems, hot starts and load: {s['steps']:,} steps × {s['repeats']} "
            f"repetition{'s' if s['repeats'] != 1 else ''}, each `step` call timed from "
            "outside. Each time is the median over the repetitions of that repetition's "
            "median, p99 or max; each ratio is taken within one repetition, then the median. "
            "*Alone*: each path alone on the recorded states, one after the other (what a "
            "loop that runs nothing else sees; the ratio is of the two figures). *Compiled ÷ "
            "Python*: below 1, the compiled step is faster.", "",
            *_table(["", "compiled", "Python", "compiled ÷ Python", "target"], rows,
                    right=(1, 2, 3)), "",
            "The floor: DAQP's own C time in the same steps (`daqp_update_ldp` and "
            "`daqp_solve` of every joint, read by the compiled core around its C calls), "
            "what no wrapper of the solver goes below.", "",
            *_table(["", "compiled step", "DAQP's C time", "step ÷ floor", "target"], floor,
                    right=(1, 2, 3)), "",
            ("The two paths' inputs are equal, bit for bit, on every step"
             if s["max_abs_du"] == 0 else
             f"The two paths' inputs differ by at most {_g(s['max_abs_du'], 2)} rad/s²")
            + f"; the joints' statuses are {same}.", ""]


def _construction(d: dict[str, Any]) -> list[str]:
    s, fresh = d["stress"], d.get("fresh_process") or {}
    rows = [["`import viability`, in a fresh process", _t(d.get("import_s")), "–"],
            ["construction in a fresh process (the kernels from numba's on-disk cache, the "
             "warm-up steps)", _t(d.get("construct_s")), "–"],
            ["construction in the benchmark's process, the first of its core",
             _t(d.get("construct_first_in_process_s")), _t(d.get("construct_python_s"))],
            ["construction in the benchmark's process, the next", _t(d.get("construct_warm_s")),
             "–"]]
    lines = ["Starting up: a new Python process imports the library (nothing is compiled on "
             "import) and constructs one compiled-core controller; in the benchmark's own "
             "process, the first compiled-core construction loads numba and the kernels unless "
             "an earlier part did. The Python core's controller was constructed there first, "
             "before any compiled one: its time holds whatever the first construction of a "
             "controller pays in a process, so no ratio is given.", "",
             *_table(["", "compiled core", "Python core"], rows, right=(1, 2)), ""]
    if "error" in fresh:
        lines += [f"The fresh process: {fresh['error']}", ""]
    if "first_step_s" in s:
        lines += [f"The first step after construction took {_t(s['first_step_s'])}, the same "
                  f"step repeated after `reset` {_t(s['first_step_again_s'])} "
                  f"({_x(s.get('first_step_ratio'))} the repeated step): the stress run's first "
                  "step starts every joint from an empty working set towards a far target.", ""]
    return lines


def _onestep7(d: dict[str, Any], targets_s: dict[str, float]) -> list[str]:
    other = d.get("onestep7_other_s") or {}
    rows = [["`acceleration_box`", _t(d["onestep7_s"]), _t(d.get("onestep7_python_s")),
             _r(_ratio(d["onestep7_s"], d.get("onestep7_python_s")))],
            *[[f"`{k.removeprefix('compiled_')}`", _t(v), "–", "–"] for k, v in other.items()]]
    met = d.get("onestep7_met")
    return ["## Real-time: the compiled one-step bounds", "",
            "`StepBounds` of the Panda's seven arm joints (the constraints of the "
            "inverse-kinematics demo) from one stacked state inside the certified sets, on "
            "the compiled core and on the Python path (the same object's reference method), "
            "batches of both alternating on the same states; the median over batches of the "
            "mean time per call. The other calls ran on the compiled core only.", "",
            *_table(["call", "compiled", "Python", "compiled ÷ Python"], rows,
                    right=(1, 2, 3)), "",
            f"The compiled core was in use: {_yes(d.get('onestep7_compiled'))}. The two boxes "
            f"are equal (`==`, every end) on {d.get('onestep7_checked', '–')} states. "
            f"Construction: {_t(d.get('onestep7_construct_s'))}."
            + ("" if met is None else " The target"
               + (f" of at most {_t(targets_s['onestep7'])} a call" if "onestep7" in targets_s
                  else " (in *Targets*)") + ": " + ("met." if met else "**missed**.")), ""]


def _jerk_mpc(j: dict[str, Any], targets_s: dict[str, float]) -> list[str]:
    runs = [r for r in j.get("runs") or [] if isinstance(r, dict)]
    steps = [[r["scenario"], f"{r['steps']:,}", _t(r["median_s"]), _t(r["python_median_s"]),
              _x(r["median_ratio"]), _t(r["p99_s"]), _t(r["python_p99_s"]), _t(r["max_s"]),
              _t(r["python_max_s"]), f"{r['iterations_p99']:g} / {r['iterations_max']}",
              r["not_solved_steps"], f"{r['same_jerks_steps']:,}"] for r in runs]
    tails = [[r["scenario"], _t(r["median_s"]), _t(r["p99_s"]), _t(r["max_s"]),
              _x(_ratio(r["p99_s"], r["median_s"])), _t(c["median_s"]), _t(c["p99_s"]),
              _t(c["max_s"]), _x(_ratio(c["p99_s"], c["median_s"]))]
             for r in runs for c in (r["control"],)]
    python_core = [r["scenario"] for r in runs if not r.get("compiled", True)]
    lines = ["`JerkMPC` on the Panda's seven joints in the jerk demo's closed loop (*ramp*: "
             "into the limits; *step*: to its end point), one controller on the compiled core "
             "and one on the Python path, both stepped at every state of the compiled one's "
             "run, their order alternating; wall time around each `step` call after "
             "construction. *Same jerks*: steps on which the two gave equal jerks.", ""]
    if steps:
        lines += [*_table(["scenario", "steps", "compiled: median", "Python: median",
                           "compiled ÷ Python", "compiled: p99", "Python: p99",
                           "compiled: max", "Python: max", "iterations: p99 / max",
                           "steps not solved", "same jerks"], steps,
                          right=tuple(range(1, 12))), "",
                  "The tail against the machine's own: a fixed workload (the same small "
                  "matrix products every time) timed after every pair of steps, what the "
                  "machine's scheduler adds to any work of that length. Where the step's p99 "
                  "÷ median is no larger than the fixed work's, the step's tail is no longer "
                  "than the machine's own.", "",
                  *_table(["scenario", "compiled step: median", "p99", "max", "p99 ÷ median",
                           "fixed work: median", "p99", "max", "p99 ÷ median"], tails,
                          right=tuple(range(1, 9))), ""]
    if python_core:
        lines += ["The compiled core was **not** in use on " + ", ".join(python_core)
                  + ": both controllers ran the Python path there.", ""]
    first = runs[0] if runs else j
    text = [f"Construction with the polytopes: {_t(j.get('construct_s'))}"
            + (f"; given the polytopes: {_t(first['construct_given_polytopes_s'])}"
               if "construct_given_polytopes_s" in first else "") + "."]
    if "first_s" in j:
        text.append(f"The first step after construction took {_t(j['first_s'])}, after "
                    f"`warm_up` at its state and reference {_t(j.get('first_hot_s'))}.")
    if "interval7_s" in j:
        ic, ip = j["interval7_s"], j.get("interval7_python_s")
        text.append(f"One jerk interval of the seven joints (`JerkStepBounds.interval`): "
                    f"compiled {_t(ic)}, Python {_t(ip)} (compiled ÷ Python "
                    f"{_r(_ratio(ic, ip))}); equal on {j.get('interval7_checked', '–')} states.")
    met = j.get("met") or {}
    if met:
        p99, mx = targets_s.get("jerk_p99"), targets_s.get("jerk_max")
        text.append("The targets on the ramp" + ("" if p99 and mx else " (in *Targets*)")
                    + ": p99" + (f" at most {_t(p99)}" if p99 and mx else "") + " "
                    + ("met" if met.get("p99") else "**missed**") + ", worst step"
                    + (f" at most {_t(mx)}" if p99 and mx else "") + " "
                    + ("met" if met.get("max") else "**missed**") + ".")
    return [*lines, " ".join(text), ""]


def _realtime_losses(d: dict[str, Any] | None) -> list[str]:
    """Where the compiled paths lose: targets' context, disagreements, start-up, the tail."""
    if not d:
        return []
    out: list[str] = []
    s, tg = d.get("stress"), d.get("targets") or {}
    if isinstance(s, dict):
        out += _stress_losses(s, tg)
    out += _onestep7_losses(d)
    j = d.get("jerk")
    if isinstance(j, dict) and "error" not in j:
        out += _jerk_mpc_losses(j, d.get("targets_s") or {})
    return out


def _stress_losses(s: dict[str, Any], tg: dict[str, float]) -> list[str]:
    out: list[str] = []
    t = tg.get("median_ratio")
    if t is not None and s["median_ratio"] > t:
        out.append(f"The compiled MPC step's median is {_x(s['median_ratio'])} the Python "
                   f"step's ({_t(s['median_s'])} against {_t(s['python_median_s'])}), over "
                   f"the target of {_x(t)}; alone on the same states, "
                   f"{_x(_ratio(s.get('alone_median_s'), s.get('python_alone_median_s')))}.")
    t = tg.get("p99_ratio")
    if t is not None and s["p99_ratio"] > t:
        out.append(f"The compiled MPC step's p99 is {_x(s['p99_ratio'])} the Python step's "
                   f"({_t(s['p99_s'])} against {_t(s['python_p99_s'])}), over the target "
                   f"of {_x(t)}; in CPU time {_x(s.get('cpu_p99_ratio'))}.")
    elif s["p99_ratio"] > s["median_ratio"]:
        out.append(f"The compiled MPC step gains less in the tail than at the median: its "
                   f"p99 is {_x(s['p99_ratio'])} the Python step's, its median "
                   f"{_x(s['median_ratio'])}.")
    if s.get("max_ratio") is not None and s["max_ratio"] > 1:
        out.append(f"The compiled MPC step's worst step is slower than the Python step's: "
                   f"{_t(s['max_s'])} against {_t(s['python_max_s'])}.")
    t = tg.get("floor_ratio")
    if t is not None and s["floor_ratio"] > t:
        out.append(f"The compiled MPC step's median is {_x(s['floor_ratio'])} DAQP's own C "
                   f"time, over the target of {_x(t)}: "
                   f"{_t(s['median_s'] - s['floor_median_s'])} of it is outside the solver.")
    if s["fallback_steps"]:
        out.append(f"The compiled MPC step fell back to the braking law on "
                   f"{s['fallback_steps']} of {s['steps']:,} stress steps (the Python step: "
                   f"{s.get('python_fallback_steps', '–')}).")
    if s["max_abs_du"] > 0 or not s.get("same_status", True):
        out.append(f"The compiled and the Python MPC steps disagree: inputs up to "
                   f"{_g(s['max_abs_du'], 2)} rad/s² apart"
                   + ("" if s.get("same_status", True) else ", and the joints' statuses "
                      "differ on some step") + ".")
    return out


def _onestep7_losses(d: dict[str, Any]) -> list[str]:
    out: list[str] = []
    if "onestep7_s" not in d:
        return out
    if d.get("onestep7_compiled") is False:
        out.append("The compiled one-step bounds were not in use (the Python path ran in "
                   "their place).")
    r = _ratio(d["onestep7_s"], d.get("onestep7_python_s"))
    if r is not None and r > 1:
        out.append(f"The compiled one-step bounds are slower than the Python path: "
                   f"{_t(d['onestep7_s'])} against {_t(d['onestep7_python_s'])}.")
    ck = _checked(d.get("onestep7_checked"))
    if ck and ck[0] < ck[1]:
        out.append(f"The compiled and the Python one-step boxes differ on {ck[1] - ck[0]} of "
                   f"{ck[1]} states.")
    return out


def _jerk_mpc_losses(j: dict[str, Any], targets_s: dict[str, float]) -> list[str]:
    out: list[str] = []
    met, c = j.get("met") or {}, j.get("control") or {}
    missed = [name for key, name in (("p99", "p99"), ("max", "worst-step")) if key in met
              and not met[key]]
    if missed and c:
        p99 = targets_s.get("jerk_p99")
        out.append(f"The compiled jerk MPC misses its {' and '.join(missed)} target"
                   f"{'s' if len(missed) > 1 else ''} on the ramp: p99 {_t(j['p99_s'])}, max "
                   f"{_t(j['max_s'])}, median {_t(j['median_s'])}"
                   + (f" (the median alone is over the p99 target of {_t(p99)})"
                      if p99 is not None and j["median_s"] > p99 else "")
                   + f". Fixed work of {_t(c['median_s'])} on the same machine had a p99 of "
                   f"{_t(c['p99_s'])} and a max of {_t(c['max_s'])}: the step's p99 is "
                   f"{_x(_ratio(j['p99_s'], j['median_s']))} its median, the fixed work's "
                   f"{_x(_ratio(c['p99_s'], c['median_s']))}.")
    for r in j.get("runs") or []:
        rc = r.get("control") or {}
        step_tail, work_tail = _ratio(r["p99_s"], r["median_s"]), _ratio(
            rc.get("p99_s"), rc.get("median_s"))
        if step_tail is not None and work_tail is not None and step_tail > work_tail:
            out.append(f"The compiled jerk MPC's tail on the {r['scenario']} is longer than "
                       f"the machine's own: its p99 is {_x(step_tail)} its median, fixed work's "
                       f"{_x(work_tail)}: not all of it is the machine's.")
        if r["median_ratio"] > 1:
            out.append(f"The compiled jerk MPC is slower than the Python path on the "
                       f"{r['scenario']}: median {_t(r['median_s'])} against "
                       f"{_t(r['python_median_s'])}.")
        mx = targets_s.get("jerk_max")
        if mx is not None and r.get("first_s", 0.0) > mx:
            out.append(f"The compiled jerk MPC's first step after construction on the "
                       f"{r['scenario']} took {_t(r['first_s'])} ({r['first_iterations']} DAQP "
                       f"iterations: a jump of the reference met by an empty working set), "
                       f"over the worst-step target of {_t(mx)}; after `warm_up` at that "
                       f"state and reference it took {_t(r.get('first_hot_s'))}.")
        if r.get("python_steps"):
            out.append(f"The compiled jerk MPC handed {r['python_steps']} of {r['steps']:,} "
                       f"steps of the {r['scenario']} to the Python path (a far reference or "
                       f"a solver failure).")
        if r["not_solved_steps"]:
            out.append(f"The compiled jerk MPC did not solve {r['not_solved_steps']} of "
                       f"{r['steps']:,} steps of the {r['scenario']}.")
        if r["same_jerks_steps"] < r["steps"]:
            out.append(f"The compiled and the Python jerk MPCs gave different jerks on "
                       f"{r['steps'] - r['same_jerks_steps']:,} of {r['steps']:,} steps of the "
                       f"{r['scenario']}.")
    ck = _checked(j.get("interval7_checked"))
    if ck and ck[0] < ck[1]:
        out.append(f"The compiled and the Python jerk intervals differ on {ck[1] - ck[0]} of "
                   f"{ck[1]} states.")
    return out
