#!/usr/bin/env bash
# `make demo`: the main job on a built-in default. Synthesises texel images of the built-in room
# (noisy ladar + camera, ground-truth views), renders a held-out view in default / best / blend,
# measures them against the ground truth, and renders a real RGB-D capture the same way.
set -euo pipefail
BUILD=${1:-build}
OUT=${DEMO_OUT:-out/demo}
texel="$BUILD/bin/texel"
rm -rf "$OUT"
mkdir -p "$OUT"
echo "== texel synth: the built-in room, 6 scans, 3 ground-truth views"
"$texel" synth --out "$OUT/room" --seed 1
"$texel" info "$OUT/room"
echo "== texel render: test view 0 of the synthetic room"
for mode in default best blend; do
  "$texel" render "$OUT/room" --view test:0 --mode "$mode" --out "$OUT/room-$mode.png"
done
echo "== texel eval: every test view against its ground truth"
"$texel" eval "$OUT/room" --modes default,best,blend --out "$OUT/eval"
echo "== texel render: a real capture (ICL-NUIM living room, 5 RGB-D frames), seen from frame 2"
"$texel" render tests/data/open3d-icl-livingroom-5 --view scan:2 --mode blend --out "$OUT/icl-blend.png"
echo
echo "wrote $OUT: room-{default,best,blend}.png, eval/report.md (side-by-sides in eval/views), icl-blend.png"
echo "next: $texel view $OUT/room   (interactive viewer; needs a display)"
