#!/usr/bin/env python3
"""Writes a GROP pair list and a results file the way another tool (Python) would.

Standard library only. It shows the contracts from the outside:
  - a `grop-pairs` v1 list without `count`/`sha256` (`grop pairs seal` fills them in), and the
    canonical hash computed in Python, which must equal GROP's;
  - a results CSV in GROP's format, from a "method" that perturbs the ground truth.

Usage: foreign_list.py OUT_DIR [--pairs N] [--seed S]
"""
import argparse
import csv
import hashlib
import json
import math
import os
import random


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def random_rotation(rng):
    # Shoemake's uniform quaternion, as GROP's RandomRotation.
    u1, u2, u3 = rng.random(), rng.random(), rng.random()
    a, b = math.sqrt(1 - u1), math.sqrt(u1)
    x, y = a * math.sin(2 * math.pi * u2), a * math.cos(2 * math.pi * u2)
    z, w = b * math.sin(2 * math.pi * u3), b * math.cos(2 * math.pi * u3)
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def rot_y(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]]


def angle_deg(r):
    t = (r[0][0] + r[1][1] + r[2][2] - 1) / 2
    return math.degrees(math.acos(max(-1.0, min(1.0, t))))


def flat(r):
    return [v for row in r for v in row]


def canonical_sha256(pairs):
    """GROP's canonical hash: numbers as floats, keys sorted, no whitespace, UTF-8."""
    def norm(v):
        if isinstance(v, bool):
            return v
        if isinstance(v, (int, float)):
            return float(v)
        if isinstance(v, list):
            return [norm(x) for x in v]
        if isinstance(v, dict):
            return {k: norm(x) for k, x in v.items()}
        return v
    text = json.dumps(norm(pairs), sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--pairs", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    K = [572.4114, 0, 325.2611, 0, 573.57043, 242.04899, 0, 0, 1]
    objects = ["cat", "driller", "duck"]
    pairs = []
    for i in range(args.pairs):
        ref = random_rotation(rng)
        # Query within 90 degrees of the reference, as the benchmark's pairs are.
        while True:
            qry = random_rotation(rng)
            if angle_deg(matmul(qry, transpose(ref))) < 90:
                break
        gt = matmul(qry, transpose(ref))
        obj = objects[i % len(objects)]
        view = lambda r, n: {"image": f"{obj}/{n:06d}.png", "K": K, "R": flat(r),
                             "bbox": [200 + rng.random() * 50, 150 + rng.random() * 50, 120, 110],
                             "inplane_deg": 0}
        pairs.append({"id": f"{obj}-{i:05d}", "object": obj, "reference": view(ref, 2 * i),
                      "query": view(qry, 2 * i + 1), "R_gt": flat(gt), "angle_deg": angle_deg(gt)})
    doc = {"format": "grop-pairs", "version": 1, "name": "example-foreign",
           "dataset": {"kind": "none", "root": "."},
           "protocol": {"writer": "examples/foreign_list.py", "seed": args.seed,
                        "max_angle_deg": 90},
           "averaging": "per-object", "pairs": pairs}
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "foreign-pairs.json"), "w") as f:
        json.dump(doc, f, indent=1)
    with open(os.path.join(args.out, "foreign-pairs.sha256"), "w") as f:
        f.write(canonical_sha256(pairs) + "\n")
    # A "method" whose error grows with the pose gap, failing now and then.
    with open(os.path.join(args.out, "foreign-results.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["pair_id", "R", "score", "time_s", "status", "message"])
        for p in pairs:
            if rng.random() < 0.03:
                w.writerow([p["id"], "", "", 0.01, "error", "could not decide, sorry"])
                continue
            gt = [p["R_gt"][0:3], p["R_gt"][3:6], p["R_gt"][6:9]]
            pred = matmul(gt, rot_y(rng.gauss(0, 0.3 * p["angle_deg"])))
            w.writerow([p["id"], " ".join(repr(v) for v in flat(pred)), 1.0, 0.01, "ok", ""])


if __name__ == "__main__":
    main()
