#!/usr/bin/env bash
# Renders a training family of real-world object meshes, the closest this machine has to the
# paper's Objaverse: the 820 textured OBJ models of Debian 12's sweethome3d-furniture (furniture,
# appliances, lamps, plants, rocks, vehicles, people; from Blend Swap (CC-0 and CC-BY), Kator
# Legaz, Reallusion and Scopia, each model's licence in /usr/share/doc/sweethome3d-furniture/
# copyright), installed by this script when missing (120 MB). GROP-Synth's procedural objects
# are boxes, spheres, cones and tori under generated textures; these are things as they are
# modelled for real scenes.
#
#   scripts/furniture_renders.sh            THREADS=N (default: all cores) for the renderer
#
# Makes, under data/sh3d/ (not in git):
#   meshes/LIBRARY/NAME/: each model's OBJ, MTL and textures, unpacked from the package's .sh3f
#     archives (zip files) with Python's zipfile;
#   views/NAME/: 12 views of each at 256 px by Zero123's camera protocol (`grop render --meshes`,
#     meshes normalised to a largest side of 1, as PROTOCOL.md's Objaverse renders), the models
#     that cannot be read listed in render-failures.txt and the renderer's warnings (textures
#     not found: the material's colour instead) in render.log;
#   train.json: the training list (`grop make-pairs --protocol objaverse --split train
#     --test-objects 0`: every ordered view pair of an object below 90 degrees);
#   mix-train.json: that list and GROP-Synth's training list in one (data/ as its root), these
#     objects and pair ids prefixed "sh3d-" so that they sort before GROP-Synth's "train-*":
#     `grop train` holds out the last objects by name, so a run on it with --val-objects 51
#     validates on the same 51 GROP-Synth objects as every run on GROP-Synth alone.
# Each step is skipped when its output exists; delete data/sh3d/ to start over.
set -euo pipefail
cd "$(dirname "$0")/.."
grop=${GROP:-build/bin/grop}
[[ -x $grop ]] || { echo "build first: bash scripts/build.sh" >&2; exit 1; }
# shellcheck source=lib/apt_install.sh
source scripts/lib/apt_install.sh
apt_install_missing sweethome3d-furniture
out=data/sh3d
mkdir -p "$out"
if [[ ! -d $out/meshes ]]; then
  python3 - "$out/meshes.partial" <<'EOF'
import glob, sys, zipfile
dest = sys.argv[1]
count = 0
for archive in sorted(glob.glob("/usr/share/sweethome3d/furniture/*.sh3f")):
    with zipfile.ZipFile(archive) as z:
        # Only the models' folders (LIBRARY/NAME/...): the catalogue's .properties and the
        # licence pages stay in the archive.
        for name in z.namelist():
            parts = name.split("/")
            if len(parts) == 3 and parts[2] and not name.lower().endswith((".html", ".txt", ".properties")):
                z.extract(name, dest)
                count += name.lower().endswith(".obj")
print(f"{count} models unpacked into {dest}")
EOF
  mv "$out/meshes.partial" "$out/meshes"
fi
if [[ ! -f $out/views.done ]]; then
  # --keep-going: a model Assimp cannot read is named in render-failures.txt, not a reason to lose
  # the others (22 of these OBJ files have two-index faces, which the renderer reads since
  # December 23: renderers/mesh_io.cc; before, they were the 22 failures and the lists held 798
  # objects).
  "$grop" render --meshes "$out/meshes" --out "$out/views" --views 12 --size 256 \
    --threads "${THREADS:-$(nproc)}" --keep-going --quiet 2> "$out/render.log" || true
  grep "^grop: error: " "$out/render.log" > "$out/render-failures.txt" || true
  echo "$(wc -l < "$out/render-failures.txt") models not rendered ($out/render-failures.txt)"
  touch "$out/views.done"
fi
[[ -f $out/train.json ]] || "$grop" make-pairs --protocol objaverse --root "$out/views" \
  --split train --test-objects 0 --out "$out/train.json"
synth=data/grop-synth/grop-synth-train.json
[[ -f $synth ]] || "$grop" make-pairs --protocol synth --split train
if [[ ! -f $out/mix-train.json ]]; then
  python3 - "$out/train.json" "$synth" "$out/mix-train.partial.json" <<'EOF'
import json, os, sys
sh3d_path, synth_path, dest = sys.argv[1:]
# The mixed list's root: the folder above the list's own (data/ for data/sh3d/), which holds both
# families' view folders; every image path is rewritten relative to it.
root_dir = os.path.dirname(os.path.dirname(os.path.abspath(dest)))
def load(path):
    with open(path) as f:
        lst = json.load(f)
    root = os.path.relpath(os.path.join(os.path.dirname(path), lst["dataset"]["root"]), root_dir)
    return lst, root
def rebase(pair, root, prefix):
    pair = dict(pair, id=prefix + pair["id"], object=prefix + pair["object"])
    for side in ("reference", "query"):
        view = dict(pair[side])
        for key in ("image", "mask", "depth"):
            if key in view:
                view[key] = os.path.join(root, view[key])
        pair[side] = view
    return pair
sh3d, sh3d_root = load(sh3d_path)
synth, synth_root = load(synth_path)
mix = {k: v for k, v in synth.items() if k not in ("pairs", "count", "sha256")}
mix["name"] = "sh3d-and-grop-synth-train"
mix["dataset"] = dict(synth["dataset"],
                      root=os.path.relpath(root_dir, os.path.dirname(os.path.abspath(dest))))
mix["protocol"] = dict(synth["protocol"],
                       objects=synth["protocol"]["objects"] + sh3d["protocol"]["objects"],
                       mixed_from=[{"list": path, "sha256": lst["sha256"]} for path, lst in
                                   ((sh3d_path, sh3d), (synth_path, synth))])
mix["pairs"] = ([rebase(p, sh3d_root, "sh3d-") for p in sh3d["pairs"]] +
                [rebase(p, synth_root, "") for p in synth["pairs"]])
with open(dest, "w") as f:
    json.dump(mix, f)
EOF
  "$grop" pairs seal "$out/mix-train.partial.json" "$out/mix-train.json"
  rm "$out/mix-train.partial.json"
fi
echo "training lists: $out/train.json, $out/mix-train.json"
