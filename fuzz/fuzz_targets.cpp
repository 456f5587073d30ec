// libFuzzer targets for texel's loaders (issue 9). One source, one binary per target: the
// target is chosen by FUZZ_TARGET at compile time (fuzz/CMakeLists.txt). Each target writes the
// input over one file of a small fixture dataset (built once per process from the bundled
// samples) and loads it. texel::Error is the expected answer to bad input; anything else (a
// crash, a sanitizer report, another exception) is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include <spdlog/spdlog.h>

#include "texel/core/error.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"
#include "texel/io/image_probe.h"

namespace fs = std::filesystem;
using namespace texel;

namespace {

fs::path g_root;     // this process's fixture folder
fs::path g_dataset;  // the dataset to load (or the file, for image targets)
fs::path g_target;   // the file each input replaces

void write(const fs::path& p, std::string_view bytes) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void copy_sample(const std::string& name, const std::initializer_list<const char*> keep) {
  g_dataset = g_root / name;
  const fs::path from = fs::path(TEXEL_TEST_DATA) / name;
  for (const char* rel : keep) {
    fs::create_directories((g_dataset / rel).parent_path());
    fs::copy_file(from / rel, g_dataset / rel, fs::copy_options::overwrite_existing);
  }
}

// A two-scan native dataset of 16x12 planes (transforms.json + images/ + depth/).
void native_fixture() {
  g_dataset = g_root / "native";
  TexelModel m;
  for (int i = 0; i < 2; ++i) {
    TexelImage s;
    s.name = i ? "b" : "a";
    Intrinsics k;
    k.w = 16;
    k.h = 12;
    k.fx = k.fy = 14;
    k.cx = 8;
    k.cy = 6;
    s.grid.model = DepthModel::Pinhole;
    s.grid.w = 16;
    s.grid.h = 12;
    s.grid.pinhole = k;
    s.color_intrinsics = k;
    s.range.assign(16 * 12, 2.0f);
    s.color = ImageU8(16, 12, 3, 128);
    s.world_from_color = Mat4d::Identity();
    s.world_from_color(0, 3) = 0.1 * i;
    s.color_from_depth = Mat4d::Identity();
    m.scans.push_back(std::move(s));
  }
  m.finalize();
  write_native_dataset(m, g_dataset);
}

void setup() {
  g_root = fs::temp_directory_path() / ("texel-fuzz-" + std::to_string(getpid()));
  fs::remove_all(g_root);
  fs::create_directories(g_root);
  const std::string t = FUZZ_TARGET;
  if (t == "transforms_json") {
    native_fixture();
    g_target = g_dataset / "transforms.json";
  } else if (t == "redwood_log") {
    copy_sample("open3d-icl-livingroom-5", {"color/00000.jpg", "depth/00000.png", "camera_primesense.json"});
    write(g_dataset / "rgbd.match", "depth/00000.png color/00000.jpg\n");
    g_target = g_dataset / "trajectory.log";
  } else if (t == "redwood_intrinsics") {
    copy_sample("open3d-icl-livingroom-5", {"color/00000.jpg", "depth/00000.png", "trajectory.log"});
    write(g_dataset / "rgbd.match", "depth/00000.png color/00000.jpg\n");
    g_target = g_dataset / "camera_primesense.json";
  } else if (t == "sevenscenes_pose") {
    copy_sample("7scenes-redkitchen-20", {"frame-000200.color.jpg", "frame-000200.depth.png"});
    g_target = g_dataset / "frame-000200.pose.txt";
  } else if (t == "sevenscenes_intrinsics") {
    copy_sample("7scenes-redkitchen-20", {"frame-000200.color.jpg", "frame-000200.depth.png", "frame-000200.pose.txt"});
    g_target = g_dataset / "camera-intrinsics.txt";
  } else if (t == "tum_lists") {
    // A TUM folder from one 7-Scenes frame; the input is groundtruth.txt, rgb.txt and depth.txt
    // concatenated with form feeds, so one input exercises all three parsers.
    copy_sample("7scenes-redkitchen-20", {"frame-000200.color.jpg", "frame-000200.depth.png"});
    fs::create_directories(g_dataset / "rgb");
    fs::create_directories(g_dataset / "depth");
    fs::rename(g_dataset / "frame-000200.color.jpg", g_dataset / "rgb/1.000000.jpg");
    fs::rename(g_dataset / "frame-000200.depth.png", g_dataset / "depth/1.008000.png");
    g_target = g_dataset / "rgb.txt";
  } else if (t == "stanford_ply") {
    copy_sample("stanford-bunny-range", {});
    fs::create_directories(g_dataset);
    write(g_dataset / "bun.conf", "camera 0 0 0 0 0 0 1\nbmesh bun000.ply 0 0 0 0 0 0 1\n");
    g_target = g_dataset / "bun000.ply";
  } else if (t == "kitti_calib") {
    copy_sample("kitti-object-000000", {"image_2/000000.png", "velodyne/000000.bin"});
    g_target = g_dataset / "calib/000000.txt";
  } else if (t == "kitti_bin") {
    copy_sample("kitti-object-000000", {"image_2/000000.png", "calib/000000.txt"});
    g_target = g_dataset / "velodyne/000000.bin";
  } else if (t == "depth_png16") {
    g_target = g_dataset = g_root / "d.png";
  } else if (t == "depth_exr") {
    g_target = g_dataset = g_root / "d.exr";
  } else if (t == "depth_pfm") {
    g_target = g_dataset = g_root / "d.pfm";
  } else if (t == "depth_tiff") {
    g_target = g_dataset = g_root / "d.tiff";
  } else if (t == "color_jpeg") {
    g_target = g_dataset = g_root / "c.jpg";
  } else if (t == "color_png") {
    g_target = g_dataset = g_root / "c.png";
  } else if (t != "image_probe") {
    std::fprintf(stderr, "unknown FUZZ_TARGET %s\n", FUZZ_TARGET);
    std::abort();
  }
  if (!g_target.empty()) fs::create_directories(g_target.parent_path());
}

void run(std::string_view data) {
  const std::string t = FUZZ_TARGET;
  if (t == "image_probe") {
    std::string error;
    (void)probe_image(data, error);
    return;
  }
  if (t == "tum_lists") {
    size_t a = data.find('\f'), b = a == std::string_view::npos ? a : data.find('\f', a + 1);
    write(g_dataset / "groundtruth.txt", data.substr(0, a));
    write(g_dataset / "rgb.txt", a == std::string_view::npos ? "1.0 rgb/1.000000.jpg\n" : data.substr(a + 1, b - a - 1));
    write(g_dataset / "depth.txt", b == std::string_view::npos ? "1.008 depth/1.008000.png\n" : data.substr(b + 1));
  } else {
    write(g_target, data);
  }
  if (t.rfind("depth_", 0) == 0) {
    (void)load_depth(g_dataset, t == "depth_png16" ? std::optional<double>(0.001) : std::nullopt);
  } else if (t.rfind("color_", 0) == 0) {
    (void)load_color(g_dataset, false);
  } else {
    (void)load_dataset(g_dataset);
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  setup();
  std::atexit([] {
    std::error_code ec;
    fs::remove_all(g_root, ec);
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    run(std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const Error&) {
    // the expected answer to bad input
  }
  return 0;
}
