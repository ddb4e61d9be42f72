"""Jerk-limited joints: volume vs facets, Ruckig agreement, klimits, the Panda demo, times.

Run: `python benchmarks/bench_jerk.py [--quick] [--json] [--out FILE.json]` (the same as
`viability bench --only jerk`). Needs the ``jerk`` extra (ruckig, klimits) and ``mpc``.
"""

from viability.lab.bench import script_main

if __name__ == "__main__":
    script_main(__doc__.splitlines()[0], parts=("jerk",))
