#!/usr/bin/env python3
"""Flat memory over a long list: runs each built-in method over a pair list in one `grop run`
process and reports its resident memory (VmRSS) after the first pairs (warm-up) and at the end.

    python3 scripts/memory_profile.py [--pairs pairs/lists/grop-synth-test.json] [--warmup 100]
        [--limit N | --limit-for M=N ...] [--threads 2] [--out out/memory] [METHOD ...]

For each method it starts `build/bin/grop run --method M --pairs LIST --out OUT/M.csv
--threads T [--limit N]`, samples /proc/PID/status every 0.2 s with the number of rows written
so far, and records RSS when the warm-up's rows are written and at the last sample before the
process ends (its VmHWM too). Growth = (end - warm-up) / warm-up. Writes OUT/memory.csv and
OUT/memory.md, and prints the table. Not a test: it measures (minutes to hours); the figures are
in docs/reliability.md with the command that made them.
"""
import argparse
import os
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
METHODS = ["identity", "random", "sparse", "dense", "inplane", "xfeat-lg", "xfeat-dense",
           "ours", "relpose", "regress"]


def status_kib(pid, key):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def rows(csv_path):
    try:
        with open(csv_path, "rb") as f:
            return max(0, f.read().count(b"\n") - 1)
    except OSError:
        return 0


def profile(grop, method, args):
    out_csv = os.path.join(args.out, method + ".csv")
    for f in (out_csv, out_csv[:-4] + ".json"):
        if os.path.exists(f):
            os.remove(f)
    cmd = [grop, "run", "--method", method, "--pairs", args.pairs, "--out", out_csv,
           "--threads", str(args.threads)]
    limit = args.limit_for.get(method, args.limit)
    if limit:
        cmd += ["--limit", str(limit)]
    t0 = time.time()
    p = subprocess.Popen(cmd, stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
    warm = last = hwm = None
    n = 0
    while p.poll() is None:
        rss = status_kib(p.pid, "VmRSS")
        h = status_kib(p.pid, "VmHWM")
        if rss is not None:
            n = rows(out_csv)
            last, hwm = (rss, n), h
            if warm is None and n >= args.warmup:
                warm = (rss, n)
        time.sleep(0.2)
    if p.returncode != 0:
        sys.exit(f"{method}: grop run exited {p.returncode}: {' '.join(cmd)}")
    return {"method": method, "pairs": rows(out_csv), "warmup_rows": warm[1] if warm else "",
            "rss_warmup_mib": warm[0] / 1024 if warm else float("nan"),
            "rss_end_mib": last[0] / 1024, "end_rows": last[1], "hwm_mib": hwm / 1024,
            "growth_pct": 100 * (last[0] - warm[0]) / warm[0] if warm else float("nan"),
            "wall_s": time.time() - t0}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("methods", nargs="*", default=METHODS)
    ap.add_argument("--pairs", default="pairs/lists/grop-synth-test.json")
    ap.add_argument("--warmup", type=int, default=100)
    ap.add_argument("--limit", type=int, default=0, help="pairs per method (0: the whole list)")
    ap.add_argument("--limit-for", action="append", default=[], metavar="M=N",
                    help="another limit for method M")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="out/memory")
    args = ap.parse_args()
    args.limit_for = {k: int(v) for k, v in (s.split("=", 1) for s in args.limit_for)}
    os.makedirs(args.out, exist_ok=True)
    grop = os.path.join(REPO, "build", "bin", "grop")
    results = []
    cols = ["method", "pairs", "warmup_rows", "rss_warmup_mib", "end_rows", "rss_end_mib",
            "hwm_mib", "growth_pct", "wall_s"]
    for m in args.methods:
        r = profile(grop, m, args)
        results.append(r)
        print(f"{m}: {r['pairs']} pairs, RSS {r['rss_warmup_mib']:.1f} MiB after "
              f"{r['warmup_rows']} -> {r['rss_end_mib']:.1f} MiB at {r['end_rows']} "
              f"({r['growth_pct']:+.1f}%), peak {r['hwm_mib']:.1f} MiB, {r['wall_s']:.0f} s",
              flush=True)
        fmt = lambda v: f"{v:.1f}" if isinstance(v, float) else str(v)
        with open(os.path.join(args.out, "memory.csv"), "w") as f:
            f.write(",".join(cols) + "\n")
            for x in results:
                f.write(",".join(fmt(x[c]) for c in cols) + "\n")
        with open(os.path.join(args.out, "memory.md"), "w") as f:
            f.write(f"List `{args.pairs}`, `--threads {args.threads}`, warm-up {args.warmup} pairs.\n\n")
            f.write("| method | pairs | RSS after warm-up (MiB) | RSS at the end (MiB) | growth | peak (MiB) |\n")
            f.write("|---|---|---|---|---|---|\n")
            for x in results:
                f.write(f"| `{x['method']}` | {x['pairs']} | {x['rss_warmup_mib']:.1f} | "
                        f"{x['rss_end_mib']:.1f} | {x['growth_pct']:+.1f}% | {x['hwm_mib']:.1f} |\n")


if __name__ == "__main__":
    main()
