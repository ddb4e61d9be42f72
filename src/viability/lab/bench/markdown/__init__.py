"""The performance page: a results file of ``viability bench`` rendered as Markdown.

:func:`render_markdown` is a pure function of the result (no clock, no machine, no file): the
page is regenerable byte for byte from the JSON (``viability bench --markdown RESULTS.json
--out PAGE.md``). It opens with the run (its command, start and end in UTC, quick or full),
the machine (CPU, logical cores, platform, Python, library versions, BLAS threads) and the
load average at start and end, then gives one section per part the result holds, in run order
(a part that did not run is left out; one that failed shows its message):

* ``polygon``: the closed form against SLSQP on Eq. 23;
* ``mpc``: the stress test against the OSQP backend, ours against cvxpy with Parameters,
  DAQP's variants, iterations and worst case, the step profile;
* ``scaling``: step time against the number of joints, against OSQP;
* ``quality``: tracking RMS against the full-preview optimum and the exact NMPC;
* ``onestep``: the one-step robot bounds against a per-joint loop;
* ``batch``: the batch safety filter against a plain clip, per array library and batch size;
* ``realtime``: the compiled MPC step against the Python step (DAQP's C time as the floor,
  start-up), the compiled one-step bounds, and in a full run the compiled jerk MPC beside a
  fixed workload;
* ``jerk``: jerk-limited joints (volume, Ruckig, klimits, the Panda demo);

then the targets met or missed, and *Where we lose*: statements computed from the numbers of
the result only (a baseline that is faster or more accurate, fallbacks, the cost of screening,
the load), each present only when the numbers say so. Each row shows ours, the baseline and
their ratio from the same run; times are wall-clock medians unless a column says otherwise.
"""

from __future__ import annotations

from .page import render_markdown

__all__ = ["render_markdown"]
