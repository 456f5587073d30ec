#!/usr/bin/env bash
# `make fuzz [FUZZ_SECONDS=N]`: builds the libFuzzer targets with clang (ASan + UBSan) into
# build-fuzz/ and runs each for N seconds on a corpus seeded from the bundled samples. Prints
# libFuzzer's summary line per target; fails on any crash, leak or timeout.
set -euo pipefail
SECONDS_PER_TARGET=${1:-60}
JOBS=${2:-$(nproc)}
B=build-fuzz
cmake -S . -B $B -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DTEXEL_FUZZ=ON -DTEXEL_BUILD_TESTS=OFF -DTEXEL_BUILD_BENCH=OFF >/dev/null
cmake --build $B -j "$JOBS" --target fuzzers
D=tests/data
seed() {  # seed TARGET FILES...
  local dir=$B/corpus/$1; shift
  mkdir -p "$dir"
  for f in "$@"; do [ -f "$f" ] && cp "$f" "$dir/"; done
  return 0
}
seed transforms_json $(find $D -name 'transforms*.json') tests/io/*.json
seed image_probe $D/7scenes-redkitchen-20/frame-000200.color.jpg $D/open3d-icl-livingroom-5/depth/00000.png $D/gltf-boxtextured/CesiumLogoFlat.png
seed depth_png16 $D/open3d-icl-livingroom-5/depth/00000.png $D/7scenes-redkitchen-20/frame-000200.depth.png
seed depth_exr
seed depth_pfm
seed depth_tiff
seed color_jpeg $D/7scenes-redkitchen-20/frame-000200.color.jpg
seed color_png $D/gltf-boxtextured/CesiumLogoFlat.png
seed stanford_ply $D/stanford-bunny-range/bun000.ply
seed redwood_log $D/open3d-icl-livingroom-5/trajectory.log $D/open3d-icl-livingroom-5/odometry.log
seed redwood_intrinsics $D/open3d-icl-livingroom-5/camera_primesense.json
seed sevenscenes_pose $D/7scenes-redkitchen-20/frame-000200.pose.txt
seed sevenscenes_intrinsics
printf '1.0 0 0 0 0 0 0 1\n1.004 0 0 0 0 0 0 1\n\f1.0 rgb/1.000000.jpg\n\f1.008 depth/1.008000.png\n' > /dev/null
mkdir -p $B/corpus/tum_lists && printf '1.004 0 0 0 0 0 0 1\n\f1.0 rgb/1.000000.jpg\n\f1.008 depth/1.008000.png\n' > $B/corpus/tum_lists/seed
seed kitti_calib $D/kitti-object-000000/calib/000000.txt
seed kitti_bin
# Small float images texel writes itself, for the EXR / PFM / TIFF seeds.
if [ -z "$(ls -A $B/corpus/depth_exr)" ]; then
  build/bin/texel synth --out $B/seed-synth --scans 1 --test-views 1 --color-size 32x24 --depth-size 16x12 >/dev/null 2>&1 || true
  cp $B/seed-synth/depth/*.exr $B/corpus/depth_exr/ 2>/dev/null || true
fi
[ -n "$(ls -A $B/corpus/depth_pfm)" ] || printf 'Pf\n4 2\n-1.0\n%s' "$(head -c 32 /dev/zero | tr '\0' '\100')" > $B/corpus/depth_pfm/seed.pfm
head -c 4096 $D/kitti-object-000000/velodyne/000000.bin > $B/corpus/kitti_bin/head.bin
fail=0
for bin in $B/bin/fuzz_*; do
  t=${bin##*/fuzz_}
  mkdir -p $B/corpus/$t $B/artifacts/$t
  log=$B/fuzz-$t.log
  if ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 "$bin" $B/corpus/$t -max_total_time="$SECONDS_PER_TARGET" \
      -timeout=20 -rss_limit_mb=4096 -max_len=1048576 -artifact_prefix=$B/artifacts/$t/ -print_final_stats=0 >"$log" 2>&1; then
    echo "$t: $(grep -E '^Done [0-9]+ runs' "$log" | tail -1)"
  else
    echo "$t: FAILED (see $log)"; tail -5 "$log"; fail=1
  fi
done
exit $fail
