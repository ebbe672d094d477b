#!/usr/bin/env python3
"""The Python module's loader benchmark: a list's crops iterated from Python against GROP's C++
loader on the same list, same machine (docs/python.md, "Speed").

Python side: `for s in pairs.samples()` over the whole list, touching both crops' arrays, one
thread. C++ side: tests/grop/runner_bench.cc's BM_LoadCrops (Google Benchmark), the same two
MakeViewInput calls per pair, run on the same list through GROP_BENCH_PAIRS. The two alternate,
ROUNDS times each, so that a change in the machine's load hits both; each side's figure is its
median round, in pairs per second.

Usage: PYTHONPATH=build/python python3 python/bench_crops.py LIST.json
           [--cpp build/tests/grop_runner_bench] [--rounds 5]
  LIST: for the synthetic 200-pair list of the runner benchmark, write it first with
  GROP_BENCH_DIR=DIR build/tests/grop_runner_bench --benchmark_filter=BM_LoadCrops (DIR/pairs.json).
"""
import argparse
import json
import os
import statistics
import subprocess
import time

import grop


def python_round(pairs):
    t0 = time.perf_counter()
    n = 0
    for s in pairs.samples():
        s.reference.crop.shape, s.query.crop.shape  # the arrays a user's code reads
        n += 1
    return n / (time.perf_counter() - t0)


def cpp_round(binary, list_path):
    env = dict(os.environ, GROP_BENCH_PAIRS=os.path.abspath(list_path))
    out = subprocess.run([binary, "--benchmark_filter=BM_LoadCrops", "--benchmark_format=json",
                          "--benchmark_min_time=0.01"], env=env, capture_output=True, text=True,
                         check=True).stdout
    (b,) = [b for b in json.loads(out)["benchmarks"] if b["name"].startswith("BM_LoadCrops")]
    return b["items_per_second"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("list")
    ap.add_argument("--cpp", help="grop_runner_bench, to time the C++ loader on the same list")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    pairs = grop.load_pairs(args.list)
    python_round(pairs)  # warm the page cache and the allocator, as the C++ side's first run does
    py, cpp = [], []
    for _ in range(args.rounds):
        if args.cpp:
            cpp.append(cpp_round(args.cpp, args.list))
        py.append(python_round(pairs))
    print("list: %s (%d pairs), %s" % (pairs.name, len(pairs), grop.version()))
    print("python grop.PairList.samples(): %.1f pairs/s (median of %d rounds: %s)"
          % (statistics.median(py), len(py), ", ".join("%.1f" % v for v in py)))
    if cpp:
        print("C++ BM_LoadCrops (MakeViewInput): %.1f pairs/s (median of %d rounds: %s)"
              % (statistics.median(cpp), len(cpp), ", ".join("%.1f" % v for v in cpp)))
        print("python / C++: %.1f%%" % (100 * statistics.median(py) / statistics.median(cpp)))


if __name__ == "__main__":
    main()
