"""Many robots at once: the batch filter vs a plain clip, numpy / PyTorch / JAX.

Run: `python benchmarks/batch.py [--quick] [--json] [--out FILE.json]` (the same as
`viability bench --only batch`).
"""

from viability.lab.bench import script_main

if __name__ == "__main__":
    script_main(__doc__.splitlines()[0], parts=("batch",))
