#include "texel/eval/demo.h"

#include <functional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "texel/io/json_write.h"
#include "texel/core/error.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/synth/synthesize.h"

namespace fs = std::filesystem;

namespace texel::eval {

namespace {

// The staged folder's path in a report, as the final one: the report names the files it will have.
std::string moved(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

void name_final_paths(const fs::path& report_dir, const AtomicDir& staged) {
  const std::string from = staged.path().string(), to = staged.final_path().string();
  nlohmann::json j = nlohmann::json::parse(read_file(report_dir / "report.json"));
  const std::function<void(nlohmann::json&)> walk = [&](nlohmann::json& v) {
    if (v.is_string()) v = moved(v.get<std::string>(), from, to);
    else if (v.is_structured())
      for (auto& e : v) walk(e);
  };
  walk(j);
  write_file_atomic(report_dir / "report.json", report_json_text(j) + "\n");
  write_file_atomic(report_dir / "report.md", moved(read_file(report_dir / "report.md"), from, to));
}

}  // namespace

DemoResult run_demo(const fs::path& dir, uint64_t seed) {
  // The whole folder is staged and renamed into place at the end, so an interrupted demo leaves
  // no part of a new one (nor a new scene beside an earlier demo's report). An existing file there
  // is refused, as by every folder output, and so is a folder that is not an earlier demo's: it
  // is replaced whole, so the mark is texel's own report (eval/report.json with its texel_version),
  // not a scene/ folder that a user's project may hold too.
  check_output_folder(dir, {.marker = "eval/report.json"});
  AtomicDir staged(dir);
  const fs::path root = staged.path();
  DemoResult r;
  r.scene = dir / "scene";
  r.report = dir / "eval" / "report.md";
  r.picture = dir / "demo.png";
  synth::SynthOptions s;
  s.seed = seed;
  synth::synthesize(s, root / "scene");
  const TexelModel model = load_dataset(root / "scene");
  if (model.test_views.empty()) throw InternalError("demo scene has no test views");
  r.scans = model.scans.size();
  EvalOptions o;
  o.modes = {render::Mode::Default, render::Mode::ScanId, render::Mode::Reliability, render::Mode::Best,
             render::Mode::Blend};
  o.every = static_cast<int>(model.test_views.size());  // one held-out view: test:0
  r.eval = evaluate_to_dir(model, o, root / "eval");
  name_final_paths(root / "eval", staged);
  fs::path compare;
  for (const auto& e : fs::directory_iterator(root / "eval" / "views"))
    if (e.path().filename().string().find("_compare.png") != std::string::npos) compare = e.path();
  if (compare.empty()) throw InternalError("demo: the evaluation wrote no side-by-side image");
  write_file_atomic(root / "demo.png", read_file(compare));
  staged.commit();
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
