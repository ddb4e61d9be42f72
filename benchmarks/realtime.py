"""Real time: the compiled MPC step vs today's Python step, interleaved, and DAQP's own C time.

Run: `python benchmarks/realtime.py [--quick] [--json] [--out FILE.json]` (the same as
`viability bench --only realtime`). Needs the ``fast`` extra (numba, daqp 0.11.0).
"""

from viability.lab.bench import script_main

if __name__ == "__main__":
    script_main(__doc__.splitlines()[0], parts=("realtime",))
