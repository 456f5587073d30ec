// `texel view` under a virtual X server (xvfb-run -a): a scripted session whose screenshots
// differ where they should, and a hidden-UI screenshot that equals `texel render`.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <nlohmann/json.hpp>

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

// As run_view, with what it wrote to stderr.
std::pair<int, std::string> run_view_err(const std::string& args) {
  const fs::path err = temp_dir("stderr") / "view_stderr.txt";  // its own folder: temp_dir() empties one
  const int rc = run_view(args + " 2>" + shell_quote(err.string()));
  std::ifstream f(err);
  return {rc, std::string(std::istreambuf_iterator<char>(f), {})};
}

fs::path icl() { return data_dir() / "open3d-icl-livingroom-5"; }

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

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

// Sweep 16: with a script that quits, --screenshot was never written and the run exited 0; it is
// taken at the quit's frame (with or without --frames), beside a script screenshot due then.
TEST(Viewer, ScreenshotIsTakenAtTheScriptsQuit) {
  const fs::path dir = temp_dir();
  const fs::path script = dir / "quit.json";
  std::ofstream(script) << R"([{"frame": 1, "screenshot": ")" << (dir / "scripted.png").string()
                        << R"("}, {"frame": 1, "quit": true}])";
  const std::string base = shell_quote(icl().string()) + " --width 160 --height 120 --samples 1 --script " +
                           shell_quote(script.string()) + " --screenshot ";
  ASSERT_EQ(run_view(base + shell_quote((dir / "a.png").string())), 0);
  ASSERT_EQ(run_view(base + shell_quote((dir / "b.png").string()) + " --frames 5"), 0);
  for (const char* n : {"a.png", "b.png", "scripted.png"}) EXPECT_TRUE(fs::exists(dir / n)) << n;
  // Without a quit or --frames the run ends once the script has run out (at frame 3 at the
  // earliest, as without a script), and the screenshot shows its last action's effect.
  std::ofstream(script) << R"([{"frame": 4, "mode": "scan-id"}])";
  ASSERT_EQ(run_view(base + shell_quote((dir / "c.png").string()) + " --hide-ui"), 0);
  ASSERT_EQ(run_view(shell_quote(icl().string()) + " --width 160 --height 120 --samples 1 --hide-ui --mode scan-id --screenshot " +
                     shell_quote((dir / "d.png").string())),
            0);
  EXPECT_GT(psnr(load_color(dir / "c.png", true), load_color(dir / "d.png", true)), 40);
}

// Sweep 16: a script screenshot due after --frames ended the run was dropped with exit 0.
TEST(Viewer, ScreenshotsThatCannotBeTakenAreErrors) {
  const fs::path dir = temp_dir();
  const fs::path script = dir / "late.json";
  const std::string base = shell_quote(icl().string()) + " --width 160 --height 120 --samples 1 --frames 3 --script " +
                           shell_quote(script.string());
  std::ofstream(script) << R"([{"frame": 5, "screenshot": "late.png"}])";
  const auto r = run_cli("view " + base);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("late.json: action 0 (screenshot late.png) would run at frame 5 or later"), std::string::npos)
      << r.err;
  // A timed one is only known late: the run fails at its end, naming it.
  std::ofstream(script) << R"([{"time": 600, "screenshot": ")" << (dir / "late.png").string() << R"("}])";
  const auto [rc, err] = run_view_err(base);
  EXPECT_EQ(rc, 1) << err;
  EXPECT_NE(err.find("late.json: action 0 (screenshot " + (dir / "late.png").string() +
                     ", time 600 s) had not run when --frames 3 ended the run"),
            std::string::npos)
      << err;
  EXPECT_FALSE(fs::exists(dir / "late.png"));
}

// Sweep 16: "quit": false quit; and --stats' "frames" (loop passes) disagreed with its arrays'
// length (rendered frames). "frames" is the arrays' length, "passes" the loop passes.
TEST(Viewer, QuitFalseDoesNotQuitAndStatsAgree) {
  const fs::path dir = temp_dir();
  const fs::path script = dir / "s.json", stats = dir / "stats.json";
  std::ofstream(script) << R"([{"frame": 1, "quit": false}, {"frame": 3, "orbit": [0.1, 0]}, {"frame": 6, "quit": true}])";
  ASSERT_EQ(run_view(shell_quote(icl().string()) + " --width 160 --height 120 --samples 1 --script " +
                     shell_quote(script.string()) + " --stats " + shell_quote(stats.string())),
            0);
  const auto j = nlohmann::json::parse(slurp(stats));
  EXPECT_EQ(j["passes"], 7);  // 0..6: the quit's frame is drawn
  EXPECT_EQ(j["frames"], j["frame_ms"].size());
  EXPECT_EQ(j["frames"], j["interval_ms"].size());
  EXPECT_EQ(j["frames"], j["scans"].size());
  EXPECT_GE(j["frames"].get<int>(), 2);
}

// Sweep 16: once a script had run out (no quit) the viewer spun (2400 passes/s, a core busy), and
// SIGTERM took effect only at the forced exit 5 s later. Now it waits for input as without a
// script, and a signal ends it within a frame: exit 128 + 15, the usual message, no --stats file.
TEST(Viewer, IdlesAfterTheScriptAndStopsAtOnceOnSigterm) {
  const fs::path dir = temp_dir();
  const fs::path script = dir / "s.json", ready = dir / "ready.png", stats = dir / "stats.json",
                 err = dir / "err.txt", out = dir / "out.txt", sh = dir / "run.sh";
  std::ofstream(script) << R"([{"frame": 1, "screenshot": ")" << ready.string() << R"("}, {"frame": 2, "mode": "best"}])";
  // CPU time (utime + stime, all threads) over 2 s once the script has run, then the time SIGTERM takes.
  std::ofstream(sh) << TEXEL_CLI << " view " << shell_quote(icl().string()) << " --width 160 --height 120 --samples 1"
                    << " --script " << shell_quote(script.string()) << " --stats " << shell_quote(stats.string())
                    << " 2>" << shell_quote(err.string()) << " &\n"
                    << "pid=$!; i=0\n"
                    << "while [ ! -e " << shell_quote(ready.string()) << " ] && [ $i -lt 1200 ]; do sleep 0.1; i=$((i+1)); done\n"
                    << "sleep 0.5\n"
                    << "cpu() { awk '{print $14 + $15}' /proc/$pid/stat; }\n"
                    << "a=$(cpu); sleep 2; b=$(cpu)\n"
                    << "t0=$(date +%s%N); kill -TERM $pid; wait $pid; rc=$?; t1=$(date +%s%N)\n"
                    << "echo $(( (b - a) * 1000 / $(getconf CLK_TCK) )) $rc $(( (t1 - t0) / 1000000 )) > "
                    << shell_quote(out.string()) << "\n";
  const bool display = std::getenv("DISPLAY") != nullptr;
  const std::string cmd = std::string(display ? "" : "xvfb-run -a -s '-screen 0 1280x1024x24' ") + "sh " +
                          shell_quote(sh.string()) + " </dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  ASSERT_TRUE(fs::exists(ready));
  std::istringstream line(slurp(out));
  long cpu_ms = -1, rc = -1, exit_ms = -1;
  line >> cpu_ms >> rc >> exit_ms;
  const std::string msg = slurp(err);
  std::printf("idle CPU %ld ms in 2 s, SIGTERM exit %ld ms, rc %ld\n", cpu_ms, exit_ms, rc);
  EXPECT_GE(cpu_ms, 0);
  EXPECT_LT(cpu_ms, 500) << "the viewer spins after its script";
  EXPECT_EQ(rc, 128 + 15) << msg;
  EXPECT_LT(exit_ms, 2000) << msg;
  EXPECT_NE(msg.find("texel view: interrupted (SIGTERM); no output written"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("temporary outputs removed"), std::string::npos) << "the forced exit ended it: " << msg;
  EXPECT_FALSE(fs::exists(stats));
  for (const auto& e : fs::directory_iterator(dir))  // no partial screenshot or stats left behind
    EXPECT_TRUE(e.path().filename().string().find(".tmp-") == std::string::npos &&
                e.path().filename().string().find("stats") == std::string::npos)
        << e.path();
}
