#!/usr/bin/env python3
"""An exec plugin that reads the optional depth fields of the exec protocol (docs/depth.md).

Run by tests/grop/depth_test.cc with `grop run --method exec --set depth=true`. For each pair it
reads both views' depth crops (.npy, float32 metres, [height, width]) with the standard library
only, and answers the identity with score = the mean non-zero depth of the reference crop in
metres, and a message with each view's count of non-zero depth pixels and of mask pixels, so that
the test can compare what arrived with what the list's depth files hold. A view without depth
(null) makes the pair a fallback saying so.
"""
import ast
import json
import struct
import sys


def read_npy(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:6] != b"\x93NUMPY":
        raise ValueError(f"{path}: not a .npy file")
    major = data[6]
    if major == 1:
        (hlen,) = struct.unpack("<H", data[8:10])
        start = 10
    else:
        (hlen,) = struct.unpack("<I", data[8:12])
        start = 12
    header = ast.literal_eval(data[start:start + hlen].decode("latin1"))
    if header["descr"] != "<f4" or header["fortran_order"]:
        raise ValueError(f"{path}: expected little-endian float32, C order")
    rows, cols = header["shape"]
    values = struct.unpack(f"<{rows * cols}f", data[start + hlen:start + hlen + 4 * rows * cols])
    return rows, cols, values


def mask_count(path):
    # Only the count of non-zero bytes is needed; GROP writes 8-bit grey PNGs.
    import zlib
    with open(path, "rb") as f:
        data = f.read()
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            width, height = struct.unpack(">II", body[:8])
        elif kind == b"IDAT":
            idat += body
    raw, count, prev = zlib.decompress(idat), 0, bytearray(width)
    for y in range(height):
        kind, line = raw[y * (width + 1)], bytearray(raw[y * (width + 1) + 1:(y + 1) * (width + 1)])
        for i in range(width):
            a = line[i - 1] if i else 0
            b = prev[i]
            c = prev[i - 1] if i else 0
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
        count += sum(1 for v in line if v)
        prev = line
    return count


def main():
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        ans = {"pair_id": req["pair_id"], "R": [1, 0, 0, 0, 1, 0, 0, 0, 1]}
        views = [req["reference"], req["query"]]
        if any(v.get("depth") is None for v in views):
            ans.update(score=0, status="fallback", message="no depth")
        else:
            parts, mean = [], 0.0
            for role, v in zip(("reference", "query"), views):
                rows, cols, d = read_npy(v["depth"])
                assert (rows, cols) == (v["height"], v["width"]), (rows, cols)
                nz = [x for x in d if x > 0]
                if role == "reference":
                    mean = sum(nz) / len(nz) if nz else 0.0
                m = mask_count(v["mask"]) if v.get("mask") else -1
                parts.append(f"{role} depth {len(nz)} mask {m}")
            ans.update(score=mean, message="; ".join(parts))
        print(json.dumps(ans), flush=True)


if __name__ == "__main__":
    main()
