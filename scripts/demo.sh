#!/usr/bin/env bash
# `make demo`: the main job on a built-in default. `texel demo` synthesises texel images of the
# built-in room (noisy ladar + camera, ground-truth views), renders every mode at a held-out view
# and measures them against the ground truth; then a real RGB-D capture is rendered the same way.
set -euo pipefail
BUILD=${1:-build}
OUT=${DEMO_OUT:-out/demo}
texel="$BUILD/bin/texel"
"$texel" demo --out "$OUT"
echo
echo "== a real capture (ICL-NUIM living room, 5 RGB-D frames), frame 2's view, blend"
"$texel" render tests/data/open3d-icl-livingroom-5 --view scan:2 --mode blend --out "$OUT/icl-blend.png"
echo "wrote $OUT/icl-blend.png"
echo "next: $texel view $OUT/scene   (the interactive viewer; needs a display)"
