"""Timing of the one-step kernel's users, two source trees interleaved (ratios of medians).

Run: `python benchmarks/kernel_timing.py OLD_SRC NEW_SRC [BATCHES] [--quick] [--json FILE]`
(each a directory holding the `viability` package). One long-lived interpreter per tree; the
parent asks them in turn, old then new, for one batch of each measurement, so that both see
the same machine load. Each figure is the median over the batches of the per-call time of a
batch.
Measured: `StepBounds.acceleration_box` for the UR10 (4 sides, 8 ms), one-joint
`admissible_interval` and `safe_input`, `certify_polygon` at h = 4 and 50, and
`sampled_polygon` builds (cache cleared) at h = 4 and 50, for a UR10 joint and for a
reduced-speed joint (|q̇| ≤ 0.05 rad/s, 20 rad/s²).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

CHILD = r'''
import json, sys, time
import numpy as np
from viability.certify import (StepBounds, admissible_interval, certify_polygon, safe_input,
                               sampled_polygon)
from viability.certify.sampled import sampled_unchecked
from viability.limits import JointLimits
from viability.paper import ur10_limits
lim = ur10_limits()
sets = [sampled_polygon(j, 4, 0.008) for j in lim]
sb = StepBounds(sets, lim, 0.008)
rng = np.random.default_rng(0)
xs = [np.concatenate([rng.uniform(-1, 1, 6), rng.uniform(-0.5, 0.5, 6)]) for _ in range(200)]
j = lim.joint(1)
p4, p50 = sampled_polygon(j, 4, 0.008), sampled_polygon(j, 50, 0.008)
slow = JointLimits(q_min=-1.0, q_max=1.0, v_min=-0.05, v_max=0.05, a_min=-20.0, a_max=20.0)
x1 = np.array([0.3, 0.1])
def build(limits, h):
    sampled_unchecked.cache_clear()
    sampled_polygon(limits, h, 0.008)
it = iter(xs * 100000)
JOBS = {
    "stepbounds_box": (lambda: sb.acceleration_box(next(it)), 200),
    "admissible_1": (lambda: admissible_interval(sets[1], j, x1, 0.008), 50),
    "safe_input_1": (lambda: safe_input(sets[1], j, x1, 0.008, 1.0), 50),
    "certify_h4": (lambda: certify_polygon(p4, j, 0.008), 10),
    "certify_h50": (lambda: certify_polygon(p50, j, 0.008), 10),
    "build_h4": (lambda: build(j, 4), 3),
    "build_h50": (lambda: build(j, 50), 1),
    "build_slow_h4": (lambda: build(slow, 4), 1),
}
for f, n in JOBS.values():
    f()
print(json.dumps(list(JOBS)), flush=True)
for line in sys.stdin:
    f, n = JOBS[line.strip()]
    t = time.perf_counter()
    for _ in range(n):
        f()
    print((time.perf_counter() - t) / n, flush=True)
'''


def start(path: str) -> tuple[subprocess.Popen[str], list[str]]:
    env = dict(os.environ, PYTHONPATH=path)
    p = subprocess.Popen([sys.executable, "-c", CHILD], env=env, text=True,
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    assert p.stdout is not None
    return p, json.loads(p.stdout.readline())


def ask(p: subprocess.Popen[str], job: str) -> float:
    assert p.stdin is not None and p.stdout is not None
    p.stdin.write(job + "\n")
    p.stdin.flush()
    return float(p.stdout.readline())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old_src", help="directory holding the old `viability` package")
    ap.add_argument("new_src", help="directory holding the new `viability` package")
    ap.add_argument("batches", nargs="?", type=int, default=15, help="rounds (default 15)")
    ap.add_argument("--quick", action="store_true", help="3 rounds")
    ap.add_argument("--json", type=str, default="", help="also write the medians to this file")
    args = ap.parse_args()
    old_src, new_src = args.old_src, args.new_src
    batches = 3 if args.quick else args.batches
    (old, jobs), (new, _) = start(old_src), start(new_src)
    times: dict[str, dict[str, list[float]]] = {k: {"old": [], "new": []} for k in jobs}
    for _ in range(batches):
        for k in jobs:
            times[k]["old"].append(ask(old, k))
            times[k]["new"].append(ask(new, k))
    for p in (old, new):
        assert p.stdin is not None
        p.stdin.close()
        p.wait()
    out = {}
    for k in jobs:
        o, n = float(np.median(times[k]["old"])), float(np.median(times[k]["new"]))
        out[k] = {"old_s": o, "new_s": n, "ratio": n / o}
        print(f"{k:15s} old {o * 1e6:11.1f} us   new {n * 1e6:11.1f} us   new/old {n / o:.3f}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
