"""The one-step robot bounds section."""

from __future__ import annotations

from typing import Any

from ._format import _t, _table, _x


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

