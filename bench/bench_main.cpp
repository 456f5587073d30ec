// CPU micro-benchmarks (Google Benchmark): loading a real capture, normals and tessellation of a
// 640x480 scan, and the CPU reliability reference (DESIGN.md §4).
#include <benchmark/benchmark.h>

#include <array>
#include <random>
#include <vector>

#include "texel/io/dataset.h"
#include "texel/model/reliability.h"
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

// Decoding and converting the bundled ICL-NUIM sample (5 RGB-D frames of 640x480, Redwood layout).
static void BM_LoadRedwood(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(load_dataset(TEXEL_BENCH_DATA "/open3d-icl-livingroom-5"));
}
BENCHMARK(BM_LoadRedwood)->Unit(benchmark::kMillisecond);

// w = a_n^alpha a_p^beta a_r^gamma a_t^delta on random inputs, per fragment.
static void BM_ReliabilityReference(benchmark::State& state) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::array<double, 4>> in(4096);
  for (auto& x : in) x = {u(rng), u(rng), u(rng), u(rng) * 8};
  const ReliabilityParams p;
  for (auto _ : state) {
    double sum = 0;
    for (const auto& x : in)
      sum += reliability(normal_accuracy(x[0]), pov_confidence(x[1]), range_confidence(0.003, 0.003 + x[2] * 0.01),
                         triangle_reliability(x[3]), p);
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(in.size()));
}
BENCHMARK(BM_ReliabilityReference);

BENCHMARK_MAIN();
