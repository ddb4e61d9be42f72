"""A long randomised campaign of the jerk tests' brute-force properties.

Run from the repository root: ``python benchmarks/campaign_jerk.py [--quick] [--json out.json]
[--examples N]``. Each property of ``tests/test_jerk_profile.py`` and
``tests/test_jerk_intervals.py`` that compares against a brute force (greedy simulation, LP,
Ruckig, dense sampling) is run with ``N`` hypothesis examples (default 500; 50 with
``--quick``) instead of the test suite's few.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from hypothesis import HealthCheck, settings

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests import test_jerk_intervals, test_jerk_profile

PROPERTIES = (
    (test_jerk_profile, "test_peak_gain_matches_a_brute_force_simulation_of_the_greedy_motion"),
    (test_jerk_profile, "test_no_admissible_motion_peaks_lower_than_peak_gain_lp_brute_force"),
    (test_jerk_profile, "test_time_optimal_stop_matches_ruckig_on_random_states"),
    (test_jerk_intervals, "test_limit_interval_is_exact_against_a_dense_brute_force"),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="50 examples per property")
    ap.add_argument("--examples", type=int, default=None, help="examples per property")
    ap.add_argument("--json", default=None, help="also write the results to this file")
    args = ap.parse_args()
    n = args.examples or (50 if args.quick else 500)
    out = []
    for module, name in PROPERTIES:
        test = getattr(module, name)
        # replace the test's own (small) settings for this run
        test._hypothesis_internal_use_settings = settings(
            max_examples=n, deadline=None, derandomize=True, database=None,
            suppress_health_check=list(HealthCheck))
        run = test
        t0 = time.perf_counter()
        try:
            run()
            verdict = "passed"
        except Exception as e:  # report, keep going
            first = (str(e).splitlines() or [""])[0][:300]
            verdict = f"FAILED: {type(e).__name__}: {first}"
        out.append({"property": name, "examples": n, "seconds": time.perf_counter() - t0,
                    "verdict": verdict})
        print(f"{name}: {n} examples, {out[-1]['seconds']:.1f} s, {verdict}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
