// `texel view` under a virtual X server (xvfb-run -a): a scripted session whose screenshots
// differ where they should, and a hidden-UI screenshot that equals `texel render`.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "texel/core/image.h"
#include "texel/io/image_io.h"

using namespace texel;
using namespace texel::test;
namespace fs = std::filesystem;

namespace {

// Runs `texel view ARGS`, under xvfb-run when there is no display.
int run_view(const std::string& args) {
  const bool display = std::getenv("DISPLAY") != nullptr;
  const std::string cmd = std::string(display ? "" : "xvfb-run -a -s '-screen 0 1280x1024x24' ") + TEXEL_CLI + " view " +
                          args + " </dev/null";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

fs::path icl() { return data_dir() / "open3d-icl-livingroom-5"; }

// RGB over black by straight alpha, in linear light as the window composites (a window has no alpha).
ImageU8 over_black(const ImageU8& img) {
  auto to_linear = [](double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); };
  auto to_srgb = [](double c) { return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055; };
  ImageU8 out(img.w, img.h, 3);
  for (int y = 0; y < img.h; ++y)
    for (int x = 0; x < img.w; ++x) {
      const double a = img.c == 4 ? img.at(x, y, 3) / 255.0 : 1.0;
      for (int c = 0; c < 3; ++c)
        out.at(x, y, c) = static_cast<uint8_t>(std::lround(255 * to_srgb(a * to_linear(img.at(x, y, c) / 255.0))));
    }
  return out;
}

// PSNR over the RGB of a rectangle [x0, x1) x [y0, y1).
double psnr(const ImageU8& a, const ImageU8& b, int x0 = 0, int y0 = 0, int x1 = -1, int y1 = -1) {
  if (x1 < 0) x1 = a.w;
  if (y1 < 0) y1 = a.h;
  double se = 0;
  long n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x)
      for (int c = 0; c < 3; ++c) {
        const double d = double(a.at(x, y, c)) - double(b.at(x, y, c));
        se += d * d;
        ++n;
      }
  return se == 0 ? 99.0 : 10 * std::log10(255.0 * 255.0 / (se / n));
}

}  // namespace

TEST(Viewer, ScriptedSessionModesOrbitAndPanel) {
  const fs::path dir = temp_dir();
  const fs::path script = dir / "script.json";
  auto shot = [&](const char* n) { return (dir / n).string(); };
  std::ofstream(script) << R"({"actions": [
    {"frame": 1, "view": "scan:2"},
    {"frame": 2, "screenshot": ")" << shot("blend.png") << R"("},
    {"frame": 3, "mode": "default"},
    {"frame": 4, "screenshot": ")" << shot("default.png") << R"("},
    {"frame": 5, "orbit": [0.35, 0.1]},
    {"frame": 6, "screenshot": ")" << shot("orbit.png") << R"("},
    {"frame": 7, "hide_ui": true},
    {"frame": 8, "screenshot": ")" << shot("hidden.png") << R"("},
    {"frame": 9, "quit": true}]})";
  ASSERT_EQ(run_view(shell_quote(icl().string()) + " --width 640 --height 400 --script " + shell_quote(script.string())), 0);
  for (const char* n : {"blend.png", "default.png", "orbit.png", "hidden.png"}) ASSERT_TRUE(fs::exists(dir / n)) << n;
  const ImageU8 blend = load_color(dir / "blend.png", true), def = load_color(dir / "default.png", true),
                orbit = load_color(dir / "orbit.png", true), hidden = load_color(dir / "hidden.png", true);
  ASSERT_EQ(blend.w, 640);
  ASSERT_EQ(blend.h, 400);
  // Right of the panel (which covers the top-left), the image is the model's.
  const int x0 = 360;
  const double mode_db = psnr(blend, def, x0, 0), orbit_db = psnr(def, orbit, x0, 0), panel_db = psnr(orbit, hidden, 0, 0, 200, 120);
  std::printf("blend vs default %.2f dB, default vs orbit %.2f dB, panel vs hidden %.2f dB\n", mode_db, orbit_db, panel_db);
  // A mode change alters only where scans overlap: similar, not equal.
  EXPECT_LT(mode_db, 50);
  EXPECT_GT(mode_db, 20);
  // An orbit moves the whole image.
  EXPECT_LT(orbit_db, mode_db);
  EXPECT_LT(orbit_db, 20);
  // The panel is drawn until hidden (same camera, same mode: only the panel differs).
  EXPECT_LT(panel_db, 25);
  EXPECT_GT(psnr(orbit, hidden, x0, 200), 40);
}

TEST(Viewer, HiddenUiScreenshotEqualsRender) {
  const fs::path dir = temp_dir();
  const fs::path view_png = dir / "view.png", render_png = dir / "render.png";
  ASSERT_EQ(run_view(shell_quote(icl().string()) + " --hide-ui --view scan:1 --width 320 --height 240 --frames 3 --screenshot " +
                     shell_quote(view_png.string())),
            0);
  const auto r = run_cli("render " + shell_quote(icl().string()) + " --view scan:1 --width 320 --height 240 --out " +
                         shell_quote(render_png.string()));
  ASSERT_EQ(r.code, 0) << r.err;
  const ImageU8 a = over_black(load_color(view_png, true)), b = over_black(load_color(render_png, true));
  ASSERT_EQ(a.w, b.w);
  ASSERT_EQ(a.h, b.h);
  const double db = psnr(a, b);
  std::printf("view vs render at scan:1: %.2f dB\n", db);
  EXPECT_GE(db, 40);
}

TEST(Viewer, BadArgumentsGiveOneLine) {
  const auto r = run_cli("view " + shell_quote(icl().string()) + " --view scan:99 --frames 1");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("scan"), std::string::npos) << r.err;
  const auto m = run_cli("view /nonexistent/dataset --frames 1");
  EXPECT_EQ(m.code, 1) << m.err;
  EXPECT_NE(m.err.find("/nonexistent/dataset"), std::string::npos) << m.err;
  // A script's view this model lacks is blamed on the script's action, before a window opens.
  const fs::path script = temp_dir() / "views.json";
  std::ofstream(script) << R"({"actions": [{"frame": 0, "view": "scan:1"}, {"frame": 1, "view": "scan:99"}]})";
  const auto s = run_cli("view " + shell_quote(icl().string()) + " --script " + shell_quote(script.string()));
  EXPECT_EQ(s.code, 1) << s.err;
  EXPECT_NE(s.err.find("views.json: action 1: view scan:99: index out of range (0..4)"), std::string::npos) << s.err;
  EXPECT_EQ(s.err.find("--view"), std::string::npos) << s.err;
}

// Output paths are refused before a window opens, with the path named, and nothing is left behind.
TEST(Viewer, BadOutputPathsAreRefusedUpFront) {
  const fs::path dir = fs::temp_directory_path() / "texel_view_bad_outputs";
  fs::remove_all(dir);
  fs::create_directories(dir / "sub");
  const std::string ds = shell_quote(icl().string());
  struct Case {
    std::string args, named;
  };
  const std::string missing = (dir / "missing" / "shot.png").string();
  const std::string script = (dir / "script.json").string();
  {
    std::ofstream(script) << R"([{"frame": 1, "screenshot": ")" << missing << R"("}, {"frame": 2, "quit": true}])";
  }
  const Case cases[] = {
      {"--screenshot " + shell_quote((dir / "sub").string()), (dir / "sub").string()},  // a folder
      {"--screenshot " + shell_quote(missing), missing},                                 // in a missing folder
      {"--screenshot " + shell_quote((dir / "shot.gif").string()), "shot.gif"},           // no such format
      {"--frames 1 --stats " + shell_quote((dir / "sub").string()), (dir / "sub").string()},
      {"--screenshot " + shell_quote((dir / "a.png").string()) + " --stats " + shell_quote((dir / "a.png").string()),
       "same file"},
      {"--script " + shell_quote(script), missing},  // a script's screenshot into a missing folder
      {"--frames 1 --moving-scale nan", "finite"},
      {"--frames -1", ">= 0"},
  };
  for (const Case& c : cases) {
    const auto r = run_cli("view " + ds + " " + c.args);
    EXPECT_EQ(r.code, 1) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.named), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.args << "\n" << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "a.png"));
  EXPECT_FALSE(fs::exists(dir / "missing"));
  fs::remove_all(dir);
}

// A screenshot named .jpg is a JPEG (as `texel render --out x.jpg`), not PNG bytes under that name.
TEST(Viewer, ScreenshotFollowsItsExtension) {
  const fs::path out = fs::temp_directory_path() / "texel_view_shot.jpg";
  fs::remove(out);
  ASSERT_EQ(run_view(shell_quote(icl().string()) + " --view scan:1 --width 160 --height 120 --hide-ui --samples 1 "
                     "--frames 2 --screenshot " + shell_quote(out.string())),
            0);
  std::ifstream f(out, std::ios::binary);
  unsigned char magic[3] = {};
  f.read(reinterpret_cast<char*>(magic), 3);
  EXPECT_EQ(magic[0], 0xFF);
  EXPECT_EQ(magic[1], 0xD8);
  EXPECT_EQ(magic[2], 0xFF);
  fs::remove(out);
}

// --exclude-scan hides those scans from the first frame (sweep 15: it was accepted and ignored),
// and an index the model lacks is refused as render refuses it.
TEST(Viewer, ExcludedScansAreNotDrawn) {
  const fs::path dir = temp_dir();
  const std::string base = shell_quote(icl().string()) + " --view scan:1 --width 160 --height 120 --hide-ui --samples 1 --frames 2";
  ASSERT_EQ(run_view(base + " --screenshot " + shell_quote((dir / "all.png").string())), 0);
  ASSERT_EQ(run_view(base + " --exclude-scan 1 --exclude-scan 2 --exclude-scan 3 --exclude-scan 4 --screenshot " +
                     shell_quote((dir / "less.png").string())),
            0);
  const ImageU8 all = load_color(dir / "all.png", true), less = load_color(dir / "less.png", true);
  EXPECT_LT(psnr(all, less), 30) << "scan 1's own view from scan 0 alone must differ";
  const auto r = run_cli("view " + base + " --exclude-scan 9");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("--exclude-scan 9: the model has 5 scans"), std::string::npos) << r.err;
}
