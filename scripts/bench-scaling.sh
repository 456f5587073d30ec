#!/usr/bin/env bash
# Frame time against scan count when the scans are far (issue 7): rings of 5, 10, 20 and 40
# synthetic 640x480 RGB-D scans of the built-in room, one 1280x720 test view, seen from four
# times its distance to the scene (bench --dolly 4): default and blend with LOD, blend at full
# resolution, and blend with --max-scans 8. Prints one line per scan count with the ratio to the
# 5-scan frame time of this run.
#   scripts/bench-scaling.sh [BUILD_DIR] [WORK_DIR]
set -euo pipefail
build=${1:-build}
work=${2:-out/bench-scaling}
texel="$build/bin/texel"
mkdir -p "$work"
counts=(5 10 20 40)
for n in "${counts[@]}"; do
  if [ ! -f "$work/ring-$n/transforms.json" ]; then
    "$texel" synth --out "$work/ring-$n" --scans "$n" --color-size 640x480 --depth-size 640x480 \
      --test-views 1 --test-size 1280x720 >/dev/null
  fi
  "$texel" bench "$work/ring-$n" --view test:0 --frames 3 --warmup 1 --modes default,blend --dolly 4 \
    --json "$work/bench-$n.json" 2>/dev/null >/dev/null
  "$texel" bench "$work/ring-$n" --view test:0 --frames 3 --warmup 1 --modes blend --dolly 4 --max-scans 8 \
    --no-lod-compare --json "$work/bench-$n-top8.json" 2>/dev/null >/dev/null
done
/usr/bin/python3 - "$work" "${counts[@]}" <<'PY'
import json, sys
work, counts = sys.argv[1], [int(c) for c in sys.argv[2:]]
rows = [json.load(open(f"{work}/bench-{n}.json")) for n in counts]
top = [json.load(open(f"{work}/bench-{n}-top8.json")) for n in counts]
b0 = {"default": rows[0]["modes"]["default"]["frame_ms"], "blend": rows[0]["modes"]["blend"]["frame_ms"],
      "full": rows[0]["lod"]["blend"]["frame_ms_full"], "top": top[0]["modes"]["blend"]["frame_ms"]}
print("| scans | default, LOD | blend, LOD | blend, full resolution | blend, LOD, --max-scans 8 | triangles (LOD / full) |")
print("|---:|---:|---:|---:|---:|---:|")
for n, j, t in zip(counts, rows, top):
    d, b = j["modes"]["default"]["frame_ms"], j["modes"]["blend"]["frame_ms"]
    lod, k = j["lod"]["blend"], t["modes"]["blend"]["frame_ms"]
    f = lod["frame_ms_full"]
    print(f"| {n} | {d:.0f} ms (x{d / b0['default']:.2f}) | {b:.0f} ms (x{b / b0['blend']:.2f}) | "
          f"{f:.0f} ms (x{f / b0['full']:.2f}) | {k:.0f} ms (x{k / b0['top']:.2f}) | "
          f"{lod['triangles'] / 1e6:.2f} M / {lod['triangles_full'] / 1e6:.2f} M |")
PY
