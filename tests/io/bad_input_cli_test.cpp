// The command line's own bad input (robustness sweep B4, B6, B9, B10, B11): folder outputs that
// name a file, unusable grids, unbounded counts, absurd intrinsics and CLI11's parse errors, all
// refused in one line without touching anything. None of these needs a GL context: each is
// refused before any rendering.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>

#include <sys/wait.h>

#include "bad_input_fixture.h"
#include "texel/io/dataset.h"
#include "texel/io/json_write.h"

using namespace texel;
using test::BadInput;
using test::CmdResult;
using test::expect_refused;
using test::run_cli;
using test::shell_quote;
namespace fs = std::filesystem;

namespace {

std::string pfm(int w, int h, float value) {
  std::string s = "Pf\n" + std::to_string(w) + " " + std::to_string(h) + "\n-1.0\n";
  for (int i = 0; i < w * h; ++i) s.append(reinterpret_cast<const char*>(&value), sizeof value);
  return s;
}

size_t lines(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST_F(BadInput, FolderOutputsNeverReplaceAFile) {
  const fs::path notes = dir_.parent_path() / "notes.txt";
  std::ofstream(notes) << "precious\n";
  const std::string ds = shell_quote(dir_.string()), out = shell_quote(notes.string());
  for (const std::string& cmd : {"convert " + ds + " " + out, "eval " + ds + " --out " + out, "register " + ds + " --out " + out,
                                 "synth --scans 1 --out " + out, "demo --out " + out}) {
    const CmdResult r = run_cli(cmd);
    expect_refused(r, "notes.txt", {"exists and is not a folder"});
    EXPECT_EQ(lines(r.err), 1u) << cmd << ": " << r.err;
    EXPECT_EQ(read("../notes.txt"), "precious\n") << cmd;
    EXPECT_TRUE(fs::is_regular_file(notes)) << cmd;
  }
}

// Sweep 14 (A2, A3, D2): a dataset is never written over itself (it would lose the files texel
// does not write, or a source format's own), and export writes PLY only under a PLY name.
TEST_F(BadInput, OutputsNeverReplaceTheirInputNorTakeAnotherName) {
  write_text("NOTES.txt", "mine\n");
  const std::string ds = shell_quote(dir_.string()), through = shell_quote((dir_ / ".." / dir_.filename()).string());
  for (const std::string& cmd : {"convert " + ds + " " + ds, "register " + ds + " --out " + ds,
                                 "convert " + ds + " " + through}) {
    const CmdResult r = run_cli(cmd);
    expect_refused(r, dir_.filename().string(), {"is the folder of the input"});
    EXPECT_EQ(lines(r.err), 1u) << cmd << ": " << r.err;
    EXPECT_EQ(read("NOTES.txt"), "mine\n") << cmd;
  }
  const fs::path keep = dir_.parent_path() / "keep.png";
  std::ofstream(keep) << "a picture\n";
  const CmdResult e = run_cli("export " + ds + " --ply " + shell_quote(keep.string()));
  expect_refused(e, "keep.png", {"name it .ply"});
  EXPECT_EQ(read("../keep.png"), "a picture\n");
  // Nor under a bare name, nor as a file called '-' (it is not stdout here); a device, any case of
  // .ply, and --per-scan's stem are fine.
  const fs::path bare = dir_.parent_path() / "noext";
  expect_refused(run_cli("export " + ds + " --ply " + shell_quote(bare.string())), "noext", {"name it .ply"});
  EXPECT_FALSE(fs::exists(bare));
  expect_refused(run_cli("export " + ds + " --ply -"), "--ply '-'", {"not to stdout"});
  EXPECT_FALSE(fs::exists("-"));
  EXPECT_EQ(run_cli("export " + ds + " --ply /dev/null").code, 0);
  EXPECT_EQ(run_cli("export " + ds + " --ply " + shell_quote((dir_.parent_path() / "M.PLY").string())).code, 0);
  EXPECT_TRUE(fs::exists(dir_.parent_path() / "M.PLY"));
  expect_refused(run_cli("export " + ds + " --per-scan --ply ''"), "--ply", {"--ply: needs a value, got ''"});
}

// Sweep 15 (A1-A3): a file output never replaces a file the dataset is read from (a scan's image
// or depth, transforms.json, another top-level file), in any command; synth does not delete a pose
// file inside its --out; a folder whose transforms.json texel did not write is not an earlier output.
TEST_F(BadInput, FileOutputsNeverReplaceTheDatasetsFiles) {
  j_.erase("texel_version");  // as a dataset written by hand or by another tool
  write_json();
  const std::string before_json = read("transforms.json"), before_depth = read("depth/a.exr");
  const std::string ds = shell_quote(dir_.string());
  auto at = [&](const std::string& rel) { return shell_quote((dir_ / rel).string()); };
  const std::pair<std::string, std::string> cases[] = {
      {"render " + ds + " --samples 1 --out " + at("images/a.png"), "--out names a file of the dataset"},
      {"render " + ds + " --samples 1 --out " + at("x.png") + " --depth-out " + at("depth/a.exr"), "--depth-out names"},
      {"bench " + ds + " --frames 1 --warmup 0 --samples 1 --width 16 --no-lod-compare --json " + at("transforms.json"),
       "--json names a file of the dataset"},
  };
  for (const auto& [cmd, message] : cases) {
    const CmdResult r = run_cli(cmd);
    EXPECT_EQ(r.code, 1) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << cmd << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1u) << cmd << ": " << r.err;
  }
  EXPECT_EQ(read("transforms.json"), before_json);
  EXPECT_EQ(read("depth/a.exr"), before_depth);
  EXPECT_FALSE(fs::exists(dir_ / "x.png"));
  // A file inside the dataset's folder that the dataset does not read is fine, again and again
  // (review: a re-run was refused once every top-level file counted as an input).
  for (int run = 0; run < 2; ++run) {
    EXPECT_EQ(run_cli("render " + ds + " --samples 1 --out " + at("preview.png")).code, 0) << run;
    EXPECT_EQ(run_cli("export " + ds + " --ply " + at("model.ply")).code, 0) << run;
  }
  // This dataset's transforms.json was written by the test, not by texel: not an earlier output.
  const CmdResult s = run_cli("synth --scans 1 --color-size 16x12 --depth-size 8x6 --out " + ds);
  expect_refused(s, dir_.filename().string(), {"holds a transforms.json that texel did not write"});
  EXPECT_EQ(read("transforms.json"), before_json);
  // A pose file inside synth's --out would go with the folder.
  const fs::path out = dir_.parent_path() / "synth";
  ASSERT_EQ(run_cli("synth --scans 1 --color-size 16x12 --depth-size 8x6 --out " + shell_quote(out.string())).code, 0);
  std::ofstream(out / "poses.json") << R"({"frames": [{"transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,3],[0,0,0,1]]}]})";
  const CmdResult p = run_cli("synth --color-size 16x12 --depth-size 8x6 --poses " + shell_quote((out / "poses.json").string()) +
                              " --out " + shell_quote(out.string()));
  // (The earlier output's list of what it wrote, .texel-output, also names the pose file as not its own.)
  expect_refused(p, "synth", {"is the folder of the input", "holds poses.json, which the earlier output there did not write"});
  EXPECT_TRUE(fs::exists(out / "poses.json"));
}

// Sweep 14 (D1, C6): output on stdout that never arrives (a full disk) is an error, and control
// bytes from an input file are shown escaped, not sent to the terminal.
TEST_F(BadInput, StdoutFailuresAreErrorsAndControlBytesAreEscaped) {
  const fs::path err = dir_.parent_path() / "err.txt";
  const std::string cmd = std::string(TEXEL_CLI) + " info " + shell_quote(dir_.string()) + " --json >/dev/full 2>" +
                          shell_quote(err.string());
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::ifstream f(err);
  const std::string e((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(e.find("stdout: write failed"), std::string::npos) << e;
  frame(0)["file_path"] = "images/a\x1b[2J.png";
  write_json();
  const CmdResult r = info();
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("\\x1b[2J"), std::string::npos) << r.err;
  // Warnings quote file names too (session 15): a scan that loads, with a warning naming it.
  frame(0)["file_path"] = "images/a.png";
  write_text("depth/b\x1b[2J.pfm", pfm(1, 1, 2.0f));
  frame(1)["depth_file_path"] = "depth/b\x1b[2J.pfm";
  frame(1).erase("depth_intrinsics");
  write_json();
  const CmdResult w = info();
  EXPECT_EQ(w.code, 0) << w.err;
  EXPECT_EQ(w.err.find('\x1b'), std::string::npos) << w.err;
  EXPECT_NE(w.err.find("b\\x1b[2J.pfm"), std::string::npos) << w.err;
}

TEST_F(BadInput, TooSmallRangeGridContributesNothingButLoads) {
  write_text("depth/b.pfm", pfm(1, 1, 2.0f));
  frame(1)["depth_file_path"] = "depth/b.pfm";
  frame(1).erase("depth_intrinsics");
  write_json();
  const CmdResult r = info("--json");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("b.pfm: range grid 1x1 is too small to tessellate"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1u) << r.err;  // one warning
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scans"].size(), 2u);
  // export agrees: the other scan's triangles, the same warning.
  const fs::path ply = dir_.parent_path() / "m.ply";
  const CmdResult e = run_cli("export " + shell_quote(dir_.string()) + " --ply " + shell_quote(ply.string()));
  EXPECT_EQ(e.code, 0) << e.err;
  EXPECT_NE(e.err.find("b.pfm: range grid 1x1 is too small"), std::string::npos) << e.err;
  EXPECT_TRUE(fs::is_regular_file(ply));
  // Every scan unusable: a clear error.
  write_text("depth/a.pfm", pfm(5, 1, 2.0f));
  frame(0)["depth_file_path"] = "depth/a.pfm";
  frame(0).erase("depth_intrinsics");
  write_json();
  const CmdResult none = info();
  expect_refused(none, "ds", {"no scan can be tessellated"});
  EXPECT_EQ(lines(none.err), 1u) << none.err;
}

TEST_F(BadInput, CountsAndSizesAreBounded) {
  const std::string ds = shell_quote(dir_.string());
  const std::pair<std::string, const char*> cases[] = {
      {"bench " + ds + " --frames 2000000000", "--frames must be in 1..10000, got 2000000000"},
      {"bench " + ds + " --warmup 5000", "--warmup must be in 0..1000, got 5000"},
      {"synth --out " + shell_quote((dir_.parent_path() / "s").string()) + " --depth-size 1x1", "--depth-size must be between 2x2"},
      {"synth --out " + shell_quote((dir_.parent_path() / "s").string()) + " --depth-size 40x1", "--depth-size must be between 2x2"},
  };
  for (const auto& [cmd, message] : cases) {
    const CmdResult r = run_cli(cmd);
    EXPECT_EQ(r.code, 1) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << cmd << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1u) << cmd << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_.parent_path() / "s"));
}

TEST_F(BadInput, AbsurdIntrinsicsAreRefused) {
  const nlohmann::json original = j_;
  const std::pair<nlohmann::json, const char*> cases[] = {
      {{{"fl_x", 1e-300}, {"fl_y", 1e-300}}, "focal length fl_x 1e-300 is implausible"},
      {{{"fl_x", 1e300}, {"fl_y", 1e300}}, "focal length fl_x 1e+300 is implausible"},
      {{{"cx", 1e12}}, "principal point cx 1e+12 is far outside the image"},
      {{{"cy", -1e12}}, "principal point cy -1e+12 is far outside the image"},
  };
  for (const auto& [keys, message] : cases) {
    j_ = original;
    for (auto& f : j_["frames"]) f.update(keys);
    write_json();
    const CmdResult r = info();
    expect_refused(r, "transforms.json", {message});
  }
  // A focal length from an angle a hair under pi is named by the angle the file gives (sweep 29:
  // the message named fl_x, a key the file does not have).
  j_ = original;
  for (auto& f : j_["frames"]) {
    f.erase("fl_x");
    f.erase("fl_y");
    f["camera_angle_x"] = M_PI - 1e-8;
  }
  write_json();
  expect_refused(info(), "transforms.json", {"'camera_angle_x' 3.14159264 (radians): focal length fl_x"});
  // Wide and narrow lenses that exist still load: a 170-degree fisheye as pinhole, a 0.5-degree telephoto.
  for (const double f : {16 / (2 * std::tan(85 * M_PI / 180)), 16 / (2 * std::tan(0.25 * M_PI / 180))}) {
    j_ = original;
    for (auto& fr : j_["frames"]) {
      fr["fl_x"] = f;
      fr["fl_y"] = f;
    }
    write_json();
    EXPECT_EQ(info().code, 0) << f << ": " << info().err;
  }
  // A depth scale that turns every sample invalid loads, with a warning naming the file.
  j_ = original;
  frame(0)["depth_unit_scale_factor"] = 1e300;
  write_json();
  const CmdResult r = info();
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("a.exr: the depth scale 1e+300 m per unit turns 192 of its 192 depth values into invalid ones"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("depth_unit_scale_factor: the scan contributes nothing"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  // The same scale on every scan: one error line naming a file and the scale, not a warning per scan.
  for (auto& fr : j_["frames"]) fr["depth_unit_scale_factor"] = 1e308;
  write_json();
  const CmdResult all = info();
  expect_refused(all, "no scan has a valid depth sample", {"a.exr: the depth scale 1e+308 m per unit", "depth_unit_scale_factor"});
  EXPECT_EQ(lines(all.err), 1u) << all.err;
}

TEST_F(BadInput, AbsurdDistortionIsRefused) {
  const nlohmann::json original = j_;
  for (const char* key : {"k1", "k4", "p2"}) {
    SCOPED_TRACE(key);
    j_ = original;
    frame(1)["camera_model"] = "OPENCV";
    frame(1)[key] = -1e6;
    write_json();
    expect_refused(info(), "transforms.json", {"frame 1 (images/b.png): '"});
    EXPECT_NE(info().err.find(std::string("'") + key + "' -1"), std::string::npos) << info().err;
    EXPECT_NE(info().err.find("is implausible for a lens distortion coefficient"),
              std::string::npos)
        << info().err;
  }
  j_ = original;
  j_["k2"] = 5e3;  // at the top level, even where no frame uses it
  write_json();
  expect_refused(info(), "transforms.json", {"top level: 'k2' 5"});
  // A strong but real fisheye-like distortion still loads.
  j_ = original;
  frame(1)["camera_model"] = "OPENCV";
  frame(1)["k1"] = -0.9;
  frame(1)["k2"] = 12.0;
  write_json();
  EXPECT_EQ(info().code, 0) << info().err;
  // And a --camera frame refuses it the same way.
  write_text("cam.json", R"({"transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "fl_x": 20,
                             "w": 16, "h": 12, "camera_model": "OPENCV", "k1": 1e6})");
  const std::string e = test::error_of([&] { load_camera_json(dir_ / "cam.json"); });
  EXPECT_NE(e.find("cam.json: 'k1' 1"), std::string::npos) << e;
  EXPECT_NE(e.find("is implausible"), std::string::npos) << e;
}

// Coefficients without camera_model OPENCV are ignored (nerfstudio's rule), with one warning per
// file rather than a silent pinhole.
TEST_F(BadInput, DistortionWithoutItsCameraModelIsWarnedAbout) {
  j_["k1"] = 0.1;
  write_json();
  const auto r = info();
  EXPECT_EQ(r.code, 0) << r.err;
  const std::string w = "'k1' is given but camera_model is not OPENCV";
  const size_t at = r.err.find(w);
  EXPECT_NE(at, std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(w, at + 1), std::string::npos) << "warned more than once: " << r.err;
}

// A barrel lens that folds inside its image leaves the points beyond the fold without a colour:
// they are not drawn (eval's coverage fell from 0.99 to 0.26 without a word). Said once.
TEST_F(BadInput, ColourLensFoldingInsideItsImageIsWarnedAbout) {
  for (int k : {0, 1}) {
    frame(k)["camera_model"] = "OPENCV";
    frame(k)["k1"] = -5.0;
  }
  write_json();
  const auto r = info();
  EXPECT_EQ(r.code, 0) << r.err;
  const std::string w = "folds inside its 16x12 image (and 1 more scans)";
  EXPECT_NE(r.err.find(w), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("images/a.png: its colour lens (k1 -5"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  // A mild lens says nothing.
  SetUp();
  frame(1)["camera_model"] = "OPENCV";
  frame(1)["k1"] = -0.05;
  write_json();
  EXPECT_EQ(info().err.find("folds"), std::string::npos) << info().err;
}

TEST_F(BadInput, NulCharacterInAPathIsRefused) {
  frame(0)["file_path"] = std::string("images/a.png\0x", 14);
  write_json();
  EXPECT_NE(read("transforms.json").find("\\u0000"), std::string::npos);
  expect_refused(info(), "transforms.json", {"'file_path' holds a NUL character"});
  SetUp();
  frame(1)["depth_file_path"] = std::string("depth/b.exr\0", 12);
  write_json();
  expect_refused(info(), "transforms.json", {"'depth_file_path' holds a NUL character"});
}

TEST_F(BadInput, SphericalGridWiderThanATurnIsRefused) {
  frame(0)["depth_model"] = "spherical";
  frame(0)["depth_intrinsics"] = {{"az_min", -100.0}, {"az_max", 100.0}, {"el_min", -0.3}, {"el_max", 0.3}};
  write_json();
  expect_refused(info(), "transforms.json", {"at most 2 pi"});
  frame(0)["depth_intrinsics"] = {{"az_min", -M_PI}, {"az_max", M_PI}, {"el_min", -0.3}, {"el_max", 0.3}};
  write_json();
  EXPECT_EQ(info().code, 0) << info().err;  // a full turn is fine
}

TEST_F(BadInput, CommandLineErrorsAreOneLineWithTheCommand) {
  const std::string ds = shell_quote(dir_.string()), out = shell_quote((dir_.parent_path() / "o").string());
  const std::pair<std::string, const char*> cases[] = {
      {"frob", "texel: error: unknown command 'frob'"},
      {"-v frob " + ds, "texel: error: unknown command 'frob'"},
      {"", "texel: error: a command is required: one of info, convert"},
      // An unknown option before the command is named, not taken for a missing command or blamed on the command.
      {"--bogus", "texel: error: unknown option '--bogus' (texel --help lists texel's own options"},
      {"-x info " + ds, "texel: error: unknown option '-x' (texel --help"},
      {"-v --bogus=1 info " + ds, "texel: error: unknown option '--bogus=1' (texel --help"},
      {"register " + ds + " --out " + out + " --fix-scan -1", "texel register: error: --fix-scan: must be >= 0, got -1"},
      {"synth --out " + out + " --seed -1", "texel synth: error: --seed: must be >= 0, got -1"},
      {"synth --out " + out + " --seed 99999999999999999999", "texel synth: error: --seed: 99999999999999999999 is beyond the largest"},
      {"render " + ds + " --out x.png --exclude-scan -2", "texel render: error: --exclude-scan: must be >= 0, got -2"},
      {"render " + ds + " --out x.png --width abc", "texel render: error: --width: expected a whole number, got 'abc'"},
      {"render " + ds + " --out x.png --width 1e3", "texel render: error: --width: expected a whole number written as digits, got '1e3'"},
      {"render " + ds + " --out x.png --width 99999999999", "texel render: error: --width: 99999999999 is out of range"},
      {"render " + ds + " --out x.png --alpha one", "texel render: error: --alpha: expected a number, got 'one'"},
      {"render " + ds + " --out x.png --samples 1 --samples 4", "texel render: error: --samples is given 2 times: give it once"},
      {"render " + ds + " --out x.png --exclude-scan", "texel render: error: --exclude-scan needs a whole number after it"},
      {"render " + ds, "texel render: error: --out is required"},
      {"info " + ds + " --no-such-flag", "texel info: error: unknown option or misplaced value: --no-such-flag"},
      {"info " + ds + " extra", "texel info: error: unexpected argument: extra"},
      {"render " + ds + " --out x.png --exclude-scan ''", "texel render: error: --exclude-scan: needs a whole number, got ''"},
      {"render " + ds + " --out x.png --alpha ''", "texel render: error: --alpha: needs a number, got ''"},
      // CLI11 would read these as octal 8 and hex 16 (--view scan:010 is decimal 10).
      {"render " + ds + " --out x.png --width 010", "texel render: error: --width: expected a whole number in decimal digits without a leading 0, got '010'"},
      {"render " + ds + " --out x.png --width 08", "texel render: error: --width: expected a whole number in decimal digits without a leading 0, got '08'"},
      {"render " + ds + " --out x.png --width ' 010'", "texel render: error: --width: expected a whole number in decimal digits without a leading 0, got ' 010'"},
      {"render " + ds + " --out x.png --exclude-scan 0x1", "texel render: error: --exclude-scan: expected a whole number in decimal digits without a leading 0, got '0x1'"},
      {"synth --out " + out + " --seed 010", "texel synth: error: --seed: expected a whole number >= 0 in decimal digits without a leading 0, got '010'"},
      {"synth --out " + out + " --color-size ''", "texel synth: error: --color-size: needs a value, got ''"},
      {"render " + ds + " --out x.png --depth-out ''", "texel render: error: --depth-out: needs a name, got ''"},
      {"bench " + ds + " --json ''", "texel bench: error: --json: needs a name, got ''"},
      // One wording for a size, whichever command takes it.
      {"render " + ds + " --out x.png --width -5", "texel render: error: --width must be in 1..16384 (0: the view's), got -5"},
      {"bench " + ds + " --height 20000", "texel bench: error: --height must be in 1..16384 (0: the view's), got 20000"},
      {"view " + ds + " --width -5", "texel view: error: --width must be in 64..16384, got -5"},
      // Options the chosen pose generator or depth format would ignore.
      {"synth --out " + out + " --poses p.json --scans 3 --look-at 0,0,0",
       "texel synth: error: --scans, --look-at cannot be combined with the pose file 'p.json'"},
      {"synth --out " + out + " --poses cap --height 2", "texel synth: error: --height applies to --poses ring only"},
      {"synth --out " + out + " --depth-unit 0.001", "texel synth: error: --depth-unit applies to --depth-format png16 only"},
  };
  for (const auto& [cmd, message] : cases) {
    const CmdResult r = run_cli(cmd);
    EXPECT_EQ(r.code, 1) << cmd << ": " << r.err;
    EXPECT_EQ(r.err.rfind(message, 0), 0u) << cmd << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1u) << cmd << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_.parent_path() / "o"));
  const CmdResult help = run_cli("render --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("JSON file holding one frame object"), std::string::npos) << help.out;
  EXPECT_EQ(run_cli("--version").code, 0);
  // The top level's own options before the command still work.
  EXPECT_EQ(run_cli("-vv info " + ds).code, 0);
  EXPECT_EQ(run_cli("--verbose info " + ds).code, 0);
  EXPECT_EQ(run_cli("--help").code, 0);
}

// Sweep 29: a Linux path may hold bytes that are not UTF-8, which JSON cannot. A report that
// names such a folder writes U+FFFD for them (info --json and eval failed with nlohmann's "invalid
// UTF-8 byte", as an internal error); a dataset file that would have to store such a name as a
// path is refused in one line naming the file.
TEST_F(BadInput, PathsThatAreNotUtf8) {
  const fs::path odd = dir_.parent_path() / "odd\xff" "data";
  fs::copy(dir_, odd, fs::copy_options::recursive);
  const CmdResult r = run_cli("info " + shell_quote(odd.string()) + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);  // throws on text that is not JSON
  EXPECT_NE(j.dump().find("odd\xef\xbf\xbd" "data"), std::string::npos) << j.dump().substr(0, 200);
  const fs::path report = dir_.parent_path() / "report";
  const CmdResult e = run_cli("eval " + shell_quote(odd.string()) + " --protocol leave-one-out --no-images --out " +
                              shell_quote(report.string()));
  EXPECT_EQ(e.code, 0) << e.err;
  EXPECT_TRUE(nlohmann::json::parse(std::ifstream(report / "report.json")).is_object());

  nlohmann::json ds = {{"frames", {{{"file_path", "images/a\xff.png"}}}}};
  try {
    (void)dataset_json_text(ds, "out/transforms.json");
    ADD_FAILURE() << "not refused";
  } catch (const Error& err) {
    const std::string what = err.what();
    EXPECT_NE(what.find("out/transforms.json"), std::string::npos) << what;
    EXPECT_NE(what.find("not UTF-8"), std::string::npos) << what;
  }
  ds["frames"][0]["file_path"] = "images/a.png";
  EXPECT_EQ(dataset_json_text(ds, "out/transforms.json"), ds.dump(2));
}
