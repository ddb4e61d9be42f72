"""The real-time step: the compiled MPC core against today's Python step, on the stress states.

Scenario: the stress run (:mod:`viability.lab.bench.stress`: UR10, ``h = 4``, ``N = 20``,
``T = 8 ms``, a new target every 0.4 s, 1,500 steps). Two controllers of the same configuration,
``MPCConfig(core="compiled")`` (:mod:`viability.mpc.core`) and ``core="python"`` (the
reference), step **interleaved, step by step, from the same state** (the Python path drives
the plant), their order alternating, so that both see the same problems, the same hot starts
and the same load; each ``step`` call is timed from outside (wall time). The **floor** is
DAQP's own C time in the same steps: ``daqp_update_ldp`` and ``daqp_solve`` of every joint, read
by the compiled core around its C calls (``StepResult.solver_time_s``). Each time is the median
over the repetitions of that repetition's median, p99 or max; each ratio is taken within one
repetition, then the median over the repetitions.

Also measured: each path alone on the recorded states (what a control loop that runs nothing
else sees; not the targets' protocol), the construction of a compiled-core controller in a
fresh process (the kernels loaded from numba's on-disk cache, the step run to warm up; a first
run on a machine also compiles them), the time to ``import viability`` there (nothing is
compiled on import), and the first step after construction against the same step repeated.
"""

from __future__ import annotations

import subprocess
import sys
import time
from typing import Any

import numpy as np

from viability.lab.bench.scenario import STRESS_STEPS, stress_reference
from viability.paper import MPC_HORIZON, MPC_PERIOD, ur10_limits

__all__ = ["TARGETS", "format_realtime", "run_realtime"]

#: The targets: median and p99 against today's step, median against the floor.
TARGETS = {"median_ratio": 0.3, "p99_ratio": 0.4, "floor_ratio": 2.0}

_FRESH = """
import time
t0 = time.perf_counter()
import viability
t1 = time.perf_counter()
from viability.mpc import JointSpaceMPC, MPCConfig
from viability.paper import ur10_limits
import numba, daqp
lim = ur10_limits()
t2 = time.perf_counter()
mpc = JointSpaceMPC(lim, MPCConfig(core="compiled"))
t3 = time.perf_counter()
print(t1 - t0, t3 - t2, mpc.core)
"""


def _fresh_process() -> dict[str, Any]:
    """``import viability`` and one compiled-core construction in a new Python process."""
    try:
        out = subprocess.run([sys.executable, "-c", _FRESH], capture_output=True, text=True,
                             check=True, timeout=600).stdout.split()
    except (subprocess.SubprocessError, OSError) as e:
        return {"error": f"the fresh process failed: {e}"}
    return {"import_s": float(out[0]), "construct_s": float(out[1]), "core": out[2]}


def _stats(a: list[float]) -> tuple[float, float, float]:
    v = np.asarray(a)
    return float(np.median(v)), float(np.percentile(v, 99)), float(v.max())


def run_realtime(sizes: Any = False, repeats: int | None = None) -> dict[str, Any]:
    """The real-time figures (module docstring), JSON-ready.

    Args:
        sizes: A :class:`~viability.lab.bench.runner.Sizes` (its ``stress_steps``; one
            repetition when ``quick``) or a bool ``quick`` (1,500 steps either way).
        repeats: Repetitions (default 3, 1 when quick).

    Returns:
        ``{"stress": {"median_s", "p99_s", "max_s", "python_median_s", "python_p99_s",
        "python_max_s", "floor_median_s", "floor_p99_s", "median_ratio", "p99_ratio",
        "floor_ratio", "fallback_steps", "python_fallback_steps", "max_abs_du",
        "same_status", "steps", "repeats", "first_step_s", "first_step_again_s", ...},
        "construct_s": s, "import_s": s, "construct_python_s": s,
        "construct_first_in_process_s": s, "construct_warm_s": s}``. ``construct_s`` is the
        fresh process's construction (``None`` where it failed); ``first_step_again_s`` the
        median of the same first step repeated after :meth:`~viability.mpc.JointSpaceMPC.reset`.
    """
    from viability.mpc import JointSpaceMPC, MPCConfig

    quick = bool(getattr(sizes, "quick", sizes))
    steps = int(getattr(sizes, "stress_steps", STRESS_STEPS))
    reps = repeats if repeats is not None else (1 if quick else 3)
    lim = ur10_limits()
    n, N, T = lim.n, MPC_HORIZON, MPC_PERIOD
    fresh = _fresh_process()
    t0 = time.perf_counter()
    py = JointSpaceMPC(lim, MPCConfig(core="python"))
    t1 = time.perf_counter()
    cc = JointSpaceMPC(lim, MPCConfig(core="compiled"))
    t2 = time.perf_counter()
    JointSpaceMPC(lim, MPCConfig(core="compiled"))
    t3 = time.perf_counter()
    q_all = stress_reference(lim, steps, N, T)
    keys = ("c", "p", "f", "cc", "cp")  # compiled, python, floor, their CPU times
    per: dict[str, list[tuple[float, float, float]]] = {k: [] for k in keys}
    worst_du, same, fb_c, fb_p, handed = 0.0, True, 0, 0, 0
    clock, cpu = time.perf_counter, time.thread_time
    states: list[Any] = []
    for r in range(reps):
        if r:
            py, cc = JointSpaceMPC(lim, MPCConfig(core="python")), \
                JointSpaceMPC(lim, MPCConfig(core="compiled"))
        t: dict[str, list[float]] = {k: [] for k in keys}
        x = np.concatenate([q_all[0], np.zeros(n)])
        states.clear()
        for k in range(steps):
            states.append(x)
            ref = q_all[k + 1:k + 1 + N]
            for who in ("pc" if k % 2 else "cp"):  # the order alternates
                c0 = cpu()  # the CPU clock outside the wall window: only the step in it
                s0 = clock()
                res = (py if who == "p" else cc).step(x, ref)
                s1 = clock()
                c1 = cpu()
                t[who].append(s1 - s0)
                t["c" + who].append(c1 - c0)
                if who == "p":
                    a = res
                else:
                    b = res
            t["f"].append(b.solver_time_s)
            worst_du = max(worst_du, float(np.max(np.abs(a.u - b.u))))
            same &= a.joint_status == b.joint_status
            fb_c += int(b.fallback)
            fb_p += int(a.fallback)
            x = np.concatenate([x[:n] + T * x[n:] + 0.5 * T * T * a.u, x[n:] + T * a.u])
        handed += cc.python_steps
        for key in keys:
            per[key].append(_stats(t[key]))

    def med(key: str, i: int) -> float:
        return float(np.median([s[i] for s in per[key]]))

    first, again = _first_step(lim, q_all)
    alone = {core: _alone(lim, core, states, q_all) for core in ("compiled", "python")}
    stress: dict[str, Any] = {"median_s": med("c", 0), "p99_s": med("c", 1), "max_s": med("c", 2),
              "python_median_s": med("p", 0), "python_p99_s": med("p", 1),
              "python_max_s": med("p", 2), "floor_median_s": med("f", 0),
              "floor_p99_s": med("f", 1), "floor_max_s": med("f", 2),
              "cpu_p99_s": med("cc", 1), "python_cpu_p99_s": med("cp", 1),
              "fallback_steps": fb_c, "python_fallback_steps": fb_p, "python_steps": handed,
              "max_abs_du": worst_du, "same_status": bool(same), "steps": steps,
              "repeats": reps, "first_step_s": first, "first_step_again_s": again,
              "alone_median_s": alone["compiled"][0], "alone_p99_s": alone["compiled"][1],
              "python_alone_median_s": alone["python"][0],
              "python_alone_p99_s": alone["python"][1],
              "repetitions": {"median_s": [s[0] for s in per["c"]],
                              "python_median_s": [s[0] for s in per["p"]],
                              "p99_s": [s[1] for s in per["c"]],
                              "python_p99_s": [s[1] for s in per["p"]]}}
    def ratio(a: str, b: str, i: int) -> float:  # within each repetition, then the median
        return float(np.median([x[i] / y[i] for x, y in zip(per[a], per[b], strict=True)]))

    stress["median_ratio"] = ratio("c", "p", 0)
    stress["p99_ratio"] = ratio("c", "p", 1)
    stress["max_ratio"] = ratio("c", "p", 2)
    stress["cpu_p99_ratio"] = ratio("cc", "cp", 1)
    stress["floor_ratio"] = ratio("c", "f", 0)
    stress["first_step_ratio"] = first / again
    return {"stress": stress, "construct_s": fresh.get("construct_s"),
            "import_s": fresh.get("import_s"), "fresh_process": fresh,
            "construct_python_s": t1 - t0, "construct_first_in_process_s": t2 - t1,
            "construct_warm_s": t3 - t2, "targets": dict(TARGETS)}


def _alone(lim: Any, core: str, states: list[Any], q_all: Any) -> tuple[float, float, float]:
    """One controller alone on the recorded states (nothing between its steps): its stats."""
    from viability.mpc import JointSpaceMPC, MPCConfig

    mpc = JointSpaceMPC(lim, MPCConfig(core=core))
    times = []
    for k, x in enumerate(states):
        ref = q_all[k + 1:k + 1 + MPC_HORIZON]
        s0 = time.perf_counter()
        mpc.step(x, ref)
        times.append(time.perf_counter() - s0)
    return _stats(times)


def _first_step(lim: Any, q_all: Any) -> tuple[float, float]:
    """The first step after construction, and the same step after resets: medians [s].

    The first step of the stress run starts every joint from an empty working set towards a
    far target (the run's costliest kind of step), so it is compared with itself, repeated.
    """
    from viability.mpc import JointSpaceMPC, MPCConfig

    n, N = lim.n, MPC_HORIZON
    x, ref = np.concatenate([q_all[0], np.zeros(n)]), q_all[1:1 + N]
    firsts, again = [], []
    for _ in range(3):  # three fresh controllers: their first steps, then the same again
        mpc = JointSpaceMPC(lim, MPCConfig(core="compiled"))
        s0 = time.perf_counter()
        mpc.step(x, ref)
        firsts.append(time.perf_counter() - s0)
        for _ in range(3):
            mpc.reset()
            s0 = time.perf_counter()
            mpc.step(x, ref)
            again.append(time.perf_counter() - s0)
    first = float(np.median(firsts))
    return first, float(np.median(again))


def format_realtime(d: dict[str, Any]) -> list[str]:
    """Lines of the real-time table."""
    s = d["stress"]

    def us(v: float) -> str:
        return f"{v * 1e6:.1f} µs"

    lines = [f"stress ({s['steps']} steps x {s['repeats']}, interleaved with the Python step "
             f"on the same states):",
             f"   compiled: median {us(s['median_s'])}, p99 {us(s['p99_s'])}, max "
             f"{us(s['max_s'])} (CPU p99 {us(s['cpu_p99_s'])})",
             f"   python:   median {us(s['python_median_s'])}, p99 {us(s['python_p99_s'])}, "
             f"max {us(s['python_max_s'])} (CPU p99 {us(s['python_cpu_p99_s'])})",
             f"   DAQP's own C time (floor): median {us(s['floor_median_s'])}, p99 "
             f"{us(s['floor_p99_s'])}",
             f"   ratios: median {s['median_ratio']:.2f}x (target <= "
             f"{TARGETS['median_ratio']}), p99 {s['p99_ratio']:.2f}x (<= "
             f"{TARGETS['p99_ratio']}), max {s['max_ratio']:.2f}x; median / floor "
             f"{s['floor_ratio']:.2f}x (<= {TARGETS['floor_ratio']}); CPU p99 "
             f"{s['cpu_p99_ratio']:.2f}x",
             f"   first step after construction {us(s['first_step_s'])}, the same step again "
             f"(after reset) {us(s['first_step_again_s'])}: {s['first_step_ratio']:.2f}x",
             f"   fallbacks {s['fallback_steps']} (python {s['python_fallback_steps']}); "
             f"steps handed to the Python path {s.get('python_steps', 0)}; "
             f"max |u_compiled - u_python| {s['max_abs_du']:.3g}; same statuses "
             f"{s['same_status']}"]
    fresh = d.get("fresh_process", {})
    if "error" in fresh:
        lines.append(f"   construction in a fresh process: {fresh['error']}")
    else:
        lines.append(f"   fresh process: import viability {fresh['import_s'] * 1e3:.0f} ms, "
                     f"construct (kernels from the cache, the step run 4 times, then reset) "
                     f"{fresh['construct_s'] * 1e3:.0f} ms")
    lines.append(f"   alone (the same states, nothing between the steps): compiled median "
                 f"{us(s['alone_median_s'])}, p99 {us(s['alone_p99_s'])}; python median "
                 f"{us(s['python_alone_median_s'])}, p99 {us(s['python_alone_p99_s'])}")
    lines.append(f"   in this process: first construction "
                 f"{d['construct_first_in_process_s'] * 1e3:.1f} ms (numba's import and the "
                 f"kernels' load where no part loaded them before), next "
                 f"{d['construct_warm_s'] * 1e3:.1f} ms; the Python path "
                 f"{d['construct_python_s'] * 1e3:.1f} ms")
    if "onestep7_s" in d:
        lines.append(f"one-step bounds (StepBounds.acceleration_box), the Panda's 7 joints: "
                     f"compiled {us(d['onestep7_s'])}, Python {us(d['onestep7_python_s'])} "
                     f"({d['onestep7_ratio']:.1f}x); equal on {d['onestep7_checked']} states")
    j = d.get("jerk")
    if j:
        c = j["control"]
        lines.append(f"jerk MPC, Panda, T = 1 ms (construction {j['construct_s']:.1f} s): "
                     f"compiled median {us(j['median_s'])}, p99 {us(j['p99_s'])}, max "
                     f"{us(j['max_s'])}; Python median {us(j['python_median_s'])}, p99 "
                     f"{us(j['python_p99_s'])}; a fixed workload beside each step: p99 "
                     f"{us(c['p99_s'])}, max {us(c['max_s'])}")
    return lines
