"""The batch safety filter section: many robots at once against a plain clip."""

from __future__ import annotations

from typing import Any

from ._format import _t, _table, _x

#: The array libraries of the batch part, in the order shown, with their names on the page.
LIBRARIES: dict[str, str] = {"numpy": "NumPy", "torch": "PyTorch (eager, CPU)",
                             "jax": "JAX (`jax.jit`)"}
#: The batch size the batch part's ``met`` refers to (``run_batch``: numpy, 4,096 robots).
TARGET_ROBOTS = "4096"


def _rate(v: float | None) -> str:
    """Joint-steps per second, three significant digits: ``4.74 M``, ``171 M``, ``31.1 k``."""
    if v is None:
        return "–"
    for unit, scale in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if v >= scale:
            x = v / scale
            return f"{x:,.0f} {unit}" if x >= 100 else f"{x:.3g} {unit}"
    return f"{v:.0f}"


def sizes_of(by: dict[str, Any]) -> list[str]:
    """The batch sizes a library's entry holds, smallest first (its ``"<B>"`` keys)."""
    return sorted((k for k in by if k.isdigit() and isinstance(by[k], dict)), key=int)


def _batch(b: dict[str, Any]) -> list[str]:
    libs = [lib for lib in LIBRARIES if isinstance(b.get(lib), dict)]
    rows = [[LIBRARIES[lib], f"{int(B):,}", _t(r["step_s"]), _t(r["clip_s"]),
             _x(r["clip_ratio"]), _rate(r["joint_steps_per_s"]),
             _rate(b["joints"] * int(B) / r["clip_s"] if r["clip_s"] else None)]
            for lib in libs for B in sizes_of(b[lib]) for r in (b[lib][B],)]
    torch = (" PyTorch ran on one thread." if b.get("torch_threads") == 1 and "torch" in libs
             else "")
    lines = ["## Batch safety filter: many robots against a plain clip", "",
             f"{b['robot']}: {b['joints']} joints, h = {b['sides']}, T = "
             f"{b['period'] * 1e3:g} ms; a batch of robots whose stacked states lie inside "
             "the certified sets, wished accelerations up to 1.5 times the limits. Ours: one "
             "`BatchStepBounds.project_acceleration` (the certified box of every joint of "
             "every robot, the actions clipped to it, the braking law where a box is empty). "
             "Baseline: `clip(u, a_min, a_max)` in the same library on the same arrays, what "
             "robot learning does by hand; it certifies nothing. Both in float64, timed in "
             f"the same process, their rounds interleaved; median over {b['rounds']} rounds "
             f"of the mean time per step.{torch} *Ours ÷ clip* is what the certificate costs "
             "(above 1, ours is slower); joint-steps per second count every joint of every "
             "robot.", ""]
    if rows:
        lines += [*_table(["library", "robots", "ours, a step", "clip, a step", "ours ÷ clip",
                           "joint-steps/s, ours", "joint-steps/s, clip"], rows,
                          right=(1, 2, 3, 4, 5, 6)), ""]
    missing = [LIBRARIES[lib] for lib in LIBRARIES if lib not in libs]
    if missing:
        lines += ["Not installed in this run, so not measured: " + ", ".join(missing) + ".", ""]
    met, tgt = b.get("met"), b.get("target")
    ref = (b.get("numpy") or {}).get(TARGET_ROBOTS)
    if met and tgt and ref:
        lines += [f"The targets, NumPy at {int(TARGET_ROBOTS):,} robots: at least "
                  f"{_rate(tgt['joint_steps_per_s'])} joint-steps/s (measured "
                  f"{_rate(ref['joint_steps_per_s'])}): "
                  f"{'met' if met['joint_steps_per_s'] else '**missed**'}; at most "
                  f"{_x(tgt['clip_ratio'])} a clip (measured {_x(ref['clip_ratio'])}): "
                  f"{'met' if met['clip_ratio'] else '**missed**'}.", ""]
    return lines


def _batch_losses(b: dict[str, Any] | None) -> list[str]:
    """Where the batch filter loses: its cost over the clip, per library, in one statement."""
    if not b:
        return []
    parts = []
    for lib, name in LIBRARIES.items():
        by: dict[str, Any] = b[lib] if isinstance(b.get(lib), dict) else {}
        sizes = sizes_of(by)
        if not sizes or by[sizes[-1]]["clip_ratio"] <= 1:
            continue
        big = by[sizes[-1]]
        worst = max(sizes, key=lambda B: float(by[B]["clip_ratio"]))
        parts.append(f"{_x(big['clip_ratio'])} on {name} at {int(sizes[-1]):,} robots "
                     f"({_t(big['step_s'])} against {_t(big['clip_s'])} a step"
                     + (f"; {_x(by[worst]['clip_ratio'])} at {int(worst):,} "
                        f"robot{'s' if worst != '1' else ''}" if worst != sizes[-1] else "")
                     + ")")
    if not parts:
        return []
    return ["The batch filter takes a multiple of a plain clip's time (the clip certifies "
            "nothing, but it is what the filter replaces): " + ", ".join(parts) + "."]
