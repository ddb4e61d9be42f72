"""One-step robot bounds: StepBounds vs looping admissible_interval over the joints.

Run: `python benchmarks/bench_onestep.py [--quick] [--json] [--out FILE.json]` (the same as
`viability bench --only onestep`).
"""

from viability.lab.bench import script_main

if __name__ == "__main__":
    script_main(__doc__.splitlines()[0], parts=("onestep",))
