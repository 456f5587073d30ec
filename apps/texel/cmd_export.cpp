#include <cctype>
#include <cstdio>
#include <filesystem>
#include <system_error>

#include "commands.h"
#include "texel/core/error.h"
#include "texel/core/lower_case.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/ply_export.h"

namespace texel::app {

Runner add_export(CLI::App& app, Global&) {
  struct Opts {
    std::string dataset, ply, trajectory;
    bool per_scan = false, silhouettes = false;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("DATASET", o->dataset, "Dataset folder or transforms.json")->required();
  app.add_option("--ply", o->ply, "Output .ply file (merged; or a device, such as /dev/stdout), or the stem of per-scan files")->required();
  app.add_flag("--per-scan", o->per_scan, "One PLY per scan: OUT's stem + _<scan>.ply");
  app.add_flag("--silhouettes", o->silhouettes,
               "Boundary vertices half a cell outward, as the renderer draws them (the mesh then reaches as far as its samples' cells)");
  app.add_option("--trajectory", o->trajectory, "Redwood: the trajectory .log to use");
  return [o] {
    // PLY under its own name, never as keep.png nor as a bare name: a device (/dev/null,
    // /dev/stdout) or FIFO is written in place, and --per-scan's OUT is only its files' stem.
    // '-' is not stdout here (bench --json's is): taken for a file name it would surprise.
    const std::filesystem::path ply(o->ply);
    const std::string ext = lower_extension(ply);
    std::error_code ec;
    const auto st = std::filesystem::status(ply, ec);
    const bool special = std::filesystem::exists(st) && !std::filesystem::is_regular_file(st) &&
                         !std::filesystem::is_directory(st);
    if (o->ply == "-")
      throw Error("--ply '-': export writes PLY files, not to stdout: name a .ply file (or /dev/stdout)");
    if (ext != ".ply" && !(ext.empty() && (special || o->per_scan)))
      throw Error(ext.empty() ? fmt::format("{}: export writes PLY files: name it .ply", o->ply)
                              : fmt::format("{}: export writes PLY files: name it .ply, not '{}'", o->ply,
                                            ply.extension().string()));
    if (o->per_scan && (!ply.has_filename() || ply.stem().empty()))
      throw Error(fmt::format("--ply '{}': --per-scan needs a file name whose stem starts each scan's file", o->ply));
    if (!o->per_scan) check_output_file(o->ply);  // before the load (per-scan names need the scans)
    LoadOptions lo;
    if (!o->trajectory.empty()) lo.trajectory = o->trajectory;
    const TexelModel m = load_dataset(o->dataset, lo);
    for (const auto& p : export_ply(m, o->ply, {o->per_scan, o->silhouettes})) std::fprintf(stderr, "wrote %s\n", p.c_str());
    return 0;
  };
}

}  // namespace texel::app
