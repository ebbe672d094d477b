#!/usr/bin/env bash
# Makes data/backgrounds/: natural images for `grop train --backgrounds data/backgrounds`, the
# stand-in for the paper's COCO backgrounds (PROTOCOL.md, "Objaverse pairs"), which cannot be had
# here. They are the desktop wallpapers of three Debian 12 packages (photos of nature, objects and
# scenes, and some abstract art; 60 images), installed by this script when missing: 94 MB of
# plasma-workspace-wallpapers, 46 MB of mate-backgrounds, 22 MB of ukui-wallpapers (their licences
# in /usr/share/doc/PACKAGE/copyright). A training draws a random window of one of them behind
# each view (grop/learn/data.h), so a few dozen images give backgrounds at many scales.
#
#   scripts/natural_backgrounds.sh            (idempotent; the links are remade each time)
#
# data/backgrounds/ holds symbolic links only (not in git): one per wallpaper, the largest of its
# sizes; the packages' screenshots, dark variants and logo-like desktop art are left out.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=lib/apt_install.sh
source scripts/lib/apt_install.sh
apt_install_missing plasma-workspace-wallpapers mate-backgrounds ukui-wallpapers
out=data/backgrounds
rm -rf "$out"
mkdir -p "$out"
# Plasma: /usr/share/wallpapers/NAME/contents/images/WxH.{jpg,png}, several sizes; the largest file.
for d in /usr/share/wallpapers/*/contents/images; do
  name=$(basename "$(dirname "$(dirname "$d")")")
  best=$(ls -S "$d"/*.jpg "$d"/*.png 2>/dev/null | head -1 || true)
  [[ -n $best ]] && ln -s "$best" "$out/plasma-$name.${best##*.}"
done
# MATE: the nature photos and the abstract art (Elephants in one size; the transparent one out).
for f in /usr/share/backgrounds/mate/nature/*.jpg /usr/share/backgrounds/mate/abstract/*.png \
         /usr/share/backgrounds/mate/abstract/Elephants.jpg; do
  [[ $f == *Transparent* ]] && continue
  ln -s "$f" "$out/mate-$(basename "$f")"
done
# UKUI: /usr/share/backgrounds/*.{jpg,png}.
for f in /usr/share/backgrounds/*.jpg /usr/share/backgrounds/*.png; do
  ln -s "$f" "$out/ukui-$(basename "$f")"
done
echo "$(ls "$out" | wc -l) images in $out"
