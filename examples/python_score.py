#!/usr/bin/env python3
"""Scores a method written in Python on a GROP pair list, from Python (docs/python.md).

The "model" is deliberately small: it reads the in-plane turn between the two crops from the
orientation of each crop's intensity (its second moments) and answers a rotation about the
optical axis, or the identity as a fallback when a crop has no clear orientation. Swap
`predict` for your network; the rest is what a real evaluation does:

  1. load the list (its hash is checked) and iterate the crops GROP's methods receive;
  2. write the answers as a results file with provenance (grop eval, report and merge take it);
  3. score it with the benchmark's own evaluation: the same figures as `grop eval`.

Usage: python_score.py --pairs LIST.json --out RESULTS.csv [--json] [--limit N]
  (PYTHONPATH=build/python, or the package installed: docs/python.md)
"""
import argparse
import json
import math
import time

import numpy as np

import grop


def orientation(crop):
    """The angle (radians) of a crop's principal intensity axis, and how clear it is (0..1)."""
    g = crop.astype(np.float64).mean(axis=2)
    g = g - g.mean()
    w = np.abs(g)
    total = w.sum()
    if total == 0:
        return 0.0, 0.0
    ys, xs = np.mgrid[0:g.shape[0], 0:g.shape[1]]
    cx, cy = (w * xs).sum() / total, (w * ys).sum() / total
    dx, dy = xs - cx, ys - cy
    mxx, myy, mxy = (w * dx * dx).sum(), (w * dy * dy).sum(), (w * dx * dy).sum()
    angle = 0.5 * math.atan2(2 * mxy, mxx - myy)
    clarity = math.hypot(mxx - myy, 2 * mxy) / (mxx + myy)
    return angle, clarity


def predict(sample):
    """(R, score, status, message) for one sample: a turn about the optical axis."""
    a_ref, c_ref = orientation(sample.reference.crop)
    a_qry, c_qry = orientation(sample.query.crop)
    clarity = min(c_ref, c_qry)
    if clarity < 0.05:
        return np.eye(3), clarity, "fallback", "no clear orientation in a crop"
    t = a_qry - a_ref  # image y points down: this turn is RotZ(t) in camera axes
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]), clarity, "ok", ""


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", required=True)
    ap.add_argument("--out", required=True, help="results CSV to write (provenance beside it)")
    ap.add_argument("--limit", type=int, default=None, help="only the first N pairs")
    ap.add_argument("--json", action="store_true", help="print grop eval --json's object")
    args = ap.parse_args()

    pairs = grop.load_pairs(args.pairs)
    with grop.ResultsWriter(args.out, pairs, method="moments-inplane",
                            options={"min_clarity": 0.05}) as out:
        for i, sample in enumerate(pairs.samples()):
            if args.limit is not None and i >= args.limit:
                break
            t0 = time.perf_counter()
            R, score, status, message = predict(sample)
            out.write(sample.pair_id, R, score=score, status=status, message=message,
                      time_s=time.perf_counter() - t0)

    report = grop.evaluate(pairs, args.out)  # the pairs without a row count as failures
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
    else:
        print(report, end="")


if __name__ == "__main__":
    main()
