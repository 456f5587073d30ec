// `texel register` timing (docs/PERFORMANCE.md "Registration"): 10 analytic 640x480 scans of a
// room (CPU ray casting, range noise on) with 1 degree / 2 cm pose error, refined from scratch.
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "../tests/register/analytic_scans.h"
#include "texel/register/register.h"

using namespace texel;

static void BM_Register10x640x480(benchmark::State& state) {
  test::AnalyticOptions o;
  o.scans = 10;
  o.w = 640;
  o.h = 480;
  o.pose_error_deg = 1;
  o.pose_error_m = 0.02;
  const test::AnalyticScene scene = test::make_analytic_scene(o);
  reg::RegisterOptions ro;
  ro.progress = false;
  if (const char* s = std::getenv("BENCH_STRIDE")) ro.stride = std::atoi(s);
  ro.degenerate_ratio = 0;  // this scene's weakest scan sits near the thresholds (docs/REGISTER.md)
  ro.degenerate_noise_ratio = 0;
  for (auto _ : state) {
    state.PauseTiming();
    TexelModel m = scene.model;
    state.ResumeTiming();
    const reg::RegisterReport r = reg::register_model(m, ro);
    if (!r.refined) {
      state.SkipWithError(r.message.c_str());
      break;
    }
    state.counters["pairs"] = static_cast<double>(r.pairs.size());
    state.counters["points"] = static_cast<double>(r.points);
  }
}
BENCHMARK(BM_Register10x640x480)->Unit(benchmark::kMillisecond)->Iterations(3);
