"""Test data for the Python module's tests (and the worked example's test): small pair lists
whose images exist, written with NumPy and zlib only, sealed by `grop pairs seal`.

The views cover what the loader does: RGB and grey PNGs, RGBA views composited over black or over
a background colour, in-plane rotations, mask files, boxes that reach past the image (zero
padding) and boxes far larger than the crop (the anti-aliased path).
"""
import json
import math
import os
import struct
import subprocess
import zlib

import numpy as np


def write_png(path, a):
    """An 8-bit PNG (grey, RGB or RGBA) of the array a (H x W or H x W x C)."""
    a = np.ascontiguousarray(a, dtype=np.uint8)
    h, w = a.shape[:2]
    c = 1 if a.ndim == 2 else a.shape[2]
    colour = {1: 0, 3: 2, 4: 6}[c]
    raw = b"".join(b"\x00" + a[y].tobytes() for y in range(h))

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n"
                + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, colour, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw, 1)) + chunk(b"IEND", b""))


def read_png(path):
    """An 8-bit PNG as an H x W x C uint8 array (what OpenCV writes: no interlace, no palette)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat = 8, b""
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8, path
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    c = {0: 1, 2: 3, 4: 2, 6: 4}[colour]
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + w * c)
    out = np.zeros((h, w * c), dtype=np.int32)
    prev = np.zeros(w * c, dtype=np.int32)
    for y in range(h):
        f, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        if f == 0:
            row = line
        elif f == 2:
            row = (line + prev) & 255
        else:  # 1 (sub), 3 (average), 4 (Paeth): pixel by pixel
            row = np.zeros_like(line)
            for i in range(w * c):
                left = row[i - c] if i >= c else 0
                up, ul = prev[i], (prev[i - c] if i >= c else 0)
                if f == 1:
                    pred = left
                elif f == 3:
                    pred = (left + up) >> 1
                else:
                    p = left + up - ul
                    pa, pb, pc = abs(p - left), abs(p - up), abs(p - ul)
                    pred = left if pa <= pb and pa <= pc else (up if pb <= pc else ul)
                row[i] = (line[i] + pred) & 255
        out[y], prev = row, row
    return out.astype(np.uint8).reshape(h, w, c)


def random_rotation(rng):
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def rot_z(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def angle_deg(r):
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(r) - 1) / 2))))


def _image(rng, h, w, channels):
    yy, xx = np.mgrid[0:h, 0:w]
    img = np.zeros((h, w, 3), dtype=np.uint8)
    img[:] = rng.integers(0, 256, size=3)
    for _ in range(6):
        cx, cy, r = rng.integers(0, w), rng.integers(0, h), rng.integers(10, max(12, h // 4))
        img[(xx - cx) ** 2 + (yy - cy) ** 2 < r * r] = rng.integers(0, 256, size=3)
    img[::7, :, 0] ^= 0x55  # fine texture, for the anti-aliased crops
    if channels == 1:
        return img[:, :, 0]
    if channels == 4:
        alpha = ((xx - w / 2) ** 2 + (yy - h / 2) ** 2 < (0.35 * min(h, w)) ** 2) * 255
        alpha[: h // 8] = 128  # partial transparency
        return np.dstack([img, alpha.astype(np.uint8)])
    return img


def make_list(directory, grop_binary, n=12, seed=0, name="py-test", averaging="per-object",
              objects=("cat", "duck", "owl")):
    """Writes DIRECTORY/pairs.json (sealed by `grop pairs seal`) with n pairs and their images;
    returns its path."""
    rng = np.random.default_rng(seed)
    os.makedirs(directory, exist_ok=True)
    pairs = []
    for i in range(n):
        obj = objects[i % len(objects)]
        kind = i % 4  # 0: RGB 640x480; 1: RGBA 256 + in-plane; 2: RGBA 256 + colour + mask; 3: grey
        views = []
        Rs = []
        ref = random_rotation(rng)
        while True:
            qry = random_rotation(rng)
            if angle_deg(qry @ ref.T) < 90:
                break
        for role, R in (("reference", ref), ("query", qry)):
            if kind in (0, 3):
                h, w, ch = 480, 640, 3 if kind == 0 else 1
                K = [572.4, 0, 325.3, 0, 572.4, 242.0, 0, 0, 1]
            else:
                h, w, ch = 256, 256, 4
                K = [280.0, 0, 127.5, 0, 280.0, 127.5, 0, 0, 1]
            img = _image(rng, h, w, ch)
            image = "%s/%05d.%s.png" % (obj, i, role)
            write_png(os.path.join(directory, image), img)
            inplane = float(rng.uniform(-180, 180)) if kind == 1 and role == "query" else 0.0
            if inplane:
                R = rot_z(inplane) @ R
            side = float(rng.uniform(40, 500)) if kind != 3 else 600.0  # 600: shrunk > 2x
            x, y = float(rng.uniform(-60, w - 40)), float(rng.uniform(-60, h - 40))
            view = {"image": image, "K": K, "R": [float(v) for v in R.ravel()],
                    "bbox": [x, y, side, side * float(rng.uniform(0.6, 1.0))],
                    "inplane_deg": inplane}
            if kind == 2:
                view["background"] = {"color": [int(v) for v in rng.integers(0, 256, size=3)]}
                mask = "%s/%05d.%s_mask.png" % (obj, i, role)
                write_png(os.path.join(directory, mask),
                          (img[:, :, 3] > 200).astype(np.uint8) * 255)
                view["mask"] = mask
            views.append(view)
            Rs.append(R)
        gt = Rs[1] @ Rs[0].T
        pairs.append({"id": "%s-%05d" % (obj, i), "object": obj, "reference": views[0],
                      "query": views[1], "R_gt": [float(v) for v in gt.ravel()],
                      "angle_deg": angle_deg(gt)})
    doc = {"format": "grop-pairs", "version": 1, "name": name,
           "dataset": {"kind": "none", "root": "."},
           "protocol": {"writer": "tests/python/gropdata.py", "seed": seed},
           "averaging": averaging, "pairs": pairs}
    raw = os.path.join(directory, "unsealed.json")
    with open(raw, "w") as f:
        json.dump(doc, f)
    out = os.path.join(directory, "pairs.json")
    subprocess.run([grop_binary, "pairs", "seal", raw, out], check=True, capture_output=True)
    return out
