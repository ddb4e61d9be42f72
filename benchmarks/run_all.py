"""All benchmarks in one run (same as `viability bench`).

Run: `python benchmarks/run_all.py [--quick] [--json] [--out FILE.json]`.
"""

from viability.lab.bench import script_main

if __name__ == "__main__":
    script_main(__doc__.splitlines()[0])
