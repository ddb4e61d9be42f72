"""MPC: stress test of both backends, vs cvxpy + Parameters, DAQP figures, step profile.

Run: `python benchmarks/bench_mpc.py [--quick] [--json] [--out FILE.json]`.
"""

from viability.lab.bench import script_main

if __name__ == "__main__":
    script_main(__doc__.splitlines()[0], parts=("mpc",))
