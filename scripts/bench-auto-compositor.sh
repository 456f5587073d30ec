#!/usr/bin/env bash
# Reproduces docs/PERFORMANCE.md "Choosing the compositor": `texel bench` (one frame after one
# warm-up) over the fitted and the held-out configurations, then per frame which of projective and
# passes was faster, what `--compositor auto` runs, and the frame time its pick loses; the mean at
# the end. About 35 minutes on 2 cores (llvmpipe); QUICK=1 runs only the two small captures.
# Usage: scripts/bench-auto-compositor.sh [TEXEL] [WORKDIR]
set -euo pipefail
texel=${1:-build/bin/texel}
work=${2:-$(mktemp -d)}
data=$(cd "$(dirname "$0")/../tests/data" && pwd)
mkdir -p "$work"
room="$work/synth10"
configs=(
  "$data/kitti-object-000000 --samples 1"
  "$data/stanford-bunny-range --samples 4"
)
if [ -z "${QUICK:-}" ]; then
  [ -f "$room/transforms.json" ] || "$texel" synth --scans 10 --color-size 640x480 --depth-size 640x480 \
    --test-size 1280x720 --out "$room" >/dev/null 2>&1
  configs=()
  for s in 1 4; do  # the 16 configurations the model was fitted to
    configs+=("$room --samples $s" "$room --samples $s --width 640 --height 360" "$room --samples $s --dolly 3"
              "$data/open3d-icl-livingroom-5 --samples $s --view scan:0"
              "$data/open3d-icl-livingroom-5 --samples $s --view scan:0 --width 1280 --height 720"
              "$data/7scenes-redkitchen-20 --samples $s" "$data/stanford-bunny-range --samples $s"
              "$data/kitti-object-000000 --samples $s")
  done
  configs+=(  # held out
    "$room --samples 9 --width 640 --height 360"
    "$data/open3d-icl-livingroom-5 --samples 16 --view scan:0 --width 320 --height 240"
    "$data/7scenes-redkitchen-20 --samples 1 --width 1280 --height 720"
    "$data/stanford-bunny-range --samples 4 --view scan:0 --width 640 --height 480"
    "$room --samples 4 --dolly 2"
    "$data/kitti-object-000000 --samples 9"
    "$data/7scenes-redkitchen-20 --samples 4 --view scan:5 --width 320 --height 240")
fi
i=0
for c in "${configs[@]}"; do
  i=$((i + 1))
  # shellcheck disable=SC2086
  "$texel" bench $c --modes default,best,blend --frames 1 --warmup 1 --no-lod-compare --json "$work/$i.json" >/dev/null 2>&1
  echo "$c" >"$work/$i.args"
done
/usr/bin/python3 - "$work" "$i" <<'PY'
import json, sys
work, n = sys.argv[1], int(sys.argv[2])
lost = []
for i in range(1, n + 1):
    j = json.load(open(f"{work}/{i}.json"))
    args = open(f"{work}/{i}.args").read().strip().split("/")[-1]
    for m in ("best", "blend"):
        d = j["modes"][m]
        c = d["compositors"]
        fast = min(c["projective"], c["passes"])
        loss = c[d["auto"]] / fast - 1
        lost.append(loss)
        print(f"{args:<60} {m:<5} covered {d['covered_samples']:>8}  projective {c['projective']:9.1f}  "
              f"passes {c['passes']:9.1f} ms  auto {d['auto']:<10} loses {100 * loss:5.1f} %")
print(f"{len(lost)} frames: auto's pick loses {100 * sum(lost) / len(lost):.1f} % of frame time on average")
PY
