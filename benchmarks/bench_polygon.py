"""Polygon solver: closed form vs multistart SLSQP on Eq. 23 (fair and paper baselines).

Run: `python benchmarks/bench_polygon.py [--quick] [--json] [--out FILE.json]`.
"""

from viability.lab.bench import script_main

if __name__ == "__main__":
    script_main(__doc__.splitlines()[0], parts=("polygon",))
