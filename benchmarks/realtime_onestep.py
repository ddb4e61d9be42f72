"""The compiled one-step core at 1 kHz: StepBounds for the Panda, the jerk MPC's step.

Run: `python benchmarks/realtime_onestep.py [--quick] [--json]` (the figures of
`viability.lab.bench.realtime_onestep`, each beside the Python path of the same run).
"""

import argparse
import json

from viability.lab.bench.realtime_onestep import format_realtime_onestep, run_realtime_onestep

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="fewer calls and steps (about a minute)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    args = parser.parse_args()
    result = run_realtime_onestep(quick=args.quick)
    print(json.dumps(result, indent=2) if args.json else format_realtime_onestep(result))
