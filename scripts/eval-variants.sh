#!/usr/bin/env bash
# Measures renderer variants with `texel eval` on five synthetic scenes and two real captures,
# and prints each variant's PSNR change against the first, per mode (docs/DESIGN.md §4,
# "Measured variants"). A variant is a set of environment assignments for an experimental build
# (docs/experiments/*.patch), or "" for the build as it is:
#   scripts/eval-variants.sh build/bin/texel /tmp/ev "" "TEXEL_RHO=1.5,3" "TEXEL_RHO_K=1"
# About 1-2 minutes per variant on 2 cores.
set -euo pipefail
texel=$(realpath "${1:?usage: eval-variants.sh TEXEL WORKDIR VARIANT...}")
work=${2:?usage: eval-variants.sh TEXEL WORKDIR VARIANT...}
shift 2
[ $# -gt 0 ] || set -- ""
repo=$(cd "$(dirname "$0")/.." && pwd)
shared=${TEXEL_SHARED_DATA:-$repo/../shared/data}
mkdir -p "$work"
cd "$work"
synth() { [ -d "$1" ] || "$texel" synth --out "$1" "${@:2}" >/dev/null 2>&1; }
synth room
synth roomcap --poses cap --radius 1.5,5 --scans 8 --test-views 4
sets=(room roomcap)
for g in boxtextured avocado waterbottle; do
  if [ -d "$shared/gltf-$g" ]; then
    synth "$g" --scene "$shared/gltf-$g" --scans 8 --test-views 4 --poses cap
    sets+=("$g")
  fi
done
sets+=(7scenes icl)
i=0
for variant in "$@"; do
  for d in "${sets[@]}"; do
    case $d in
      7scenes) src=$repo/tests/data/7scenes-redkitchen-20 extra=(--protocol leave-one-out --every 4) ;;
      icl) src=$repo/tests/data/open3d-icl-livingroom-5 extra=(--protocol leave-one-out) ;;
      *) src=$d extra=() ;;
    esac
    env $variant "$texel" eval "$src" --modes default,best,blend --no-images --out "ev_${i}_$d" "${extra[@]}" \
      >/dev/null 2>"ev_${i}_$d.err" || echo "variant '$variant', $d: eval failed (ev_${i}_$d.err)" >&2
  done
  i=$((i + 1))
done
/usr/bin/python3 - "$work" "${#@}" "${sets[@]}" -- "$@" <<'EOF'
import json, os, sys
work, n = sys.argv[1], int(sys.argv[2])
rest = sys.argv[3:]
sets, variants = rest[:rest.index("--")], rest[rest.index("--") + 1:]
def psnr(i, d, mode):
    f = os.path.join(work, f"ev_{i}_{d}", "report.json")
    return json.load(open(f))["summary"][mode]["psnr"] if os.path.exists(f) else None
for mode in ("default", "best", "blend"):
    print(f"{mode:<24}" + "".join(f"{d:>12}" for d in sets) + f"{'mean':>10}")
    base = [psnr(0, d, mode) for d in sets]
    for i in range(n):
        row = [psnr(i, d, mode) for d in sets]
        label = (variants[i] or "as built")[:23]
        if i == 0:
            print(f"{label:<24}" + "".join(f"{v:12.3f}" if v is not None else f"{'-':>12}" for v in row))
            continue
        diff = [v - b if v is not None and b is not None else None for v, b in zip(row, base)]
        ok = [x for x in diff if x is not None]
        print(f"{label:<24}" + "".join(f"{x:+12.3f}" if x is not None else f"{'-':>12}" for x in diff)
              + f"{sum(ok) / max(1, len(ok)):+10.3f}")
EOF
