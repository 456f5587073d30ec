# libFuzzer targets (make fuzz): configured with clang and -DTEXEL_FUZZ=ON, which instruments
# the whole library (fuzzer-no-link + ASan + UBSan) and builds one binary per target.
set(TEXEL_FUZZ_TARGETS
  transforms_json image_probe depth_png16 depth_exr depth_pfm depth_tiff color_jpeg color_png
  stanford_ply redwood_log redwood_intrinsics sevenscenes_pose sevenscenes_intrinsics tum_lists
  kitti_calib kitti_bin)
foreach(t ${TEXEL_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_targets.cpp)
  target_compile_definitions(fuzz_${t} PRIVATE FUZZ_TARGET="${t}" TEXEL_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")
  target_link_libraries(fuzz_${t} PRIVATE texel)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
list(TRANSFORM TEXEL_FUZZ_TARGETS PREPEND fuzz_ OUTPUT_VARIABLE _fuzz_bins)
add_custom_target(fuzzers DEPENDS ${_fuzz_bins})
