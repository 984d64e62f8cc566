#!/usr/bin/env bash
# Regenerate the datasets shipped in datasets/: a recorded exploration of the 6 cm cube
# (12 views at 480x360, seed 0, the default agent) and a NeRF-style folder of its frames.
# Usage: scripts/make_datasets.sh   (after `make setup`; GRASPSENSE=... for another
# command). Run it when a change alters the loop on purpose: the suite replays the
# shipped run and fails, naming the first step that differs, until it is regenerated.
# The run leaves out its ground-truth depth and masks (8 MB; nothing replays them).
# An earlier dataset is kept as NAME.prev; an existing NAME.prev stops the script.
set -euo pipefail
cd "$(dirname "$0")/.."
G="${GRASPSENSE:-.venv/bin/graspsense}"
for d in cube-12 cube-12-nerf; do
  if [ -e "datasets/$d.prev" ]; then
    echo "make_datasets: datasets/$d.prev exists; move it away first" >&2
    exit 2
  fi
done
tmp=$(mktemp -d datasets/.regen-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
"$G" explore --object cube --views 12 --size 480x360 --seed 0 --out "$tmp/cube-12"
rm -r "$tmp/cube-12/ground_truth/depth" "$tmp/cube-12/ground_truth/masks"
mkdir "$tmp/cube-12-nerf"
cp -r "$tmp/cube-12/frames" "$tmp/cube-12/background" "$tmp/cube-12/transforms.json" \
  "$tmp/cube-12-nerf/"
"$G" replay "$tmp/cube-12" --out "$tmp/check" >/dev/null  # it must replay before it ships
for d in cube-12 cube-12-nerf; do
  if [ -e "datasets/$d" ]; then mv "datasets/$d" "datasets/$d.prev"; fi
  mv "$tmp/$d" "datasets/$d"
done
du -sh datasets/cube-12 datasets/cube-12-nerf
