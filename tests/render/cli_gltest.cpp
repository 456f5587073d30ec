// `texel render` end to end, and its one-line errors.
#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

#include <fmt/format.h>

#include "render/render_support.h"
#include "support/test_support.h"
#include "texel/core/error.h"
#include "texel/eval/bench.h"
#include "texel/gpu/limits.h"
#include "texel/gpu/shader.h"
#include "texel/io/atomic_file.h"
#include "texel/io/dataset.h"
#include "texel/io/image_io.h"

using namespace texel;
using namespace texel::test;
namespace fs = std::filesystem;

namespace {

fs::path small_dataset(const fs::path& dir) {
  const Eigen::Vector3i red(200, 40, 40);
  Scene s;
  s.rects.push_back(Rect{2, 0.0, {-1.5, -1.5}, {1.5, 1.5}});
  std::vector<TexelImage> scans;
  scans.push_back(scan_scene(s, look_at({0, 0, 2}, {0, 0, 0}), {64, 48, 60, 0, 1}, &red));
  scans.push_back(scan_scene(s, look_at({0.5, 0, 2}, {0, 0, 0}), {64, 48, 60, 0, 2}, &red));
  return write_dataset(make_model(std::move(scans)), dir / "ds");
}

}  // namespace

TEST(RenderCli, WritesPngAndDepth) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  const auto r = run_cli("render " + shell_quote(ds.string()) + " --mode best --view scan:1 --width 80 --height 60 --out " +
                         shell_quote((dir / "best.png").string()) + " --depth-out " + shell_quote((dir / "d.exr").string()));
  ASSERT_EQ(r.code, 0) << r.err;
  const ImageU8 img = load_color(dir / "best.png", true);
  EXPECT_EQ(img.w, 80);
  EXPECT_EQ(img.h, 60);
  EXPECT_EQ(img.c, 4);
  EXPECT_TRUE(near_color(img, 40, 30, Eigen::Vector3i(200, 40, 40)));
  EXPECT_EQ(img.at(40, 30, 3), 255);
  const DepthImage d = load_depth(dir / "d.exr", 1.0);
  // Scan 1 sits at (0.5, 0, 2) looking at the origin: the central ray meets the plane there,
  // sqrt(0.5^2 + 2^2) m away (pixel 40 is half a pixel off the centre: 1 mm).
  EXPECT_NEAR(d.values.at(40, 30), std::sqrt(4.25), 0.005);
}

// --out picks the format by its extension: a .jpg holds JPEG bytes (not PNG bytes under a JPEG
// name), with the same picture; an extension texel cannot write is refused before rendering.
TEST(RenderCli, OutputFormatFollowsTheExtension) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  const std::string base = "render " + shell_quote(ds.string()) + " --mode best --view scan:1 --width 80 --height 60 --out ";
  for (const char* name : {"a.jpg", "a.JPEG", "a.bmp", "a.tif"}) {
    const auto r = run_cli(base + shell_quote((dir / name).string()));
    ASSERT_EQ(r.code, 0) << name << ": " << r.err;
    std::ifstream in(dir / name, std::ios::binary);
    unsigned char magic[2] = {0, 0};
    in.read(reinterpret_cast<char*>(magic), 2);
    const std::string ext = fs::path(name).extension().string();
    if (ext == ".bmp") {  // texel's loaders do not read BMP: the magic only
      EXPECT_TRUE(magic[0] == 'B' && magic[1] == 'M') << name;
      continue;
    }
    if (ext == ".tif") {
      EXPECT_TRUE(magic[0] == 'I' && magic[1] == 'I') << name;
    } else {
      EXPECT_TRUE(magic[0] == 0xFF && magic[1] == 0xD8) << name;
    }
    const ImageU8 img = load_color(dir / name);
    EXPECT_EQ(img.w, 80) << name;
    EXPECT_TRUE(near_color(img, 40, 30, Eigen::Vector3i(200, 40, 40), ext == ".tif" ? 0 : 6)) << name;
  }
  const auto gif = run_cli(base + shell_quote((dir / "a.gif").string()));
  EXPECT_EQ(gif.code, 1);
  EXPECT_NE(gif.err.find("cannot write '.gif' images"), std::string::npos) << gif.err;
  EXPECT_EQ(std::count(gif.err.begin(), gif.err.end(), '\n'), 1) << gif.err;
  EXPECT_FALSE(fs::exists(dir / "a.gif"));
  const auto depth = run_cli(base + shell_quote((dir / "b.png").string()) + " --depth-out " + shell_quote((dir / "d.png").string()));
  EXPECT_EQ(depth.code, 1);
  EXPECT_NE(depth.err.find("--depth-out writes OpenEXR"), std::string::npos) << depth.err;
  EXPECT_FALSE(fs::exists(dir / "b.png"));
  EXPECT_FALSE(fs::exists(dir / "d.png"));
}

TEST(RenderCli, CameraFileAndBackground) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  std::ofstream(dir / "cam.json") << R"({"transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,1.0],[0,0,0,1]],
    "fl_x": 8, "w": 40, "h": 30})";
  const auto r = run_cli("render " + shell_quote(ds.string()) + " --mode default --camera " +
                         shell_quote((dir / "cam.json").string()) + " --background 0,255,0 --samples 1 --out " +
                         shell_quote((dir / "c.png").string()));
  ASSERT_EQ(r.code, 0) << r.err;
  const ImageU8 img = load_color(dir / "c.png", true);
  EXPECT_EQ(img.w, 40);
  EXPECT_EQ(img.at(20, 15, 3), 255);  // the plane, 1 m away, fills the middle
  EXPECT_EQ(img.at(0, 0, 3), 0);  // its ray meets z = 0 at x = -2.4 m, beyond the plane: alpha 0
  EXPECT_TRUE(near_color(img, 0, 0, Eigen::Vector3i(0, 255, 0), 0));
  // A camera beyond the render limit is named, and --width makes it renderable.
  std::ofstream(dir / "big.json") << R"({"transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,1.0],[0,0,0,1]],
    "fl_x": 8000, "w": 20000, "h": 15000})";
  const std::string big = "render " + shell_quote(ds.string()) + " --mode default --samples 1 --camera " +
                          shell_quote((dir / "big.json").string()) + " --out " + shell_quote((dir / "big.png").string());
  const auto refused = run_cli(big);
  EXPECT_EQ(refused.code, 1);
  EXPECT_NE(refused.err.find("big.json: the camera is 20000x15000, beyond the render limit of 16384"), std::string::npos)
      << refused.err;
  EXPECT_FALSE(fs::exists(dir / "big.png"));
  const auto resized = run_cli(big + " --width 40");
  ASSERT_EQ(resized.code, 0) << resized.err;
  EXPECT_EQ(load_color(dir / "big.png", true).h, 30);
}

// A --camera file's size comes from 'w' and 'h', else from the image its file_path names, else
// from --width x --height (camera_angle_x then spans that width, FORMAT.md's rule). The image is
// opened only when the size must come from it: a frame copied out of transforms_test.json names
// its image relative to that file, not to where the camera file now is.
TEST(RenderCli, CameraFileSizeFromItsKeysItsImageOrTheRenderSize) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  const fs::path views = dir / "views";
  fs::create_directories(views);
  auto render = [&](const std::string& name, const std::string& keys, const std::string& extra) {
    std::ofstream(views / (name + ".json"))
        << R"({"transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,1.0],[0,0,0,1]], )" << keys << "}";
    return run_cli("render " + shell_quote(ds.string()) + " --mode default --samples 1 --camera " +
                   shell_quote((views / (name + ".json")).string()) + extra + " --out " +
                   shell_quote((dir / (name + ".png")).string()));
  };
  const auto one_line = [](const CmdResult& r) { return std::count(r.err.begin(), r.err.end(), '\n') == 1; };

  // A frame copied out of transforms_test.json: its image is not there, and is not needed.
  const auto copied = render("copied", R"("file_path": "images_test/test_000.png", "fl_x": 8, "w": 40, "h": 30)", "");
  ASSERT_EQ(copied.code, 0) << copied.err;
  const ImageU8 c = load_color(dir / "copied.png", true);
  EXPECT_EQ(c.w, 40);
  EXPECT_EQ(c.h, 30);

  // Without 'w' and 'h' the size must come from the image: its absence names the camera file and
  // the path tried (relative to the camera file), even where --width and --height are given.
  const fs::path image = views / "images_test" / "test_000.png";
  for (const std::string extra : {"", " --width 40 --height 30"}) {
    const auto missing = render("missing", R"("file_path": "images_test/test_000.png", "camera_angle_x": 1.0)", extra);
    EXPECT_EQ(missing.code, 1) << extra;
    EXPECT_NE(missing.err.find("missing.json: no 'w' and 'h', so the size comes from file_path's image, " + image.string() +
                               ": file not found"),
              std::string::npos)
        << missing.err;
    EXPECT_TRUE(one_line(missing)) << missing.err;
    EXPECT_FALSE(fs::exists(dir / "missing.png"));
  }
  // With the image there, its size is the camera's.
  fs::create_directories(image.parent_path());
  save_png(image, ImageU8(20, 16, 3));
  const auto from_image = render("from_image", R"("file_path": "images_test/test_000.png", "camera_angle_x": 1.0)", "");
  ASSERT_EQ(from_image.code, 0) << from_image.err;
  EXPECT_EQ(load_color(dir / "from_image.png", true).w, 20);
  EXPECT_EQ(load_color(dir / "from_image.png", true).h, 16);

  // Only camera_angle_x: --width x --height is the size, the focal length w / (2 tan(angle / 2))
  // over that width, as the dataset loader reads camera_angle_x: the same picture as that fl_x.
  const auto angle = render("angle", R"("camera_angle_x": 1.0)", " --width 40 --height 30");
  ASSERT_EQ(angle.code, 0) << angle.err;
  const auto focal = render("focal", fmt::format(R"("fl_x": {:.17g}, "w": 40, "h": 30)", 40 / (2 * std::tan(0.5))), "");
  ASSERT_EQ(focal.code, 0) << focal.err;
  const ImageU8 a = load_color(dir / "angle.png", true), f = load_color(dir / "focal.png", true);
  EXPECT_EQ(a.w, 40);
  EXPECT_EQ(a.h, 30);
  EXPECT_TRUE(a.data == f.data);
  EXPECT_EQ(a.at(20, 15, 3), 255);  // the plane fills the middle
  // One of the two does not make a size.
  const auto half = render("half", R"("camera_angle_x": 1.0)", " --width 40");
  EXPECT_EQ(half.code, 1);
  EXPECT_NE(half.err.find("half.json: image size unknown"), std::string::npos) << half.err;
  EXPECT_NE(half.err.find("both --width and --height"), std::string::npos) << half.err;
  EXPECT_TRUE(one_line(half)) << half.err;
}

TEST(RenderCli, ClearOneLineErrors) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  const std::string base = "render " + shell_quote(ds.string()) + " --out " + shell_quote((dir / "x.png").string());
  const std::pair<const char*, const char*> cases[] = {
      {" --lod maybe", "--lod: expected on or off"},
      {" --lod-pixels 0", "--lod-pixels must be in"},
      {" --max-scans -2", "--max-scans must be >= 0"},
      {" --compositor lists --list-budget 0.5", "--list-budget must be in 1..1048576 MiB"},
      {" --compositor lists --list-budget 1e15", "--list-budget must be in 1..1048576 MiB"},
      {" --mode xray --xray-opacity 1.5", "--xray-opacity must be in (0, 1]"},
      {" --mode shiny", "unknown mode 'shiny'"},
      {" --samples 3", "--samples must be 1, 4, 9 or 16"},
      {" --exclude-scan 7", "--exclude-scan 7: the model has 2 scans"},
      {" --exclude-scan 1 --exclude-scan 0 --exclude-scan 1", "--exclude-scan leaves out all 2 scans"},
      {" --width 16384 --height 16384 --samples 16", "exceeds the GPU limit"},
      {" --view scan:5", "the dataset has 2 scans"},
      {" --view test:0", "the dataset has no test views"},
      {" --background 1,2", "three components"},
      {" --beta -1", "--beta must be an exponent in 0..100"},
      {" --beta 1e308", "--beta must be an exponent in 0..100"},
      {" --k-tau 1e308", "--k-tau must be in 0..1000"},
      {" --background 0.5,128,0", "mixes scales"},
      {" --background 0,0,0,", "is not R,G,B numbers"},
      {" --background 0x10,0,0", "is not R,G,B numbers"},
      {" --background nan,0,0", "is not R,G,B numbers"},
      {" --view scan:+1", "expected scan:K or test:K"},
      {" --view 'scan: 1'", "expected scan:K or test:K"},
  };
  for (auto [args, message] : cases) {
    const auto r = run_cli(base + args);
    EXPECT_EQ(r.code, 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
}

// Options the chosen mode does not use are named in a warning, and the render goes on.
TEST(RenderCli, OptionsTheModeIgnoresAreWarnedAbout) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  const std::string base = "render " + shell_quote(ds.string()) + " --samples 1 --out " + shell_quote((dir / "x.png").string());
  const std::pair<const char*, const char*> cases[] = {
      {" --mode xray --compositor projective", "--compositor applies to --mode best and blend; xray always composites"},
      {" --mode default --compositor passes", "--compositor applies to --mode best and blend; default has no compositor"},
      {" --mode blend --reliability-term normal", "--reliability-term applies to --mode reliability only; this is blend"},
      {" --mode best --xray-opacity 0.5", "--xray-opacity applies to --mode xray only; this is best"},
      {" --mode default --beta 3", "the reliability options (--alpha, --beta, --gamma, --delta, --k-tau, --c-tau) apply to"},
      {" --lod off --lod-pixels 4", "--lod-pixels applies with --lod on"},
      {" --mode blend --list-budget 64", "--list-budget applies to --compositor lists and --mode xray"},
  };
  for (const auto& [args, warning] : cases) {
    const auto r = run_cli(base + args);
    EXPECT_EQ(r.code, 0) << args << ": " << r.err;
    EXPECT_NE(r.err.find(warning), std::string::npos) << args << ": " << r.err;
  }
  const auto quiet = run_cli(base + " --mode best --compositor passes --xray-opacity 0.35 --beta 3");
  EXPECT_EQ(quiet.code, 0) << quiet.err;
  EXPECT_EQ(quiet.err.find("warning"), std::string::npos) << quiet.err;
}

TEST(RenderCli, ScaleOptionsAndGpuReport) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  const std::string base = "render " + shell_quote(ds.string()) + " --out " + shell_quote((dir / "x.png").string());
  for (const char* args : {" --mode xray", " --mode xray --xray-complexity", " --compositor lists", " --lod off",
                           " --lod on --lod-pixels 4", " --max-scans 1"}) {
    const auto r = run_cli(base + args);
    EXPECT_EQ(r.code, 0) << args << ": " << r.err;
    EXPECT_GT(load_color(dir / "x.png", true).at(32, 24, 3), 100) << args;  // xray: opacity, not coverage
  }
  const auto info = run_cli("info " + shell_quote(ds.string()) + " --gpu --json");
  ASSERT_EQ(info.code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  ASSERT_EQ(j["scans"].size(), 2u);
  size_t sum = 0;
  for (const auto& s : j["scans"]) {
    EXPECT_GT(s["bytes"].get<size_t>(), 64u * 48 * 8);  // at least range + normals
    EXPECT_GT(s["triangle_count"].get<size_t>(), 1000u);
    sum += s["bytes"].get<size_t>();
  }
  EXPECT_EQ(j["total_bytes"].get<size_t>(), sum);
  EXPECT_GT(j["limits"]["max_texture_size"].get<int>(), 1000);
  // The frame at the default view (scan:0 here), size and samples: 2 x 2 supersamples.
  const auto& fr = j["frame"];
  const size_t sw = fr["width"].get<size_t>() * 2, sh = fr["height"].get<size_t>() * 2;
  EXPECT_EQ(fr["samples"].get<int>(), 4);
  EXPECT_EQ(fr["layer_bytes_per_scan"].get<size_t>(), sw * sh * 12);
  EXPECT_EQ(fr["target_bytes"].get<size_t>(), sw * sh * 60 + sw * sh / 4 * 8);
  EXPECT_TRUE(fr["one_geometry_pass"].get<bool>());
  const auto text = run_cli("info " + shell_quote(ds.string()) + " --gpu --view scan:1 --width 32 --samples 1");
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("at 32x24, 1 sample: "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("all 2 scans in one geometry pass"), std::string::npos) << text.out;
  // Not even one layer within --layer-budget (FrameTargets::layers_that_fit still gives the
  // renderer 1): said so, and what the renderer then does, not "1 within --layer-budget 1 MiB".
  const std::string huge = "info " + shell_quote(ds.string()) + " --gpu --width 4000 --height 3000 --samples 16";
  const auto over = run_cli(huge + " --layer-budget 1");
  ASSERT_EQ(over.code, 0) << over.err;
  EXPECT_NE(over.out.find("2197.3 MiB of layers per drawn scan, not even one within --layer-budget 1 MiB: passes still "
                          "draws all 2 scans in batches of one, the one layer over the budget"),
            std::string::npos)
      << over.out;
  EXPECT_NE(over.out.find("auto chooses those batches or projective"), std::string::npos) << over.out;
  EXPECT_EQ(over.out.find("1 within --layer-budget"), std::string::npos) << over.out;
  const auto over_json = nlohmann::json::parse(run_cli(huge + " --layer-budget 1 --json").out)["frame"];
  EXPECT_FALSE(over_json["one_layer_fits"].get<bool>());
  EXPECT_EQ(over_json["one_layer_over"], "layer_budget");
  EXPECT_EQ(over_json["layers_fit"].get<int>(), 1);
  EXPECT_TRUE(fr["one_layer_fits"].get<bool>());
  EXPECT_TRUE(fr["one_layer_over"].is_null());
  // The frame's targets alone beyond the free memory (TEXEL_GPU_MEMORY_MIB: a driver that reports
  // 64 MiB free; the scans fit): said so. Where the driver reports none, nothing to compare with.
  EXPECT_TRUE(fr["targets_fit_free"].is_null() || fr["targets_fit_free"].get<bool>()) << fr.dump();
  setenv("TEXEL_GPU_MEMORY_MIB", "64", 1);
  const std::string big = "info " + shell_quote(ds.string()) + " --gpu --width 1000 --height 750 --samples 16";
  const auto tight = run_cli(big);
  const auto tight_json = nlohmann::json::parse(run_cli(big + " --json").out)["frame"];
  unsetenv("TEXEL_GPU_MEMORY_MIB");
  ASSERT_EQ(tight.code, 0) << tight.err;
  EXPECT_NE(tight.out.find("the frame's targets alone (692.4 MiB) exceed the 64.0 MiB free: render and bench refuse this frame"),
            std::string::npos)
      << tight.out;
  EXPECT_NE(tight.out.find("not even one within three quarters of the 64 MiB free"), std::string::npos) << tight.out;
  EXPECT_FALSE(tight_json["targets_fit_free"].get<bool>());
  EXPECT_EQ(tight_json["free_bytes"].get<int64_t>(), int64_t{64} << 20);
  EXPECT_EQ(tight_json["one_layer_over"], "free_memory");
  const auto bad = run_cli("info " + shell_quote(ds.string()) + " --gpu --samples 3");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("--samples must be 1, 4, 9 or 16"), std::string::npos) << bad.err;
  const auto alone = run_cli("info " + shell_quote(ds.string()) + " --samples 16");  // the frame's options need --gpu
  EXPECT_EQ(alone.code, 1);
  EXPECT_NE(alone.err.find("--gpu"), std::string::npos) << alone.err;
  // Every key of plain --json is there too, per scan as well.
  const auto plain = nlohmann::json::parse(run_cli("info " + shell_quote(ds.string()) + " --json").out);
  for (auto it = plain.begin(); it != plain.end(); ++it) EXPECT_TRUE(j.contains(it.key())) << it.key();
  for (auto it = plain["scans"][0].begin(); it != plain["scans"][0].end(); ++it)
    EXPECT_EQ(j["scans"][0][it.key()], it.value()) << it.key();
}

TEST(RenderCli, ModelThatDoesNotFitIsAClearError) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  // TEXEL_GPU_MEMORY_MIB stands in for a driver that reports 10 KiB free (the child inherits it).
  setenv("TEXEL_GPU_MEMORY_MIB", "0.01", 1);
  for (const std::string& cmd : {"info " + shell_quote(ds.string()) + " --gpu",
                                "render " + shell_quote(ds.string()) + " --out " + shell_quote((dir / "x.png").string())}) {
    const auto r = run_cli(cmd);
    EXPECT_EQ(r.code, 1) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("MiB free"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  unsetenv("TEXEL_GPU_MEMORY_MIB");
  EXPECT_FALSE(fs::exists(dir / "x.png"));
}

// Robustness sweep B1, B5: an --out that is a device or FIFO is written in place (never
// replaced), a symbolic link is followed, a folder is a clear error.
TEST(RenderCli, OutputsThatAreNotRegularFiles) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  const std::string base = "render " + shell_quote(ds.string()) + " --width 32 --height 24 --samples 1 --out ";
  const fs::path node = dir / "null";
  if (::mknod(node.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) {
    const auto r = run_cli(base + shell_quote(node.string()) + " --depth-out " + shell_quote(node.string()));
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::is_character_file(fs::symlink_status(node))) << "the device node was replaced";
  }
  const fs::path fifo = dir / "pipe.png";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string png;
  std::thread reader([&] {
    std::ifstream f(fifo, std::ios::binary);
    png.assign(std::istreambuf_iterator<char>(f), {});
  });
  const auto r = run_cli(base + shell_quote(fifo.string()));
  reader.join();
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
  EXPECT_EQ(png.substr(1, 3), "PNG");
  fs::create_directories(dir / "real");
  std::ofstream(dir / "real" / "o.png") << "old";
  fs::create_symlink("real/o.png", dir / "link.png");
  EXPECT_EQ(run_cli(base + shell_quote((dir / "link.png").string())).code, 0);
  EXPECT_TRUE(fs::is_symlink(dir / "link.png"));
  EXPECT_EQ(load_color(dir / "real" / "o.png", true).w, 32);
  fs::create_directories(dir / "target");
  const auto folder = run_cli(base + shell_quote((dir / "target").string()));
  EXPECT_EQ(folder.code, 1);
  EXPECT_NE(folder.err.find("target: is a folder, expected a file"), std::string::npos) << folder.err;
  EXPECT_TRUE(fs::is_directory(dir / "target"));
}

// Robustness sweep B2, B3: --out and --depth-out are committed together or not at all, and may
// not name the same file.
TEST(RenderCli, OutAndDepthOutTogether) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  const fs::path out = dir / "o.png";
  std::ofstream(out) << "old";
  const std::string base = "render " + shell_quote(ds.string()) + " --width 32 --height 24 --samples 1 --out " +
                           shell_quote(out.string()) + " --depth-out ";
  auto old_kept = [&] {
    std::ifstream f(out, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {}) == "old";
  };
  const auto missing = run_cli(base + shell_quote((dir / "nodir" / "d.exr").string()));
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("d.exr"), std::string::npos) << missing.err;
  EXPECT_TRUE(old_kept()) << "a failed render replaced --out";
  for (const fs::path& same : {out, dir / "." / "o.png"}) {
    const auto r = run_cli(base + shell_quote(same.string()));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("--out and --depth-out name the same file"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(old_kept());
  }
  fs::create_symlink("o.png", dir / "alias.exr");
  EXPECT_NE(run_cli(base + shell_quote((dir / "alias.exr").string())).err.find("name the same file"), std::string::npos);
  EXPECT_TRUE(old_kept());
  size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 3u) << "only ds, o.png and alias.exr: no temporaries left";
  const auto ok = run_cli(base + shell_quote((dir / "d.exr").string()));
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(load_color(out, true).w, 32);
  EXPECT_EQ(load_depth(dir / "d.exr", 1.0).values.w, 32);
}

// Robustness sweep B6: a scan whose range grid has no cell (1x1) is drawn as nothing, with one
// warning, and the others render; excluding it works; info --gpu agrees.
TEST(RenderCli, TooSmallScanRendersWithTheOthers) {
  const fs::path dir = temp_dir();
  const Eigen::Vector3i red(200, 40, 40);
  Scene s;
  s.rects.push_back(Rect{2, 0.0, {-1.5, -1.5}, {1.5, 1.5}});
  std::vector<TexelImage> scans;
  scans.push_back(scan_scene(s, look_at({0, 0, 2}, {0, 0, 0}), {1, 1, 1, 0, 1}, &red));
  scans.push_back(scan_scene(s, look_at({0.5, 0, 2}, {0, 0, 0}), {64, 48, 60, 0, 2}, &red));
  const fs::path ds = write_dataset(make_model(std::move(scans)), dir / "ds");
  const std::string base = "render " + shell_quote(ds.string()) + " --width 32 --height 24 --samples 1 --view scan:1 --out " +
                           shell_quote((dir / "x.png").string());
  for (const char* extra : {"", " --exclude-scan 0", " --mode default", " --compositor passes"}) {
    const auto r = run_cli(base + extra);
    ASSERT_EQ(r.code, 0) << extra << ": " << r.err;
    EXPECT_NE(r.err.find("range grid 1x1 is too small to tessellate"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    const ImageU8 img = load_color(dir / "x.png", true);
    EXPECT_EQ(img.at(16, 12, 3), 255) << extra;
    EXPECT_TRUE(near_color(img, 16, 12, red)) << extra;
  }
  const auto info = run_cli("info " + shell_quote(ds.string()) + " --gpu --json");
  ASSERT_EQ(info.code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  ASSERT_EQ(j["scans"].size(), 2u);
  EXPECT_EQ(j["scans"][0]["triangle_count"].get<size_t>(), 0u);
  EXPECT_GT(j["scans"][1]["triangle_count"].get<size_t>(), 1000u);
}

// bench under auto (the default) times projective, passes and lists: a lists candidate over
// --list-budget is not run, and said so (text and JSON), while auto, projective and passes are
// still reported; an explicit --compositor lists that overflows is an error, as in render.
TEST(BenchCli, AutoSkipsAListsCandidateOverItsBudget) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  const std::string base = "bench " + shell_quote(ds.string()) +
                           " --width 160 --height 120 --frames 1 --warmup 0 --modes best --no-lod-compare --list-budget 1";
  const auto r = run_cli(base + " --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& best = j.at("modes").at("best");
  EXPECT_TRUE(best.at("compositors").contains("projective")) << best.dump();
  EXPECT_TRUE(best.at("compositors").contains("passes")) << best.dump();
  EXPECT_FALSE(best.at("compositors").contains("lists")) << best.dump();
  EXPECT_FALSE(best.contains("lists")) << best.dump();
  const std::string why = best.at("not_run").at("lists").get<std::string>();
  EXPECT_NE(why.find("over the list budget of 1 MiB"), std::string::npos) << why;
  EXPECT_NE(best.at("auto").get<std::string>(), "lists");
  EXPECT_GT(best.at("auto_ratio_to_default").get<double>(), 0);
  EXPECT_GT(best.at("frame_ms").get<double>(), 0);
  EXPECT_NE(r.err.find("lists: not run: fragment lists need"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("error"), std::string::npos) << r.err;
  // Asked for by name, the lists must fit.
  const auto lists = run_cli(base + " --compositor lists");
  EXPECT_EQ(lists.code, 1) << lists.err;
  EXPECT_NE(lists.err.find("over the list budget of 1 MiB"), std::string::npos) << lists.err;
  // The need in enough decimals to read above the budget (it read "(1 MiB) ... of 1 MiB").
  std::smatch need;
  ASSERT_TRUE(std::regex_search(lists.err, need, std::regex("nodes \\(([0-9]+\\.[0-9]{2,}) MiB\\)"))) << lists.err;
  EXPECT_GT(std::stod(need[1]), 1.0) << lists.err;
  // One line (after --warmup 0's warning).
  const size_t error_at = std::min(lists.err.find("error:"), lists.err.size());
  EXPECT_EQ(std::count(lists.err.begin() + error_at, lists.err.end(), '\n'), 1) << lists.err;
}

// bench's auto skips a lists candidate that does not fit (texel::DoesNotFit) and nothing else:
// with lists.frag.glsl swapped (in this process) for one that does not compile, a lists candidate
// over --list-budget is still not run (the budget is checked before the shader is built), while
// one within it fails the bench with the compiler's error, as render fails, not "not run", exit 0.
TEST(BenchCli, AutoFailsOnAListsErrorThatIsNotMemory) {
  const fs::path dir = temp_dir();
  const fs::path ds = small_dataset(dir);
  struct Swap {  // the embedded source, restored for the tests after this one
    const char*& text = const_cast<const char*&>(gpu::embedded_shaders().at("lists.frag.glsl"));
    const char* saved = text;
    Swap() { text = "void main() { this is not glsl; }\n"; }
    ~Swap() { text = saved; }
  } swap;
  eval::BenchOptions o;
  o.width = 160;
  o.height = 120;
  o.frames = 1;
  o.warmup = 0;
  o.modes = {render::Mode::Best};
  o.lod_compare = false;
  o.render.list_budget_mib = 1;
  const auto j = eval::run_bench(ds, o);
  const auto& best = j.at("modes").at("best");
  EXPECT_NE(best.at("not_run").at("lists").get<std::string>().find("over the list budget of 1 MiB"), std::string::npos)
      << best.dump();
  EXPECT_TRUE(best.at("compositors").contains("projective")) << best.dump();
  o.render.list_budget_mib = render::RenderOptions{}.list_budget_mib;
  try {
    const auto ran = eval::run_bench(ds, o);
    ADD_FAILURE() << "bench reported the lists' shader failure as: " << ran.at("modes").at("best").dump();
  } catch (const DoesNotFit& e) {
    ADD_FAILURE() << "a shader failure thrown as DoesNotFit: " << e.what();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("shader lists.frag.glsl failed to compile"), std::string::npos) << e.what();
  }
}

// What does not fit is a DoesNotFit (check_fits, GL_OUT_OF_MEMORY, the lists' limits); any other
// GL error is a plain Error, which bench's auto does not take for a candidate that does not fit.
TEST(BenchCli, OnlyWhatDoesNotFitIsDoesNotFit) {
  gl().make_current();
  setenv("TEXEL_GPU_MEMORY_MIB", "1", 1);  // a driver that reports 1 MiB free
  EXPECT_THROW(gpu::check_fits(int64_t{2} << 20, "a test buffer"), DoesNotFit);
  unsetenv("TEXEL_GPU_MEMORY_MIB");
  GLuint buf = 0;
  glCreateBuffers(1, &buf);
  glNamedBufferStorage(buf, -1, nullptr, 0);  // GL_INVALID_VALUE
  try {
    gpu::check_gl("a negative buffer size");
    ADD_FAILURE() << "no GL error";
  } catch (const DoesNotFit& e) {
    ADD_FAILURE() << "a GL error that is not GL_OUT_OF_MEMORY thrown as DoesNotFit: " << e.what();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("OpenGL error 0x501 while a negative buffer size"), std::string::npos) << e.what();
  }
  glDeleteBuffers(1, &buf);
}

// A file output never replaces synth's true_poses.json (register reads it), as it never replaces
// transforms.json: bench --json once wrote over it and exited 0.
TEST(BenchCli, JsonNeverReplacesTheTruePoses) {
  const fs::path dir = temp_dir();
  const fs::path ds = dir / "ring";
  const auto synth = run_cli("synth --out " + shell_quote(ds.string()) +
                             " --scans 2 --test-views 0 --color-size 32x24 --depth-size 16x12");
  ASSERT_EQ(synth.code, 0) << synth.err;
  const std::string before = read_file(ds / "true_poses.json");
  const std::string base = "bench " + shell_quote(ds.string()) +
                           " --width 32 --height 24 --frames 1 --warmup 0 --modes default --no-lod-compare --json ";
  for (const char* name : {"true_poses.json", "transforms.json"}) {
    const auto r = run_cli(base + shell_quote((ds / name).string()));
    EXPECT_EQ(r.code, 1) << name << ": " << r.err;
    EXPECT_NE(r.err.find(std::string(name) + ": --json names a file of the dataset it reads"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_EQ(read_file(ds / "true_poses.json"), before);
  // Beside them, a file of its own is fine.
  EXPECT_EQ(run_cli(base + shell_quote((ds / "bench.json").string())).code, 0);
  EXPECT_TRUE(fs::exists(ds / "bench.json"));
}
