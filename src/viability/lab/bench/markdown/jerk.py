"""The jerk-limited joints section: volume, Ruckig, klimits, the Panda demo."""

from __future__ import annotations

from typing import Any

from ._format import _pct, _ratio, _t, _table, _x, _yes


def _jerk(j: dict[str, Any]) -> list[str]:
    return ["## Jerk-limited joints", "", *_jerk_volume(j.get("volume")),
            *_jerk_ruckig(j.get("ruckig")), *_jerk_klimits(j.get("klimits")),
            *_jerk_demo(j.get("demo"))]


def _jerk_volume(vol: Any) -> list[str]:
    if not (isinstance(vol, list) and vol):
        return []
    return ["Certified polytopes by family member (sides, rings): volume over the "
            "maximal set's (1 would be all of it).", "", *_table(
                ["case", "sides", "rings", "facets per bound", "rows", "volume ratio",
                 "certified", "build", "certify"],
                [[r["case"], r["sides"], r["rings"], r["facets_per_bound"], r["rows"],
                  f"{r['volume_ratio']:.4f}", _yes(r["certified"]), _t(r["build_s"]),
                  _t(r["certify_s"])] for r in vol], right=(1, 2, 3, 4, 5, 7, 8)), ""]


def _jerk_ruckig(rk: Any) -> list[str]:
    if isinstance(rk, dict) and "error" in rk:
        return [f"Ruckig: {rk['error']}", ""]
    if not (isinstance(rk, list) and rk):
        return []
    return ["Our closed-form stop to rest against Ruckig's time-optimal one on random "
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


def _adversarial(a: dict[str, Any]) -> str:
    """Starts accepted / episodes violating / worst violation of an adversarial loop."""
    return f"{a['accepted']} / {a['violating']} / {a['worst_violation']:.1e}"


def _jerk_klimits(kl: Any) -> list[str]:
    if isinstance(kl, dict) and "error" in kl:
        return [f"klimits: {kl['error']}", ""]
    if not (isinstance(kl, list) and kl):
        return []
    adv = _adversarial
    return ["One-step jerk ranges of klimits against ours on the same states, then an "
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


def _jerk_demo(demo: Any) -> list[str]:
    if not (isinstance(demo, list) and demo):
        return []
    return ["The Panda demo, every variant: violations counted over (step, joint).", "",
            *_table(["scenario", "variant", "q", "q̇", "q̈", "jerk", "max jerk ÷ limit",
                     "infeasible steps", "fallback steps", "RMS error [rad]", "setup",
                     "step, mean", "step, max"],
                    [[r["scenario"], r["variant"],
                      *(r["violations"][k] for k in ("q", "qd", "qdd", "jerk")),
                      f"{r['max_jerk_ratio']:.2f}", r["infeasible_steps"],
                      r["fallback_steps"], f"{r['rms_error']:.4f}", _t(r["setup_s"]),
                      _t(r["step_mean_s"]), _t(r["step_max_s"])] for r in demo],
                    right=tuple(range(2, 13))), ""]
