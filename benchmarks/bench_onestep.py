"""One-step robot bounds (issue 11, item 3): StepBounds vs looping admissible_interval.

Run: `.venv/bin/python benchmarks/bench_onestep.py [--quick] [--json]`.
"""

import argparse
import json

from viability.bench.onestep import format_onestep, run_onestep

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer calls and rounds")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    result = run_onestep(quick=args.quick)
    print(json.dumps(result, indent=2) if args.json else format_onestep(result))
