"""Timing of the one-step kernel's users, two source trees interleaved (ratios of medians).

Run: `python benchmarks/kernel_timing.py OLD_SRC NEW_SRC [ROUNDS]` (each a directory holding
the `viability` package). Each round runs a fresh interpreter per tree, old then new; every
figure is the median over its repetitions, then over the rounds. `StepBounds.acceleration_box`
for the UR10 (4 sides, 8 ms), one-joint `admissible_interval` and `safe_input`,
`certify_polygon` at h = 4 and 50, `sampled_polygon` builds (cache cleared) at h = 4 and 50
for a UR10 joint and for a reduced-speed joint.
"""
import json, os, subprocess, sys, time

CHILD = r'''
import json, time, numpy as np
from viability.paper import ur10_limits
from viability.certify import StepBounds, sampled_polygon, certify_polygon
from viability.certify.sampled import sampled_unchecked
lim = ur10_limits()
sets = [sampled_polygon(j, 4, 0.008) for j in lim]
sb = StepBounds(sets, lim, 0.008)
rng = np.random.default_rng(0)
xs = [np.concatenate([rng.uniform(-1, 1, 6), rng.uniform(-0.5, 0.5, 6)]) for _ in range(200)]
def med(f, reps, inner):
    out = []
    for _ in range(reps):
        t = time.perf_counter()
        for _ in range(inner): f()
        out.append((time.perf_counter() - t) / inner)
    return float(np.median(out))
res = {}
it = iter(xs * 1000)
res["stepbounds_box"] = med(lambda: sb.acceleration_box(next(it)), 31, 200)
j = lim.joint(1)
p4 = sampled_polygon(j, 4, 0.008); p50 = sampled_polygon(j, 50, 0.008)
from viability.certify import admissible_interval, safe_input
x1 = np.array([0.3, 0.1])
res["admissible_1"] = med(lambda: admissible_interval(sets[1], lim.joint(1), x1, 0.008), 21, 100)
res["safe_input_1"] = med(lambda: safe_input(sets[1], lim.joint(1), x1, 0.008, 1.0), 21, 100)
res["certify_h4"] = med(lambda: certify_polygon(p4, j, 0.008), 15, 20)
res["certify_h50"] = med(lambda: certify_polygon(p50, j, 0.008), 15, 20)
def build(h):
    sampled_unchecked.cache_clear(); sampled_polygon(j, h, 0.008)
res["build_h4"] = med(lambda: build(4), 7, 3)
slow = type(j)(q_min=-1.0, q_max=1.0, v_min=-0.05, v_max=0.05, a_min=-20.0, a_max=20.0)
def build_slow(h):
    sampled_unchecked.cache_clear(); sampled_polygon(slow, h, 0.008)
res["build_h50"] = med(lambda: build(50), 5, 1)
res["build_slow_h4"] = med(lambda: build_slow(4), 5, 1)
res["build_slow_h50"] = med(lambda: build_slow(50), 3, 1)
print(json.dumps(res))
'''

def run(path):
    env = dict(os.environ, PYTHONPATH=path)
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True)
    if out.returncode:
        raise SystemExit(out.stderr)
    return json.loads(out.stdout.strip().splitlines()[-1])

old, new = sys.argv[1], sys.argv[2]
rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 3
import numpy as np
acc = {"old": [], "new": []}
for _ in range(rounds):
    acc["old"].append(run(old)); acc["new"].append(run(new))
keys = acc["old"][0].keys()
for k in keys:
    o = float(np.median([r[k] for r in acc["old"]])); n = float(np.median([r[k] for r in acc["new"]]))
    print(f"{k:16s} old {o*1e6:10.1f} us  new {n*1e6:10.1f} us  new/old {n/o:.3f}")
