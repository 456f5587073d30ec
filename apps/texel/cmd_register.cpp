#include <cstdio>

#include "commands.h"
#include "stdout_check.h"
#include "texel/io/json_write.h"
#include "texel/io/atomic_file.h"
#include "texel/register/register.h"

namespace texel::app {

Runner add_register(CLI::App& app, Global&) {
  struct Opts {
    std::string dataset, out, method = "point-to-plane";
    size_t fix_scan = 0;
    int max_iterations = 20, stride = 0, max_neighbours = reg::RegisterOptions{}.max_neighbours;
    double max_distance = 0.1;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("DATASET", o->dataset, "Dataset folder or transforms.json")->required();
  app.add_option("--out", o->out, "Output native dataset folder (written atomically)")->required();
  app.add_option("--fix-scan", o->fix_scan, "The scan whose pose is kept (0-based)")
      ->check(non_negative())
      ->capture_default_str();
  app.add_option("--method", o->method, "point-to-plane or colored (adds an intensity-gradient term)")
      ->capture_default_str();
  app.add_option("--max-iterations", o->max_iterations, "Gauss-Newton iterations per stage")->capture_default_str();
  app.add_option("--max-correspondence-distance", o->max_distance, "Coarsest correspondence distance (metres)")
      ->capture_default_str();
  app.add_option("--stride", o->stride, "Use every N-th range sample (0 = automatic: about 80k points per scan, at most 4)")
      ->capture_default_str();
  app.add_option("--max-neighbours", o->max_neighbours,
                 "Pairs per scan: half of largest overlap, half spread over its others, plus what keeps the scans "
                 "connected (a pair is kept when either scan keeps it; 0 = every overlapping pair)")
      ->capture_default_str();
  app.add_flag("--json", o->json, "Print the report as JSON on stdout");
  return [o] {
    reg::RegisterOptions ro;
    ro.fix_scan = o->fix_scan;
    ro.method = reg::parse_method(o->method);
    ro.max_iterations = o->max_iterations;
    ro.max_correspondence_distance = o->max_distance;
    ro.stride = o->stride;
    ro.max_neighbours = o->max_neighbours;
    ro.check(0);
    check_output_folder(o->out, {.marker = "transforms.json", .input = o->dataset});  // before the load
    // The report goes out before the dataset is put in place: if stdout cannot take it (a full
    // disk), the command fails and leaves no output behind.
    reg::register_dataset(o->dataset, o->out, ro, [&](const reg::RegisterReport& r) {
      // "Nothing to refine" is not an error: the output holds the unchanged poses, exit 0.
      if (!r.refined) std::fprintf(stderr, "texel register: %s\n", r.message.c_str());
      print_to_stdout_checked(o->json ? report_json_text(reg::report_json(r)) + "\n" : reg::format_report(r));
    });
    return 0;
  };
}

}  // namespace texel::app
