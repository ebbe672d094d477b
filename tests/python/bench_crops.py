#!/usr/bin/env python3
"""The Python module's loader benchmark: a list's crops iterated from Python against GROP's C++
loader on the same list, same machine (docs/python.md, "Speed").

Python side: `for s in pairs.samples()` over the whole list, touching both crops' arrays, one
thread. C++ side: tests/grop/runner_bench.cc's BM_LoadCrops (Google Benchmark), the same two
MakeViewInput calls per pair, run on the same list through GROP_BENCH_PAIRS. The two alternate,
ROUNDS times each, so that a change in the machine's load hits both; each side's figure is its
median round, in pairs per second.

Usage: PYTHONPATH=build/python python3 tests/python/bench_crops.py LIST.json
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
    """(pairs per second of wall time, pairs per second of this process's CPU time)."""
    t0, c0 = time.perf_counter(), time.process_time()
    n = 0
    for s in pairs.samples():
        s.reference.crop.shape, s.query.crop.shape  # the arrays a user's code reads
        n += 1
    return n / (time.perf_counter() - t0), n / (time.process_time() - c0)


def cpp_round(binary, list_path):
    env = dict(os.environ, GROP_BENCH_PAIRS=os.path.abspath(list_path))
    out = subprocess.run([binary, "--benchmark_filter=BM_LoadCrops", "--benchmark_format=json",
                          "--benchmark_min_time=0.01"], env=env, capture_output=True, text=True,
                         check=True).stdout
    (b,) = [b for b in json.loads(out)["benchmarks"] if b["name"].startswith("BM_LoadCrops")]
    assert b["time_unit"] == "ms"
    pairs = b["items_per_second"] * b["real_time"] / 1000  # per iteration (one pass of the list)
    return b["items_per_second"], pairs / (b["cpu_time"] / 1000)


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

    def line(name, rounds):
        wall, cpu = [r[0] for r in rounds], [r[1] for r in rounds]
        print("%s: %.1f pairs/s wall, %.1f pairs per CPU second (medians of %d rounds; wall: %s)"
              % (name, statistics.median(wall), statistics.median(cpu), len(rounds),
                 ", ".join("%.1f" % v for v in wall)))
    line("python grop.PairList.samples()", py)
    if cpp:
        line("C++ BM_LoadCrops (MakeViewInput)", cpp)
        for k, what in ((0, "wall"), (1, "CPU")):
            print("python / C++ (%s): %.1f%%" % (what, 100 * statistics.median(r[k] for r in py)
                                                 / statistics.median(r[k] for r in cpp)))


if __name__ == "__main__":
    main()
