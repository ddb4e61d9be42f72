"""Quality: tracking vs the full-preview optimum and the exact NMPC (N = 20, 90).

Run: `python benchmarks/bench_quality.py [--quick] [--json] [--out FILE.json]`.
"""

from viability.lab.bench import script_main

if __name__ == "__main__":
    script_main(__doc__.splitlines()[0], parts=("quality",))
