#!/usr/bin/env python3
"""The table of an A/B run (tools/bench/ab.sh): per benchmark the median
over rounds of samples per second (and per CPU-second) for A and B, and the
ratios B / A.

    python3 tools/bench/ab_summary.py OUT_DIR
"""
import glob
import json
import os
import re
import statistics
import sys


def load(paths):
    rates = {}
    for path in paths:
        with open(path) as f:
            for b in json.load(f)["benchmarks"]:
                if b.get("run_type") == "aggregate":
                    continue
                name = re.sub(r"/(min_time:[^/]*|manual_time|real_time)", "", b["name"])
                rates.setdefault(name, []).append(
                    (b.get("items_per_second", 0.0), b.get("samples_per_cpu_s", 0.0),
                     b.get("real_time", 0.0)))
    return rates


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    a = load(sorted(glob.glob(os.path.join(out, "a_*.json"))))
    b = load(sorted(glob.glob(os.path.join(out, "b_*.json"))))
    print("| benchmark | rounds | A Msamples/s | B Msamples/s | B / A | B / A per CPU-s | A ms | B ms |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name in sorted(a):
        if name not in b:
            continue
        med = lambda rows, i: statistics.median(r[i] for r in rows)
        ra, rb = med(a[name], 0), med(b[name], 0)
        ca, cb = med(a[name], 1), med(b[name], 1)
        ta, tb = med(a[name], 2), med(b[name], 2)
        print(f"| {name} | {len(a[name])} | {ra / 1e6:.1f} | {rb / 1e6:.1f} | {rb / ra:.3f} | "
              f"{(cb / ca) if ca else float('nan'):.3f} | {ta:.1f} | {tb:.1f} |")


if __name__ == "__main__":
    main()
