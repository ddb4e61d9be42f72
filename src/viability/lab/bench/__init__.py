"""Benchmarks: every figure measured in one run, beside its baseline, naming the machine.

Part of the lab (it imports :mod:`viability.mpc`, :mod:`viability.lab.paper` and the optional
``cvxpy``/``casadi`` lazily); ``viability bench`` runs it. Parts (:data:`PARTS`):

* ``polygon`` (:mod:`~viability.lab.bench.polygon`): closed form vs SLSQP on Eq. 23 (20 random
  starts, and one good start), the vectorised batch;
* ``mpc``: the stress test of both backends (:mod:`~viability.lab.bench.stress`), ours vs cvxpy
  with Parameters (:mod:`~viability.lab.bench.vs_cvxpy`), DAQP's iterations, shift, screening and
  worst-case step (:mod:`~viability.lab.bench.solver`), the step profile
  (:mod:`~viability.lab.bench.profile`);
* ``scaling`` (:mod:`~viability.lab.bench.scaling`): n = 6…48, every joint constrained;
* ``quality`` (:mod:`~viability.lab.bench.quality`): tracking vs the full-preview optimum and the
  exact NMPC;
* ``onestep`` (:mod:`~viability.lab.bench.onestep`): the one-step robot bounds;
* ``batch`` (:mod:`~viability.lab.bench.batch`): the batch filter on many robots at once
  (numpy, PyTorch, JAX) against a plain clip;
* ``realtime`` (:mod:`~viability.lab.bench.realtime`): the compiled MPC step against today's
  Python step, interleaved on the stress states, and DAQP's own C time (the floor);
* ``jerk`` (:mod:`~viability.lab.bench.jerk`): jerk-limited joints (volume, Ruckig, klimits, the
  Panda demo); full runs only.

:mod:`~viability.lab.bench.runner` runs them into one JSON object (``viability bench --json``),
naming the machine, the start and end of the run and the load; :mod:`~viability.lab.bench.results`
writes it as a results file (``viability bench --out FILE.json``) and
:mod:`~viability.lab.bench.markdown` renders that file as the performance page (``viability bench
--markdown FILE.json``); :mod:`~viability.lab.bench.blas` runs the BLAS libraries single-threaded
while measuring.
"""

from viability.lab.bench.machine import machine_info, machine_line
from viability.lab.bench.runner import (
    FULL,
    PARTS,
    QUICK,
    SMOKE,
    Sizes,
    available_parts,
    format_report,
    run_benchmarks,
    script_main,
)

__all__ = ["FULL", "PARTS", "QUICK", "SMOKE", "Sizes", "available_parts", "format_report",
           "machine_info", "machine_line", "run_benchmarks", "script_main"]
