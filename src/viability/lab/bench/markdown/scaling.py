"""The scaling section: step time against the number of joints."""

from __future__ import annotations

from typing import Any

from ._format import _pct, _ratio, _stress_side, _t, _table, _x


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

