#!/usr/bin/env python3
"""Chance level of a hypothesis prior: a rotation drawn uniformly (Haar) within MAX_DEG degrees of
the identity, scored against a pair list's ground truths (docs/experiments.md, "Real LM-O": what `ours
--set max_deg=90` would get if its scores carried no information). Prints the mean geodesic
error in degrees and Acc@30 (%), pooled over DRAWS draws per pair. Standard library only; seeded.

  python3 scripts/ball_chance.py pairs/lists/lmo-mini.json --max-deg 90 --draws 100
"""
import argparse
import json
import math
import random


def quaternion(R):
    # Row-major 3x3 rotation to a unit quaternion (w, x, y, z); the signs follow the
    # skew-symmetric part, which is enough for |<q1, q2>| below.
    w = math.sqrt(max(0.0, 1 + R[0] + R[4] + R[8])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0] - R[4] - R[8])) / 2, R[7] - R[5])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0] + R[4] - R[8])) / 2, R[2] - R[6])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0] - R[4] + R[8])) / 2, R[3] - R[1])
    return (w, x, y, z)


def draw(rng, max_rad):
    # The Haar angle density on [0, max] is proportional to 1 - cos(theta): invert its CDF,
    # theta - sin(theta) = u (max - sin(max)), by bisection (grop/rotation.cc does the same).
    target = rng.random() * (max_rad - math.sin(max_rad))
    lo, hi = 0.0, max_rad
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if mid - math.sin(mid) < target else (lo, mid)
    theta = (lo + hi) / 2
    v = [rng.gauss(0, 1) for _ in range(3)]
    n = math.sqrt(sum(c * c for c in v)) or 1.0
    return (math.cos(theta / 2),) + tuple(math.sin(theta / 2) * c / n for c in v)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("pairs")
    ap.add_argument("--max-deg", type=float, default=90.0)
    ap.add_argument("--draws", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    with open(a.pairs) as f:
        pairs = json.load(f)["pairs"]
    rng = random.Random(a.seed)
    max_rad = math.radians(a.max_deg)
    total, within, n = 0.0, 0, 0
    for p in pairs:
        g = quaternion(p["R_gt"])
        for _ in range(a.draws):
            h = draw(rng, max_rad)
            d = min(1.0, abs(sum(x * y for x, y in zip(g, h))))
            err = math.degrees(2 * math.acos(d))
            total += err
            within += err < 30
            n += 1
    print("%s: max_deg %g, %d draws: mean error %.1f deg, Acc@30 %.1f%%" %
          (a.pairs, a.max_deg, n, total / n, 100.0 * within / n))


if __name__ == "__main__":
    main()
