"""The MPC stress benchmark: every backend side by side on one hard closed loop.

Scenario (:func:`~viability.lab.bench.scenario.stress_reference`): the UR10's six joints with the
paper's limits, polygons ``h = 4``, ``N = 20``, ``T = 8 ms`` (the default
:class:`~viability.mpc.MPCConfig`), each joint's reference jumping every 0.4 s to a random
target (a third beyond the position limits), 1,500 steps, exact double-integrator plant,
fixed seed. The backends run **interleaved** in one process
(:func:`~viability.lab.bench.closed_loop.run_loops`), each on its own plant, so their ratios are
measured under the same load. Reported per backend: median, p99 and max wall time of the whole
``step`` call, CPU time, fallback and infeasible steps, and the worst violation at and between
samples (:mod:`viability.lab.campaign`'s oracle, any excess > 0). Beside them, the machine's
own jitter at the median of the default backend's run alone
(:func:`~viability.lab.bench.timing.fixed_work_jitter`): the p99 over the median of identical
work, the floor under the step's own p99/median.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from viability.lab.bench.closed_loop import LoopRecord, mpc_step_fn, run_loops
from viability.lab.bench.scenario import STRESS_SEED, STRESS_STEPS, stress_reference
from viability.lab.bench.timing import fixed_work_jitter
from viability.limits import RobotLimits
from viability.paper import MPC_HORIZON, MPC_PERIOD, ur10_limits

__all__ = ["BACKENDS", "bench_stress", "our_mpc", "scenario_info", "side_by_side",
           "stress_runs"]

#: The backends compared.
BACKENDS: tuple[str, ...] = ("daqp", "osqp")


def our_mpc(limits: RobotLimits, **config: Any) -> Any:
    """:class:`~viability.mpc.JointSpaceMPC` with the default configuration and ``config``."""
    from viability.mpc import JointSpaceMPC, MPCConfig

    return JointSpaceMPC(limits, MPCConfig(**config))


def stress_runs(configs: dict[str, dict[str, Any]], limits: RobotLimits | None = None,
                steps: int = STRESS_STEPS, beyond: bool = False,
                seed: int = STRESS_SEED) -> dict[str, LoopRecord]:
    """Run MPCs of the given configurations interleaved on the stress scenario.

    Args:
        configs: Name -> :class:`~viability.mpc.MPCConfig` fields.
        limits: Robot limits (default the UR10's).
        steps: Steps.
        beyond: Every target beyond a limit (see :func:`stress_reference`).
        seed: Seed of the targets.

    Returns:
        Name -> :class:`~viability.lab.bench.closed_loop.LoopRecord`.
    """
    lim = ur10_limits() if limits is None else limits
    ref = stress_reference(lim, steps, MPC_HORIZON, MPC_PERIOD, seed, beyond)
    fns = {name: mpc_step_fn(our_mpc(lim, **cfg)) for name, cfg in configs.items()}
    return run_loops(fns, ref, lim, MPC_PERIOD, MPC_HORIZON)


def scenario_info(steps: int, beyond: bool = False) -> dict[str, Any]:
    """JSON-ready description of the stress scenario."""
    return {"robot": "UR10, paper limits (Eqs. 31-32)", "sides": 4, "horizon": MPC_HORIZON,
            "period_s": MPC_PERIOD, "steps": steps, "jump_s": 0.4, "seed": STRESS_SEED,
            "targets": ("beyond a limit, 1.05-1.5 half-ranges from the midpoint" if beyond
                        else "uniform in +-1.5 half-ranges around the midpoint"),
            "plant": "exact double integrator", "order": "backends interleaved step by step"}


def side_by_side(limits: RobotLimits | None = None, steps: int = STRESS_STEPS,
                 slow_steps: int | None = None, backends: Sequence[str] = BACKENDS,
                 beyond: bool = False) -> dict[str, Any]:
    """Every backend on the stress scenario, interleaved, JSON-ready.

    Args:
        limits: Robot limits (default the UR10's).
        steps: Steps of the default backend's run (``backends[0]``).
        slow_steps: Steps of the side-by-side run of every backend (default ``steps``; a
            smaller value for a quick run, since OSQP's step is far slower).
        backends: Backend names, the default first.
        beyond: Every target beyond a limit.

    Returns:
        ``{"<backend>": summary, …, "<default>_alone": summary, "side_by_side_steps": m,
        "p99_ratio": {other: p99(other) / p99(default)}, "median_ratio": …,
        "cpu_p99_ratio": …}``. ``<backend>`` is the side-by-side run (every backend
        interleaved step by step, ``m`` steps); ``<default>_alone`` the default backend run
        alone right after it for ``steps`` (nothing else between its steps: what a user
        sees; interleaving with a slow solver costs the fast one cache misses). When
        ``m < steps``, ``<default>`` is the run alone and the short side-by-side run is
        ``<default>_side_by_side``. Each summary is
        :meth:`~viability.lab.bench.closed_loop.LoopRecord.summary` (``median_s``, ``p99_s``,
        ``max_s``, ``cpu_p99_s``, ``fallback_steps``, ``infeasible_steps``,
        ``max_violation``, …). The ratios come from the side-by-side run.
    """
    m = steps if slow_steps is None else min(slow_steps, steps)
    runs = stress_runs({b: {"solver": b} for b in backends}, limits, m, beyond)
    side = {b: r.summary() for b, r in runs.items()}
    out: dict[str, Any] = {"side_by_side_steps": m, **side}
    first = backends[0]
    alone = stress_runs({first: {"solver": first}}, limits, steps, beyond)[first].summary()
    out[f"{first}_alone"] = alone
    if m < steps:
        out[first] = alone
        out[f"{first}_side_by_side"] = side[first]
    for key in ("p99", "median", "cpu_p99"):
        out[f"{key}_ratio"] = {b: side[b][f"{key}_s"] / side[first][f"{key}_s"]
                               for b in backends[1:]}
    return out


def bench_stress(steps: int = STRESS_STEPS, slow_steps: int | None = None,
                 backends: Sequence[str] = BACKENDS) -> dict[str, Any]:
    """The stress table (module docstring): :func:`side_by_side` on the UR10, described."""
    out = {"scenario": scenario_info(steps), **side_by_side(None, steps, slow_steps, backends)}
    first = out.get(f"{backends[0]}_alone", out[backends[0]])  # what a user sees
    jitter = fixed_work_jitter(first["median_s"], max(100, steps))
    out["machine_jitter"] = jitter
    out["p99_over_median"] = {"ours": first["p99_s"] / first["median_s"],
                              "fixed_work": jitter["p99_over_median"]}
    return out
