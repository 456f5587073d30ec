#include "texel/eval/demo.h"

#include <fmt/format.h>

#include "texel/core/error.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/synth/synthesize.h"

namespace fs = std::filesystem;

namespace texel::eval {

DemoResult run_demo(const fs::path& dir, uint64_t seed) {
  // Each part is written atomically in turn, so the report's paths name the final files.
  // An existing file there is refused, as by every folder output, and so is a folder that is not an
  // earlier demo's (scene/, its first part): the demo writes into it part by part.
  check_output_folder(dir, {.marker = "scene"});
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) fail(dir, "cannot create the output folder: " + ec.message());
  DemoResult r;
  r.scene = dir / "scene";
  r.report = dir / "eval" / "report.md";
  r.picture = dir / "demo.png";
  synth::SynthOptions s;
  s.seed = seed;
  synth::synthesize(s, r.scene);
  const TexelModel model = load_dataset(r.scene);
  if (model.test_views.empty()) throw InternalError("demo scene has no test views");
  r.scans = model.scans.size();
  EvalOptions o;
  o.modes = {render::Mode::Default, render::Mode::ScanId, render::Mode::Reliability, render::Mode::Best,
             render::Mode::Blend};
  o.every = static_cast<int>(model.test_views.size());  // one held-out view: test:0
  r.eval = evaluate_to_dir(model, o, dir / "eval");
  fs::path compare;
  for (const auto& e : fs::directory_iterator(dir / "eval" / "views"))
    if (e.path().filename().string().find("_compare.png") != std::string::npos) compare = e.path();
  if (compare.empty()) throw InternalError("demo: the evaluation wrote no side-by-side image");
  write_file_atomic(r.picture, read_file(compare));
  return r;
}

std::string demo_table(const EvalReport& r) {
  std::string t = fmt::format("{:<12} {:>9} {:>7} {:>9}\n", "mode", "PSNR (dB)", "SSIM", "coverage");
  for (const auto& m : r.summary)
    t += fmt::format("{:<12} {:>9} {:>7} {:>9}\n", m.mode, format_measure(m.psnr, 2), format_measure(m.ssim, 4),
                     format_measure(m.coverage, 4));
  return t;
}

}  // namespace texel::eval
