#!/usr/bin/env python3
"""Applies `virtual_camera=true` to a finished results file, without running the method again.

    python3 scripts/virtual_camera_rows.py LIST.json RESULTS.csv OUT.csv
    python3 scripts/virtual_camera_rows.py --angles LIST.json

(--angles prints the median, 90th percentile and largest angle of V_q V_r^T over the list's
pairs: how far apart the two views' virtual cameras are, in degrees.)

Each row's R (the rotation the method read between the crops, as centred cameras) becomes
V_q R V_r^T, V_x the least rotation from the optical axis onto the ray through view x's crop
centre, as grop/virtual_camera.h does inside the crop-reading methods: the list gives each view's
K and cropped box (`bbox`, squared and clipped; its centre is the crop's centre). Only for lists
cropped without jitter (the box is the crop) and results of crop readers (identity, inplane,
regress, relpose, ours). Rows are kept in order, other columns as they are; no provenance is
written (grop eval warns and accepts). Pure Python, no numpy (not installed here).
"""
import csv
import json
import math
import sys


def mm(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def ray_rotation(view):
    """Rodrigues' least rotation taking (0, 0, 1) onto K^-1 (u, v, 1), (u, v) the box centre in
    the centre convention (crop.h: half a pixel before its edge coordinate)."""
    k = view["K"]
    x, y, w, h = view["bbox"]
    u, v = x + w / 2 - 0.5, y + h / 2 - 0.5
    fy, cy = k[4], k[5]
    dy = (v - cy) / fy
    dx = (u - k[2] - k[1] * dy) / k[0]
    n = math.sqrt(dx * dx + dy * dy + 1)
    d = [dx / n, dy / n, 1 / n]
    s = math.hypot(d[0], d[1])  # sin of the angle; the axis is z x d = (-d_y, d_x, 0) / s
    c = d[2]
    if s < 1e-15:
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    ax = [-d[1] / s, d[0] / s, 0.0]
    kx = [[0, -ax[2], ax[1]], [ax[2], 0, -ax[0]], [-ax[1], ax[0], 0]]
    k2 = mm(kx, kx)
    return [[(1.0 if i == j else 0.0) + s * kx[i][j] + (1 - c) * k2[i][j] for j in range(3)]
            for i in range(3)]


def angle_deg(r):
    tr = r[0][0] + r[1][1] + r[2][2]
    return math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1) / 2))))


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--angles":
        lst = json.load(open(sys.argv[2]))
        a = sorted(angle_deg(mm(ray_rotation(p["query"]), transpose(ray_rotation(p["reference"]))))
                   for p in lst["pairs"])
        print(f"{len(a)} pairs: median {a[len(a) // 2]:.1f}, 90th percentile "
              f"{a[int(len(a) * 0.9)]:.1f}, largest {a[-1]:.1f} degrees")
        return
    if len(sys.argv) != 4:
        sys.exit(__doc__.split("\n\n")[1])
    lst = json.load(open(sys.argv[1]))
    pairs = {p["id"]: p for p in lst["pairs"]}
    rows = list(csv.DictReader(open(sys.argv[2], newline="")))
    if not rows:
        sys.exit(sys.argv[2] + ": no rows")
    with open(sys.argv[3], "w", newline="") as f:
        out = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        out.writeheader()
        for r in rows:
            p = pairs[r["pair_id"]]
            v = [float(x) for x in r["R"].split()]
            rot = [v[0:3], v[3:6], v[6:9]]
            c = mm(mm(ray_rotation(p["query"]), rot), transpose(ray_rotation(p["reference"])))
            r["R"] = " ".join(repr(c[i][j]) for i in range(3) for j in range(3))
            out.writerow(r)


if __name__ == "__main__":
    main()
