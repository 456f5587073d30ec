#!/usr/bin/env bash
# Reproduces docs/REGISTER.md "Over seeds" and "Uncertainty": for each seed, `texel synth
# --pose-error 1,0.02` (the built-in room, 6 scans of 160x120, default noise and beam), `texel
# register --json`, then each scan's pose error against true_poses.json relative to scan 0, the
# worst per seed, and over all refined scans the RMS of error / reported 1-sigma.
# Usage: [SCENE=glTF] scripts/register-seeds.sh [TEXEL] [SEEDS...] [-- extra register options]
# (SCENE: synthesise that scene instead of the built-in room.)
set -euo pipefail
texel=${1:-build/bin/texel}
shift || true
seeds=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do seeds+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
[ ${#seeds[@]} -gt 0 ] || seeds=(1 2 3 4 5 6)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for s in "${seeds[@]}"; do
  "$texel" synth --out "$work/in$s" --seed "$s" --pose-error 1,0.02 ${SCENE:+--scene "$SCENE"} >/dev/null 2>&1
  "$texel" register "$work/in$s" --out "$work/out$s" --json "$@" >"$work/report$s.json" 2>/dev/null
done
/usr/bin/python3 - "$work" "${seeds[@]}" <<'EOF'
import json, math, sys
work, seeds = sys.argv[1], sys.argv[2:]
def inv(m):  # rigid 4x4
    r = [[m[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(r[i][j] * m[j][3] for j in range(3)) for i in range(3)]
    return [r[0] + [t[0]], r[1] + [t[1]], r[2] + [t[2]], [0, 0, 0, 1]]
def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]
ratio_m, ratio_deg = [], []
for s in seeds:
    truth = json.load(open(f"{work}/in{s}/true_poses.json"))["frames"]
    out = json.load(open(f"{work}/out{s}/transforms.json"))["frames"]
    rep = json.load(open(f"{work}/report{s}.json"))
    t0, r0 = truth[0]["transform_matrix_true"], out[0]["transform_matrix"]
    worst_deg = worst_mm = 0.0
    for k in range(len(truth)):
        a = mul(inv(r0), out[k]["transform_matrix"])
        b = mul(inv(t0), truth[k]["transform_matrix_true"])
        d = mul(inv(b), a)
        deg = math.degrees(math.acos(max(-1.0, min(1.0, (d[0][0] + d[1][1] + d[2][2] - 1) / 2))))
        m = math.sqrt(sum(d[i][3] ** 2 for i in range(3)))
        worst_deg, worst_mm = max(worst_deg, deg), max(worst_mm, 1e3 * m)
        sc = rep["scans"][k]
        if sc["refined"] and sc["sigma_m"] > 0:
            ratio_m.append(m / sc["sigma_m"])
            ratio_deg.append(deg / sc["sigma_deg"])
    print(f"seed {s}: worst {worst_deg:.4f} deg {worst_mm:.2f} mm, refined {rep['refined']}")
if ratio_m:
    rms = lambda v: math.sqrt(sum(x * x for x in v) / len(v))
    print(f"{len(ratio_m)} refined scans: RMS error / 1-sigma {rms(ratio_m):.2f} (origin, largest {max(ratio_m):.2f}), "
          f"{rms(ratio_deg):.2f} (rotation, largest {max(ratio_deg):.2f})")
EOF
