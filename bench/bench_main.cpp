// CPU micro-benchmarks (Google Benchmark): tessellation and normals of a 640x480 scan.
#include <benchmark/benchmark.h>

#include "texel/io/dataset.h"
#include "texel/model/tessellate.h"

using namespace texel;

static TexelImage bench_scan() {
  TexelImage s;
  Intrinsics k;
  k.fx = k.fy = 525;
  k.cx = 320;
  k.cy = 240;
  k.w = 640;
  k.h = 480;
  s.color_intrinsics = k;
  s.color = ImageU8(640, 480, 3, 128);
  ImageF d(640, 480, 1);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) d.at(u, v) = 2.0f + 0.3f * std::sin(u * 0.02f) + (u > 400 ? 0.5f : 0.0f);
  fill_pinhole_scan(s, d, DepthType::Z, k);
  return s;
}

static void BM_Normals(benchmark::State& state) {
  const TexelImage s = bench_scan();
  for (auto _ : state) benchmark::DoNotOptimize(estimate_normals(s));
}
BENCHMARK(BM_Normals)->Unit(benchmark::kMillisecond);

static void BM_Tessellate(benchmark::State& state) {
  const TexelImage s = bench_scan();
  for (auto _ : state) benchmark::DoNotOptimize(tessellate(s));
}
BENCHMARK(BM_Tessellate)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
