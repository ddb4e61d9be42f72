r"""Many robots at once: :class:`~viability.certify.batch.BatchStepBounds` against a plain clip.

The setting: the Panda's seven arm joints (:func:`viability.lab.demos.ik.panda_constraints`,
``h = 4``, ``T = 8 ms``, acceleration scheme), a batch of ``B`` robots whose stacked states
are drawn inside the certified sets, and wished accelerations up to 1.5 times the limits.
One step is :meth:`~viability.certify.batch.BatchStepBounds.project_acceleration` (the
certified box of every joint of every robot, the actions clipped to it, the braking law
where a box is empty); the baseline is what robot learning does by hand, ``clip(u, a_min,
a_max)``, in the same library on the same arrays. For each library (numpy; PyTorch eager on
the CPU and JAX under ``jax.jit`` where installed, in float64) and batch size, both are
timed in the same process, rounds of the two interleaved, PyTorch on one thread (as the
BLAS of the other parts: on a shared machine its thread pool only adds contention), and the
figure is the median over rounds of the mean time per step:

* ``<library>.<B>.step_s``, ``clip_s`` [s]; ``joint_steps_per_s`` = ``7 B / step_s``;
  ``clip_ratio`` = ``step_s / clip_s``;
* ``<library>.clip_ratio``: that of the largest batch run (4,096 in a quick run).

``numpy`` is what a numpy user gets by default: the compiled numpy path where numba loads
(:mod:`viability.certify.batch_compiled`; ``numpy.path`` says ``"compiled"``, else
``"array API"``); ``numpy_array_api`` is the array-API path on numpy
(``VIABILITY_CORE=python``), timed in the same rounds' run, for comparison.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from viability.lab.bench.machine import machine_info

__all__ = ["SIZES", "TARGET_JOINT_STEPS", "format_batch", "run_batch"]

#: Batch sizes of a full run.
SIZES: tuple[int, ...] = (1, 16, 256, 4096, 65536)
#: Targets at 4,096 robots × 7 joints on numpy: joint-steps per second, step over clip.
TARGET_JOINT_STEPS, TARGET_CLIP_RATIO = 14e6, 1.5


def _median_times(fns: dict[str, Callable[[], Any]], budget_s: float,
                  rounds: int) -> dict[str, float]:
    """Median over ``rounds`` of the mean time per call [s]; the rounds interleave ``fns``."""
    for fn in fns.values():  # warm-up (and JAX's compilation)
        fn()
    t0 = time.perf_counter()
    next(iter(fns.values()))()
    once = max(time.perf_counter() - t0, 1e-7)
    number = max(1, min(10_000, int(budget_s / once)))
    times: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(rounds):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            times[name].append((time.perf_counter() - t0) / number)
    return {k: float(np.median(v)) for k, v in times.items()}


def _libraries() -> dict[str, Any]:
    """``{name: (to_array, step_of, clip_of)}`` of the libraries installed here."""
    libs: dict[str, Any] = {"numpy": (np.asarray, lambda f: f,
                                      lambda u, lo, hi: lambda: np.clip(u, lo, hi))}
    try:
        import torch

        libs["torch"] = (torch.asarray, lambda f: f,
                         lambda u, lo, hi: lambda: torch.clamp(u, lo, hi))
    except ImportError:
        pass
    try:
        import jax

        jax.config.update("jax_enable_x64", True)
        import jax.numpy as jnp

        def jit_step(f: Callable[..., Any]) -> Callable[..., Any]:
            g = jax.jit(f)
            return lambda *a: jax.block_until_ready(g(*a))

        def jit_clip(u: Any, lo: Any, hi: Any) -> Callable[[], Any]:
            g = jax.jit(jnp.clip)
            return lambda: jax.block_until_ready(g(u, lo, hi))

        libs["jax"] = (jnp.asarray, jit_step, jit_clip)
    except ImportError:
        pass
    return libs


def _torch_threads(k: int) -> int:
    """Set PyTorch's intra-op threads to ``k`` (one: as the BLAS of the other parts); the old."""
    import torch

    old = int(torch.get_num_threads())
    torch.set_num_threads(k)
    return old


def _one_library(bb: Any, states: np.ndarray, wishes: np.ndarray, run_sizes: tuple[int, ...],
                 budget: float, rounds: int, n: int, to_array: Any, step_of: Any,
                 clip_of: Any, lim: Any) -> dict[str, Any]:
    """Step and clip timed per batch size in one library (:func:`run_batch`)."""
    by: dict[str, Any] = {}
    a_lo, a_hi = to_array(lim.a_min), to_array(lim.a_max)
    step = step_of(bb.project_acceleration)
    for B in run_sizes:
        x, u = to_array(states[:B]), to_array(wishes[:B])
        def one_step(x: Any = x, u: Any = u) -> Any:
            return step(x, u)

        med = _median_times({"step": one_step, "clip": clip_of(u, a_lo, a_hi)}, budget, rounds)
        by[str(B)] = {"step_s": med["step"], "clip_s": med["clip"],
                      "joint_steps_per_s": n * B / med["step"],
                      "clip_ratio": med["step"] / med["clip"]}
    by["clip_ratio"] = by[str(run_sizes[-1])]["clip_ratio"]
    return by


def run_batch(quick: bool = False, sizes: tuple[int, ...] | None = None,
              seed: int = 0) -> dict[str, Any]:
    """Run the benchmark (module docstring); JSON-ready result.

    Args:
        quick: Batches of 1, 256 and 4,096 robots, 3 rounds of about 20 ms each (instead of
            :data:`SIZES`, 7 rounds of 50 ms).
        sizes: Explicit batch sizes (overrides ``quick``'s).
        seed: Seed of the states and actions.

    Returns:
        ``machine``, the setting, and per library ``{"<B>": {"step_s", "clip_s",
        "joint_steps_per_s", "clip_ratio"}, "clip_ratio": …}`` (numpy also ``path``, and
        ``numpy_array_api`` beside it); ``target`` and ``met`` (numpy, 4,096 robots, where
        that size ran).
    """
    from viability._compiled import ENV
    from viability.certify.batch import BatchStepBounds
    from viability.lab.demos.ik import PERIOD, panda_constraints

    rc = panda_constraints("acceleration")
    lim = rc.description.robot_limits()
    bb = BatchStepBounds(rc.polygons, lim, PERIOD)
    old = os.environ.get(ENV)
    os.environ[ENV] = "python"
    try:
        bb_api = BatchStepBounds(rc.polygons, lim, PERIOD)
    finally:
        if old is None:
            del os.environ[ENV]
        else:
            os.environ[ENV] = old
    n = lim.n
    run_sizes = sizes if sizes is not None else (1, 256, 4096) if quick else SIZES
    budget, rounds = (0.02, 3) if quick else (0.05, 7)
    rng = np.random.default_rng(seed)
    pool: list[np.ndarray] = []
    while sum(len(p) for p in pool) < max(run_sizes):
        x = np.c_[rng.uniform(lim.q_min, lim.q_max, (4096, n)),
                  rng.uniform(lim.v_min, lim.v_max, (4096, n))]
        pool.append(x[bb.inside(x).all(axis=1)])
    states = np.concatenate(pool)
    wishes = rng.uniform(-1.5, 1.5, (len(states), n)) * np.maximum(-lim.a_min, lim.a_max)
    out: dict[str, Any] = {"machine": machine_info(), "robot": "panda (example-robot-data)",
                           "joints": n, "sides": rc.sides, "period": PERIOD,
                           "sizes": list(run_sizes), "rounds": rounds, "quick": quick}
    libs = _libraries()
    threads = _torch_threads(1) if "torch" in libs else None
    try:
        for name, (to_array, step_of, clip_of) in libs.items():
            out[name] = _one_library(bb, states, wishes, run_sizes, budget, rounds, n,
                                     to_array, step_of, clip_of, lim)
            if name == "numpy":
                out[name]["path"] = "compiled" if bb.compiled else "array API"
                out["numpy_array_api"] = _one_library(
                    bb_api, states, wishes, run_sizes, budget, rounds, n, to_array, step_of,
                    clip_of, lim)
                out["numpy_array_api"]["path"] = "array API"
    finally:
        if threads is not None:
            _torch_threads(threads)
    out["torch_threads"] = None if threads is None else 1
    ref = out["numpy"].get("4096")

    out["target"] = {"joint_steps_per_s": TARGET_JOINT_STEPS, "clip_ratio": TARGET_CLIP_RATIO}
    out["met"] = None if ref is None else {
        "joint_steps_per_s": ref["joint_steps_per_s"] >= TARGET_JOINT_STEPS,
        "clip_ratio": ref["clip_ratio"] <= TARGET_CLIP_RATIO}
    return out


def format_batch(result: dict[str, Any]) -> list[str]:
    """The benchmark as a table: per library and batch size, step, clip, joint-steps/s."""
    m = result["machine"]
    lines = [f"batch filter, {result['robot']}: {result['joints']} joints, h = "
             f"{result['sides']}, T = {result['period'] * 1e3:g} ms; project_acceleration vs "
             f"clip(u, a_min, a_max), median of {result['rounds']} rounds",
             f"machine: {m['cpu']}, {m['cores']} cores, load {m.get('load_average')}", "",
             f"{'library':<11} {'robots':>7} {'step [us]':>11} {'clip [us]':>10} "
             f"{'joint-steps/s':>14} {'step/clip':>10}", "-" * 68]
    for lib, label in (("numpy", "numpy"), ("numpy_array_api", "numpy (api)"),
                       ("torch", "torch"), ("jax", "jax")):
        by = result.get(lib)
        if not by:
            continue
        if lib == "numpy" and by.get("path") == "compiled":
            label = "numpy (jit)"
        for B in result["sizes"]:
            r = by[str(B)]
            lines.append(f"{label:<11} {B:>7,} {r['step_s'] * 1e6:>11.1f} "
                         f"{r['clip_s'] * 1e6:>10.1f} {r['joint_steps_per_s']:>14,.0f} "
                         f"{r['clip_ratio']:>9.1f}x")
    met = result.get("met")
    if met:
        t = result["target"]
        lines += ["", f"numpy, 4,096 robots: >= {t['joint_steps_per_s'] / 1e6:g} M "
                  f"joint-steps/s {'met' if met['joint_steps_per_s'] else 'MISSED'}; <= "
                  f"{t['clip_ratio']:g}x a clip {'met' if met['clip_ratio'] else 'MISSED'}"]
    return lines
