#!/usr/bin/env python3
"""Poses for rendering the LM-O training objects at LINEMOD-like views (`grop render --poses`).

The synthetic-to-real bridge of the LM-O experiment (docs/experiments.md, "Real LM-O"): the LINEMOD protocol
trains on the training objects (ape, can, eggbox, glue, holepuncher; PROTOCOL.md), but
../shared/data/lmo-mini shows them in 24 frames only. This script writes, per training object,
VIEWS poses near that object's own real poses in those frames: a real pose (object-to-camera R,
t in millimetres, OpenCV axes, BOP's cam_R_m2c / cam_t_m2c) drawn at random, its rotation turned
by a random rotation of up to --max-deg degrees about the object's origin, its depth scaled by
U(0.85, 1.15) and its image position moved by up to --shift-px pixels; the camera is LM-O's (640 x
480, K of scene_camera.json); the light is at the camera, moved by up to a third of the distance.
Only the training objects' poses are read: the test objects' (cat, driller, duck) are not used.

Standard library only (the repo's scripts need no pip packages); seeded, so the same arguments
give byte-identical output.

  python3 scripts/lmo_render_poses.py --root ../shared/data/lmo-mini --out data/lmo-render/poses.json
"""
import argparse
import json
import math
import os
import random

TRAIN_OBJECTS = {1: "ape", 5: "can", 10: "eggbox", 11: "glue", 12: "holepuncher"}


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def axis_angle(axis, angle):
    # Rodrigues' formula; axis is a unit vector, angle in radians.
    x, y, z = axis
    c, s, C = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
    return [[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]


def orthonormalise(R):
    # BOP's poses are rounded to 8 digits and not exactly orthonormal (up to 5e-4 here, beyond
    # grop render's 1e-4): Gram-Schmidt on the rows keeps the first row's direction.
    rows = []
    for r in R:
        r = list(r)
        for q in rows:
            d = sum(a * b for a, b in zip(r, q))
            r = [a - d * b for a, b in zip(r, q)]
        n = math.sqrt(sum(a * a for a in r))
        rows.append([a / n for a in r])
    return rows


def unit_vector(rng):
    while True:
        v = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(c * c for c in v))
        if n > 1e-9:
            return [c / n for c in v]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--root", required=True, help="BOP LM-O folder (test/000002, camera)")
    ap.add_argument("--scene", type=int, default=2)
    ap.add_argument("--out", required=True)
    ap.add_argument("--views", type=int, default=300, help="views per object")
    ap.add_argument("--max-deg", type=float, default=40.0)
    ap.add_argument("--shift-px", type=float, default=40.0)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()

    scene = os.path.join(a.root, "test", "%06d" % a.scene)
    with open(os.path.join(scene, "scene_gt.json")) as f:
        gt = json.load(f)
    with open(os.path.join(scene, "scene_camera.json")) as f:
        cams = json.load(f)
    real = {name: [] for name in TRAIN_OBJECTS.values()}
    for image_id in sorted(gt, key=int):
        for inst in gt[image_id]:
            name = TRAIN_OBJECTS.get(inst["obj_id"])
            if name:
                real[name].append((inst["cam_R_m2c"], inst["cam_t_m2c"], cams[image_id]["cam_K"]))

    width, height = 640, 480
    objects = {}
    for name in sorted(real):
        if not real[name]:
            raise SystemExit("%s: no poses of %s in scene %d" % (scene, name, a.scene))
        rng = random.Random("%d/%s" % (a.seed, name))
        views = []
        for _ in range(a.views):
            R0, t0, K = real[name][rng.randrange(len(real[name]))]
            R0 = orthonormalise([R0[0:3], R0[3:6], R0[6:9]])
            turn = axis_angle(unit_vector(rng), math.radians(rng.uniform(0, a.max_deg)))
            R = matmul(turn, R0)
            scale = rng.uniform(0.85, 1.15)
            z = t0[2] * scale
            # Move the projected origin by (du, dv) pixels at the new depth: x = (u - cx) z / fx.
            u = K[0] * t0[0] / t0[2] + K[2] + rng.uniform(-a.shift_px, a.shift_px)
            v = K[4] * t0[1] / t0[2] + K[5] + rng.uniform(-a.shift_px, a.shift_px)
            t = [(u - K[2]) * z / K[0], (v - K[5]) * z / K[4], z]
            # The camera centre in the object frame is -R^T t; the light sits near it.
            cam = [-sum(R[k][i] * t[k] for k in range(3)) for i in range(3)]
            dist = math.sqrt(sum(c * c for c in cam))
            light = [c + rng.uniform(-dist / 3, dist / 3) for c in cam]
            views.append({"K": K, "R": [round(x, 9) for row in R for x in row],
                          "t": [round(x, 6) for x in t], "width": width, "height": height,
                          "light": [round(x, 6) for x in light]})
        objects[name] = {"views": views}
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        json.dump({"objects": objects}, f, indent=1, sort_keys=True)
        f.write("\n")
    os.replace(tmp, a.out)
    print("%s: %d objects x %d views" % (a.out, len(objects), a.views))


if __name__ == "__main__":
    main()
