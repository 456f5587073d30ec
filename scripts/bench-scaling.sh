#!/usr/bin/env bash
# Frame time against scan count when the scans are far (issue 7): rings of 5, 10, 20 and 40
# synthetic 640x480 RGB-D scans of the built-in room, one 1280x720 test view, seen from four
# times its distance to the scene (bench --dolly 4). Prints one line per scan count with the
# ratio to the 5-scan frame time of this run.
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
done
/usr/bin/python3 - "$work" "${counts[@]}" <<'PY'
import json, sys
work, counts = sys.argv[1], [int(c) for c in sys.argv[2:]]
rows = [json.load(open(f"{work}/bench-{n}.json")) for n in counts]
base = {m: rows[0]["modes"][m]["frame_ms"] for m in ("default", "blend")}
print("scans  default ms (x5-scan)  blend ms (x5-scan)  blend full-res ms  triangles drawn / full")
for n, j in zip(counts, rows):
    d, b = j["modes"]["default"]["frame_ms"], j["modes"]["blend"]["frame_ms"]
    lod = j["lod"]["blend"]
    print(f"{n:5d}  {d:8.1f} (x{d / base['default']:.2f})      {b:8.1f} (x{b / base['blend']:.2f})     "
          f"{lod['frame_ms_full']:8.1f}          {lod['triangles']} / {lod['triangles_full']}")
PY
