#!/usr/bin/env bash
# Reproduces docs/PERFORMANCE.md "The exact projective compositor": `texel bench` (one frame after
# one warm-up) of projective and of passes, best and blend, over 15 configurations, then per frame
# the measured times, the walk cells the renderer estimated, what `--compositor auto` runs and the
# frame time its pick loses. About 15 minutes on 2 cores (llvmpipe).
# Usage: [BENCH_EXTRA=OPTIONS] scripts/bench-projective-walk.sh [TEXEL] [WORKDIR]
# auto runs passes whenever every drawn scan's layer fits --layer-budget; BENCH_EXTRA="--layer-budget
# 1" makes every frame one the cost model decides (passes then draws the scans in batches).
set -euo pipefail
texel=${1:-build/bin/texel}
work=${2:-$(mktemp -d)}
data=$(cd "$(dirname "$0")/../tests/data" && pwd)
mkdir -p "$work"
room="$work/room" noisy="$work/noisy"
[ -f "$room/transforms.json" ] || "$texel" synth --scans 10 --color-size 640x480 --depth-size 640x480 \
  --test-size 1280x720 --out "$room" >/dev/null 2>&1
[ -f "$noisy/transforms.json" ] || "$texel" synth --noise 0,0.01 --beam 0 --color-size 160x120 \
  --depth-size 160x120 --out "$noisy" >/dev/null 2>&1
configs=(
  "$room --samples 1 --width 640 --height 360" "$room --samples 4 --width 640 --height 360" "$room --samples 1 --dolly 3"
  "$data/open3d-icl-livingroom-5 --samples 1 --view scan:0" "$data/open3d-icl-livingroom-5 --samples 4 --view scan:0"
  "$data/open3d-icl-livingroom-5 --samples 1 --view scan:0 --width 1280 --height 720"
  "$data/7scenes-redkitchen-20 --samples 1" "$data/7scenes-redkitchen-20 --samples 4" "$data/stanford-bunny-range --samples 4"
  "$data/kitti-object-000000 --samples 1" "$data/kitti-object-000000 --samples 4" "$room --samples 1"
  "$noisy --samples 1 --width 640 --height 480" "$noisy --samples 4 --width 640 --height 480" "$room --samples 4 --dolly 2")
i=0
for c in "${configs[@]}"; do
  i=$((i + 1))
  echo "$c" >"$work/$i.args"
  for comp in projective passes; do
    # shellcheck disable=SC2086
    "$texel" bench $c ${BENCH_EXTRA:-} --modes best,blend --compositor $comp --frames 1 --warmup 1 --no-lod-compare \
      --json "$work/$i.$comp.json" >/dev/null 2>&1
  done
done
/usr/bin/python3 - "$work" "$i" <<'PY'
import json, sys
work, n = sys.argv[1], int(sys.argv[2])
lost = []
for i in range(1, n + 1):
    p = json.load(open(f"{work}/{i}.projective.json"))["modes"]
    q = json.load(open(f"{work}/{i}.passes.json"))["modes"]
    args = open(f"{work}/{i}.args").read().strip().split("/")[-1]
    for m in ("best", "blend"):
        tp, tq = p[m]["frame_ms"], q[m]["frame_ms"]
        pick = p[m]["auto"]
        loss = (tp if pick == "projective" else tq) / min(tp, tq) - 1
        lost.append(loss)
        print(f"{args:<55} {m:<5} walk cells {p[m]['walk_cells']:7.1f}  projective {tp:8.0f}  passes {tq:8.0f} ms"
              f"  auto {pick:<10} loses {100 * loss:5.1f} %")
print(f"{len(lost)} frames: auto's pick loses {100 * sum(lost) / len(lost):.1f} % of frame time on average")
PY
