"""Jerk-limited viability, measured: volume vs facets, Ruckig agreement, klimits, demo, times.

Run: ``python benchmarks/bench_jerk.py [--quick] [--json out.json]``. Prints markdown tables
with the machine and the date (:mod:`viability.bench.jerk`). Needs the ``jerk`` extra
(ruckig, klimits) and ``mpc``.
"""

from __future__ import annotations

import argparse
import datetime
import json

from viability.bench.jerk import bench_jerk, format_jerk
from viability.bench.machine import machine_info, machine_line


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer states, steps and members")
    ap.add_argument("--json", default=None, help="also write the results to this file")
    args = ap.parse_args()
    info = machine_info()
    now = datetime.datetime.now(datetime.UTC)
    print(f"machine: {machine_line(info)}  \ndate: {now:%Y-%m-%d %H:%M} UTC\n")
    out = {"machine": info, "date": now.isoformat(), **bench_jerk(quick=args.quick)}
    print("\n".join(format_jerk(out)))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2, default=str)


if __name__ == "__main__":
    main()
