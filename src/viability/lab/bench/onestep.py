r"""One-step robot bounds: :class:`~viability.certify.StepBounds` against looping per joint.

The setting: the Panda's seven arm joints (``example-robot-data`` URDF, Franka's
datasheet accelerations, :func:`viability.lab.demos.ik.panda_constraints`), polygons with
``h = 4``, ``T = 8 ms``, from stacked states ``x = (q_1..q_7, q̇_1..q̇_7)`` drawn inside the
certified sets. Every candidate is timed on the same states, in the same process, batches of
all candidates interleaved (so a change of load hits all alike), BLAS pinned to one thread;
the figure is the median over batches of the mean time per call:

* ``acceleration_box`` / ``velocity_box`` — :class:`StepBounds` (acceleration scheme for an
  acceleration-level QP, velocity scheme for pink and mink);
* ``loop_admissible_interval`` — the baseline: :func:`~viability.certify.admissible_interval`
  called once per joint with its ``(q_i, q̇_i)`` (what a user writes without ``StepBounds``);
* ``admissible_interval_all`` — one call with every joint's set and the ``(n, 2)`` states;
* ``pink_compute_qp_inequalities`` / ``mink_compute_qp_inequalities`` — the adapters of
  :mod:`viability.integrations` (hold the velocity, then the rows ``G Δq ≤ h`` on the stack's
  own vectors: one step of a loop), when installed.

``checked`` counts the states on which ``acceleration_box`` agrees with the per-joint loop
(to 1e-9 relative).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.certify import StepBounds, admissible_interval
from viability.lab.bench.blas import limit_blas_threads, set_blas_threads
from viability.lab.bench.machine import machine_info

__all__ = ["TARGET_S", "format_onestep", "run_onestep"]

#: The target time per call for 7 joints [s].
TARGET_S = 20e-6

_Arr = NDArray[np.float64]


def _states(bounds: StepBounds, count: int, seed: int) -> list[_Arr]:
    """``count`` stacked states inside every joint's certified set (seeded)."""
    lim, rng = bounds.limits, np.random.default_rng(seed)
    out: list[_Arr] = []
    while len(out) < count:
        x = np.r_[rng.uniform(lim.q_min, lim.q_max), rng.uniform(lim.v_min, lim.v_max)]
        if bounds.inside(x).all():
            out.append(x)
    return out


def _same_box(a: tuple[_Arr, _Arr], b: tuple[_Arr, _Arr]) -> bool:
    """Equal ends to 1e-9 relative (the two evaluate the same bounds in different orders)."""
    return all(bool(np.allclose(x, y, rtol=1e-9, atol=1e-12)) for x, y in zip(a, b, strict=True))


def _interleaved(candidates: dict[str, Callable[[_Arr], Any]], states: list[_Arr],
                 number: int, repeat: int) -> dict[str, float]:
    """Median over ``repeat`` rounds of the mean time per call [s]; rounds interleave all."""
    times: dict[str, list[float]] = {k: [] for k in candidates}
    m = len(states)
    for r in range(repeat):
        for name, fn in candidates.items():
            batch = [states[(r * number + i) % m] for i in range(number)]
            t0 = time.perf_counter()
            for x in batch:
                fn(x)
            times[name].append((time.perf_counter() - t0) / number)
    return {k: float(np.median(v)) for k, v in times.items()}


def _adapters(rc_v: Any) -> dict[str, Callable[[_Arr], Any]]:
    """``compute_qp_inequalities`` of the pink and mink limits, on the stacked state's q."""
    out: dict[str, Callable[[_Arr], Any]] = {}
    try:
        import pinocchio as pin

        from viability.integrations.pink import ViabilityLimit as PinkLimit
        from viability.lab.demos.ik import panda_urdf
    except ImportError:
        pin = None
    if pin is not None:
        model = pin.buildModelFromUrdf(str(panda_urdf()))
        conf = SimpleNamespace(q=pin.neutral(model))  # what the limit reads of a Configuration
        lim = PinkLimit(model, rc_v)

        def pink_rows(x: _Arr) -> Any:
            conf.q[:7] = x[:7]
            lim.reset(np.r_[x[7:], 0.0, 0.0])  # hold the state's velocity (a loop's update)
            return lim.compute_qp_inequalities(conf, rc_v.period)

        out["pink_compute_qp_inequalities"] = pink_rows
    try:
        from viability.integrations.mink import ViabilityLimit as MinkLimit
        from viability.lab.demos.ik import panda_mujoco_model
    except ImportError:
        return out
    mj_model = panda_mujoco_model()
    mconf = SimpleNamespace(data=SimpleNamespace(qpos=np.zeros(mj_model.nq)))
    mlim = MinkLimit(mj_model, rc_v)

    def mink_rows(x: _Arr) -> Any:
        mconf.data.qpos[:7] = x[:7]
        mlim.reset(np.r_[x[7:], 0.0, 0.0])
        return mlim.compute_qp_inequalities(mconf, rc_v.period)

    out["mink_compute_qp_inequalities"] = mink_rows
    return out


def _per_joint_loop(sets: Any, joints: list[Any], n: int,
                    period: float) -> Callable[[_Arr], list[Any]]:
    """The baseline: ``admissible_interval`` called once per joint of a stacked state."""
    def loop(x: _Arr) -> list[Any]:
        return [admissible_interval(sets[i], joints[i], (x[i], x[n + i]), period)
                for i in range(n)]

    return loop


def _box(parts: list[Any]) -> tuple[_Arr, _Arr]:
    """The per-joint intervals as a box: (lower ends, upper ends)."""
    return (np.array([float(p[0]) for p in parts]), np.array([float(p[1]) for p in parts]))


def _one_thread(candidates: dict[str, Callable[[_Arr], Any]], states: list[_Arr],
                number: int, repeat: int) -> dict[str, float]:
    """:func:`_interleaved` with the BLAS limited to one thread (restored after)."""
    saved = limit_blas_threads(1)
    try:
        return _interleaved(candidates, states, number, repeat)
    finally:
        set_blas_threads(saved)


def run_onestep(quick: bool = False, seed: int = 0) -> dict[str, Any]:
    """Run the benchmark (module docstring); JSON-ready result.

    Args:
        quick: Fewer calls per round (200 instead of 1000) and rounds (9 instead of 31).
        seed: Seed of the states.

    Returns:
        ``machine``, the setting, ``median_s`` per candidate, ``ratios`` (baseline over
        ours), ``target_s``, ``met``, and ``checked`` (states on which ``acceleration_box``
        agreed with the per-joint loop).
    """
    from viability.lab.demos.ik import PERIOD, panda_constraints

    rc_a, rc_v = panda_constraints("acceleration"), panda_constraints("velocity")
    lim = rc_a.description.robot_limits()
    sb_a = StepBounds(rc_a.polygons, lim, PERIOD, integration="acceleration")
    sb_v = StepBounds(rc_v.polygons, lim, PERIOD, integration="velocity")
    states = _states(sb_a, 64 if quick else 256, seed)
    sets, joints, n = rc_a.polygons, list(lim), lim.n
    loop = _per_joint_loop(sets, joints, n, PERIOD)
    checked = sum(_same_box(sb_a.acceleration_box(x), _box(loop(x))) for x in states)

    candidates: dict[str, Callable[[_Arr], Any]] = {
        "acceleration_box": sb_a.acceleration_box,
        "velocity_box": sb_v.velocity_box,
        "loop_admissible_interval": loop,
        "admissible_interval_all": lambda x: admissible_interval(
            list(sets), lim, np.stack([x[:n], x[n:]], axis=1), PERIOD),
        **_adapters(rc_v),
    }
    number, repeat = (200, 9) if quick else (1000, 31)
    med = _one_thread(candidates, states, number, repeat)
    base = med["loop_admissible_interval"]
    return {"machine": machine_info(), "robot": "panda (example-robot-data)", "joints": n,
            "sides": rc_a.sides, "period": PERIOD, "states": len(states),
            "calls_per_round": number, "rounds": repeat, "quick": quick, "median_s": med,
            "ratios": {k: base / v for k, v in med.items() if k != "loop_admissible_interval"},
            "target_s": TARGET_S,
            "met": {"acceleration_box": med["acceleration_box"] <= TARGET_S,
                    "velocity_box": med["velocity_box"] <= TARGET_S},
            "checked": f"{checked}/{len(states)}"}


def format_onestep(result: dict[str, Any]) -> str:
    """The benchmark as a table (µs, ratio to the per-joint loop)."""
    m = result["machine"]
    lines = [f"one-step bounds, {result['robot']}: {result['joints']} joints, h = "
             f"{result['sides']}, T = {result['period'] * 1e3:g} ms; {result['states']} "
             f"states, median of {result['rounds']} rounds x {result['calls_per_round']} calls",
             f"machine: {m['cpu']}, {m['cores']} cores, load {m.get('load_average')}, "
             f"python {m['python']}, numpy {m['numpy']}", "",
             f"{'candidate':<32} {'median [us]':>12} {'loop / this':>12}", "-" * 58]
    for name, t in result["median_s"].items():
        ratio = result["ratios"].get(name)
        lines.append(f"{name:<32} {t * 1e6:>12.1f} "
                     f"{'(baseline)' if ratio is None else f'{ratio:.1f}x':>12}")
    lines += ["", f"target {result['target_s'] * 1e6:g} us: " + ", ".join(
        f"{k} {'met' if ok else 'MISSED'}" for k, ok in result["met"].items()),
        f"acceleration_box agrees with the per-joint loop on {result['checked']} states"]
    return "\n".join(lines)
