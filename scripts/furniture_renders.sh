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
#     --test-objects 0`: every ordered view pair of an object below 90 degrees).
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
  # --keep-going: a model Assimp cannot read (a few of these OBJ files have two-vertex faces that
  # its validation refuses) is named in render-failures.txt, not a reason to lose the others.
  "$grop" render --meshes "$out/meshes" --out "$out/views" --views 12 --size 256 \
    --threads "${THREADS:-$(nproc)}" --keep-going --quiet 2> "$out/render.log" || true
  grep "^grop: error: " "$out/render.log" > "$out/render-failures.txt" || true
  echo "$(wc -l < "$out/render-failures.txt") models not rendered ($out/render-failures.txt)"
  touch "$out/views.done"
fi
[[ -f $out/train.json ]] || "$grop" make-pairs --protocol objaverse --root "$out/views" \
  --split train --test-objects 0 --out "$out/train.json"
echo "training list: $out/train.json"
