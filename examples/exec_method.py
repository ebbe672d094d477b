#!/usr/bin/env python3
"""A complete GROP method as an external process (Python standard library only).

Run it with
    grop run --method exec --set cmd="python3 examples/exec_method.py" \
             --pairs PAIRS.json --out RESULTS.csv

GROP starts this program once per worker and speaks JSON Lines with it (docs/plugins.md):
first a ready line from us, then one request per line on stdin, one answer per line on stdout,
flushed. Anything meant for a human
goes to stderr, which GROP writes to RESULTS.exec.log.

The "method" is a toy, so that the example stays short: it reads both crops, finds the principal
axis of each crop's brightness and guesses that the query is the reference turned about the
camera's optical axis by the difference of the two axes' angles. It returns a rotation about z
(query from reference, OpenCV camera axes), a score, and a status: "fallback" when a crop is flat
and the axis is undefined.
"""
import json
import math
import struct
import sys
import zlib


def read_png(path):
    """8-bit RGB or RGBA non-interlaced PNG (what GROP writes) -> (width, height, rows of bytes)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG file")
    pos, idat, width, height, channels = 8, b"", 0, 0, 0
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or colour not in (2, 6) or interlace:
                raise ValueError(f"{path}: only 8-bit RGB/RGBA non-interlaced PNG is handled")
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    raw, stride, rows, prev = zlib.decompress(idat), width * channels, [], bytearray(width * channels)
    for y in range(height):
        start = y * (stride + 1)
        kind, line = raw[start], bytearray(raw[start + 1:start + 1 + stride])
        for i in range(stride):  # undo the PNG filter of this row
            a = line[i - channels] if i >= channels else 0
            b = prev[i]
            c = prev[i - channels] if i >= channels else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return width, height, channels, rows


def principal_angle(path, step=2):
    """Angle (radians) of the brightness-weighted principal axis of an image, or None if flat."""
    width, height, channels, rows = read_png(path)
    s = sx = sy = sxx = syy = sxy = 0.0
    for y in range(0, height, step):
        row = rows[y]
        for x in range(0, width, step):
            i = x * channels
            w = (row[i] + row[i + 1] + row[i + 2]) / 765.0
            s += w
            sx += w * x
            sy += w * y
            sxx += w * x * x
            syy += w * y * y
            sxy += w * x * y
    if s <= 0:
        return None
    mx, my = sx / s, sy / s
    cxx, cyy, cxy = sxx / s - mx * mx, syy / s - my * my, sxy / s - mx * my
    if abs(cxx - cyy) < 1e-9 and abs(cxy) < 1e-9:
        return None
    return 0.5 * math.atan2(2 * cxy, cxx - cyy)


def answer(request):
    ref = principal_angle(request["reference"]["crop"])
    qry = principal_angle(request["query"]["crop"])
    if ref is None or qry is None:
        return {"R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "score": 0.0, "status": "fallback",
                "message": "a crop has no principal axis"}
    # Image angles grow from +x towards +y, like RotZ in OpenCV camera axes.
    t = qry - ref
    c, s = math.cos(t), math.sin(t)
    return {"R": [c, -s, 0, s, c, 0, 0, 0, 1], "score": 1.0, "status": "ok"}


def main():
    # Load models here, then say so: GROP does not charge this time to any pair.
    print("exec_method.py ready", file=sys.stderr)
    print(json.dumps({"ready": True, "name": "principal-axis toy"}), flush=True)
    for line in sys.stdin:  # one request per line; EOF means GROP is done
        if not line.strip():
            continue
        request = json.loads(line)
        try:
            result = answer(request)
        except Exception as e:  # an error row for this pair, and go on
            result = {"status": "error", "message": f"{type(e).__name__}: {e}"}
        result["pair_id"] = request["pair_id"]
        sys.stdout.write(json.dumps(result) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
