#!/usr/bin/env bash
# The viewer while the camera moves (issue 6): a scripted orbit of 40 steps on a dataset (ICL
# living room by default) in a 1280x720 window under Xvfb, then the median times of the
# moving frames after the first 10 (dynamic resolution settles in a few frames): the whole frame as
# the user sees it (the frame rate) and the renderer's part of it.
#   scripts/bench-viewer.sh [BUILD_DIR] [DATASET]
set -euo pipefail
build=${1:-build}
dataset=${2:-tests/data/open3d-icl-livingroom-5}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
/usr/bin/python3 - "$work/orbit.json" <<'PY'
import json, sys
actions = [{"frame": i, "orbit": [0.02, 0]} for i in range(1, 41)] + [{"frame": 42, "quit": True}]
json.dump({"actions": actions}, open(sys.argv[1], "w"))
PY
xvfb-run -a -s "-screen 0 1280x720x24" "$build/bin/texel" view "$dataset" --script "$work/orbit.json" \
  --stats "$work/stats.json" >/dev/null 2>&1
/usr/bin/python3 - "$work/stats.json" <<'PY'
import json, statistics, sys
stats = json.load(open(sys.argv[1]))
for key, what in (("interval_ms", "whole frame (input, render, panel, swap)"), ("frame_ms", "render")):
    moving = stats[key][10:41]
    m = statistics.median(moving)
    print(f"{what}: median {m:.0f} ms ({1000 / m:.1f} FPS), range {min(moving):.0f}-{max(moving):.0f} ms "
          f"over {len(moving)} moving frames; first frames {[round(x) for x in stats[key][:5]]}")
print(f"while moving: resolution scale median {statistics.median(stats['scale'][10:41]):.2f}, "
      f"scans drawn median {statistics.median(stats['scans'][10:41])} (of {max(stats['scans'])})")
PY
