"""The tracking-quality section: RMS against the full-preview optimum and the NMPC."""

from __future__ import annotations

from typing import Any

from ._format import _g, _mrad, _q, _ratio, _t, _table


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

