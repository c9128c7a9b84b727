#!/usr/bin/env python3
"""Markdown tables from clrender_bench's JSON output (the medians of a
--benchmark_repetitions run), as docs/performance.md shows them.

    python3 tools/bench/summarize.py bench.json [--filter REGEX]
"""
import argparse
import json
import re
import sys


def rows(path, pattern):
    with open(path) as f:
        data = json.load(f)
    aggregated = any(b.get("run_type") == "aggregate" for b in data["benchmarks"])
    for b in data["benchmarks"]:
        if aggregated and b.get("aggregate_name") != "median":
            continue
        name = re.sub(r"/(min_time:[^/]*|manual_time|real_time)", "", b["run_name"])
        if pattern and not re.search(pattern, name):
            continue
        yield name, b


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("json")
    parser.add_argument("--filter", default="", help="regular expression on the names")
    args = parser.parse_args()
    try:
        table = list(rows(args.json, args.filter))
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"{args.json}: not a clrender_bench JSON file ({e})")
    print("| benchmark | time | Msamples/s | Msamples per CPU-s |")
    print("|---|---:|---:|---:|")
    for name, b in table:
        rate = b.get("items_per_second")
        cpu = b.get("samples_per_cpu_s")
        fmt = lambda v: f"{v / 1e6:.1f}" if v else ""
        print(f"| {name} | {b['real_time']:.2f} {b['time_unit']} | {fmt(rate)} | {fmt(cpu)} |")


if __name__ == "__main__":
    main()
