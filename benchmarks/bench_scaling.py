"""Scaling: step time against the number of joints, every joint constrained, both backends.

Run: `python benchmarks/bench_scaling.py [--quick] [--json] [--out FILE.json]`.
"""

from viability.lab.bench import script_main

if __name__ == "__main__":
    script_main(__doc__.splitlines()[0], parts=("scaling",))
