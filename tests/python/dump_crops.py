"""An exec method (docs/plugins.md) that keeps what GROP's runner hands it: each request's two
crop PNGs and K_crop, copied to OUT_DIR as PAIR.reference.png, PAIR.query.png and PAIR.json.
Answers the identity. The Python module's crop test compares its crops with these.

Usage (by the test): grop run --method exec --set cmd="python3 dump_crops.py OUT_DIR" ...
"""
import json
import os
import shutil
import sys

out = sys.argv[1]
os.makedirs(out, exist_ok=True)
print(json.dumps({"ready": True}), flush=True)
for line in sys.stdin:
    req = json.loads(line)
    pid = req["pair_id"]
    meta = {}
    for role in ("reference", "query"):
        shutil.copy(req[role]["crop"], os.path.join(out, "%s.%s.png" % (pid, role)))
        meta[role] = {"K_crop": req[role]["K_crop"], "width": req[role]["width"],
                      "height": req[role]["height"]}
    with open(os.path.join(out, pid + ".json"), "w") as f:
        json.dump(meta, f)
    print(json.dumps({"pair_id": pid, "R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "status": "ok"}),
          flush=True)
