"""The one-step guarantee over the whole supported numeric range, judged exactly.

Run: `python benchmarks/range_sweep.py [--quick] [--cases N] [--seed S] [--h H] [--json FILE]`.

Draws random limits over the whole supported range as the campaign does
(:func:`viability.lab.campaign.cases.draw_limits`: log-uniform magnitudes, offsets up to the
largest supported position, ranges down to 2^20 ulps, short and asymmetric joints), periods
log-uniform in 1e-6..10 s (``draw_period``), 2..50 sides and both integration schemes; builds
the sampled polygon (or records the refusal and its CPU time); probes the admissible interval
of states on the boundary of the certified set (vertices and edge points of ``A x ≤ b + 2h``)
at both ends and the midpoint; and runs closed loops of ``safe_input`` with random wishes
(:mod:`viability.lab.campaign.sweep`). Every judgement is exact
(:mod:`viability.lab.campaign.oracle`).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from viability.lab.campaign.cases import draw_limits, draw_period
from viability.lab.campaign.sweep import Counts, check_case


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--h", type=int, default=0, help="fixed sides (0: random 2..50)")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--quick", action="store_true", help="10 cases of 50 steps")
    ap.add_argument("--json", type=str, default="", help="also write the counts to this file")
    args = ap.parse_args()
    if args.quick:
        args.cases, args.steps = 10, 50
    total = Counts()
    t0 = time.time()
    for i in range(args.cases):
        rng = np.random.default_rng([args.seed, i])  # case i is the same whatever came before
        lim = draw_limits(rng)
        T = draw_period(rng)
        h = args.h or (50 if rng.random() < 0.3 else int(rng.integers(2, 51)))
        scheme = "acceleration" if rng.random() < 0.5 else "velocity"
        c = check_case(lim, h, T, scheme, rng, steps=args.steps)
        total.merge(c)
        if c.empty or c.bad_ends or c.bad_steps or c.other_errors or c.refused_slow:
            print(f"case {i}: h={h} T={T:.3g} {scheme} {lim.as_array().tolist()} -> "
                  f"empty={c.empty} ends={c.bad_ends} steps={c.bad_steps} "
                  f"err={c.other_errors} slow={c.refused_slow} {c.messages}", flush=True)
    out = total.summary()
    out["wall_s"] = time.time() - t0
    print(json.dumps(out, indent=1))
    msgs: dict[str, int] = {}
    for m in total.messages:
        key = m[:70]
        msgs[key] = msgs.get(key, 0) + 1
    for k, v in sorted(msgs.items(), key=lambda kv: -kv[1])[:8]:
        print(f"{v:5d}  {k}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
