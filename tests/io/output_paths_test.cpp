// What an output path may name (atomic_file.h): regular files are replaced atomically, devices
// and FIFOs written in place and never replaced, symbolic links followed, a folder where a file
// is expected (and the other way round) refused with the target left alone.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <optional>
#include <thread>

#include "support/test_support.h"
#include "texel/core/error.h"
#include "texel/io/atomic_file.h"

using namespace texel;
using test::error_of;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

// Names in `dir` other than `keep` (left-over temporaries).
std::vector<std::string> others(const fs::path& dir, std::initializer_list<const char*> keep) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (std::find(keep.begin(), keep.end(), n) == keep.end()) out.push_back(n);
  }
  return out;
}

}  // namespace

TEST(OutputPaths, RegularFileReplacedKeepingItsMode) {
  const fs::path dir = test::temp_dir();
  write_text(dir / "o.txt", "old");
  ASSERT_EQ(::chmod((dir / "o.txt").c_str(), 0640), 0);
  write_file_atomic(dir / "o.txt", "new");
  EXPECT_EQ(slurp(dir / "o.txt"), "new");
  struct stat st {};
  ASSERT_EQ(::stat((dir / "o.txt").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  EXPECT_TRUE(others(dir, {"o.txt"}).empty());
}

// Sweep 26: names of 244-255 bytes, valid, were refused as "File name too long": the temporary
// ".NAME.tmp-PID-N.ext" went over the limit. Its NAME part is now cut to fit.
TEST(OutputPaths, NamesUpToTheLimitGetATemporary) {
  const fs::path dir = test::temp_dir();
  const std::string file = std::string(251, 'a') + ".png", folder(255, 'b');
  write_file_atomic(dir / file, "new");
  EXPECT_EQ(slurp(dir / file), "new");
  write_file_atomic(dir / file, "newer");  // replacing it too
  EXPECT_EQ(slurp(dir / file), "newer");
  const std::string long_ext = "x." + std::string(250, 'e');  // the extension alone near the limit
  write_file_atomic(dir / long_ext, "ext");
  EXPECT_EQ(slurp(dir / long_ext), "ext");
  for (int pass = 0; pass < 2; ++pass) {  // creating, then replacing (the old one is moved aside)
    AtomicDir d(dir / folder);
    write_text(d.path() / "x", "x");
    d.commit();
  }
  EXPECT_EQ(slurp(dir / folder / "x"), "x");
  EXPECT_EQ(others(dir, {file.c_str(), folder.c_str(), long_ext.c_str()}), std::vector<std::string>{});
}

TEST(OutputPaths, CharacterDeviceIsWrittenInPlaceNotReplaced) {
  const fs::path dir = test::temp_dir();
  const fs::path node = dir / "null";
  if (::mknod(node.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) GTEST_SKIP() << "mknod needs root";
  write_file_atomic(node, std::string(40000, 'x'));
  EXPECT_TRUE(fs::is_character_file(fs::symlink_status(node))) << "the device node was replaced";
  EXPECT_TRUE(others(dir, {"null"}).empty());
  // /dev/full's twin: the write fails with a clear message, the node stays.
  const fs::path full = dir / "full";
  ASSERT_EQ(::mknod(full.c_str(), S_IFCHR | 0666, makedev(1, 7)), 0);
  const std::string e = error_of([&] { write_file_atomic(full, "x"); });
  EXPECT_NE(e.find("full: write failed: No space left on device"), std::string::npos) << e;
  EXPECT_TRUE(fs::is_character_file(fs::symlink_status(full)));
}

TEST(OutputPaths, FifoIsWrittenInPlace) {
  const fs::path dir = test::temp_dir();
  const fs::path fifo = dir / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] { got = slurp(fifo); });
  write_file_atomic(fifo, "through the pipe");
  reader.join();
  EXPECT_EQ(got, "through the pipe");
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
  EXPECT_TRUE(others(dir, {"pipe"}).empty());
}

TEST(OutputPaths, SymlinkIsFollowed) {
  const fs::path dir = test::temp_dir();
  fs::create_directories(dir / "real");
  write_text(dir / "real" / "target.png", "old");
  fs::create_symlink("real/target.png", dir / "link.png");
  write_file_atomic(dir / "link.png", "new");
  EXPECT_TRUE(fs::is_symlink(dir / "link.png")) << "the link was replaced";
  EXPECT_EQ(slurp(dir / "real" / "target.png"), "new");
  EXPECT_TRUE(others(dir / "real", {"target.png"}).empty()) << "the temporary belongs beside the target";
  // A chain of links, and a dangling one (it names the file to create).
  fs::create_symlink("link.png", dir / "link2.png");
  write_file_atomic(dir / "link2.png", "newer");
  EXPECT_EQ(slurp(dir / "real" / "target.png"), "newer");
  fs::create_symlink("real/fresh.png", dir / "dangling.png");
  write_file_atomic(dir / "dangling.png", "fresh");
  EXPECT_TRUE(fs::is_symlink(dir / "dangling.png"));
  EXPECT_EQ(slurp(dir / "real" / "fresh.png"), "fresh");
  // A loop is an error, not a hang.
  fs::create_symlink("loop_b", dir / "loop_a");
  fs::create_symlink("loop_a", dir / "loop_b");
  EXPECT_NE(error_of([&] { write_file_atomic(dir / "loop_a", "x"); }).find("symbolic links"), std::string::npos);
}

TEST(OutputPaths, FolderAtAFileOutputIsAClearError) {
  const fs::path dir = test::temp_dir();
  fs::create_directories(dir / "target");
  write_text(dir / "target" / "keep", "kept");
  const std::string e = error_of([&] { write_file_atomic(dir / "target", "x"); });
  EXPECT_NE(e.find("target: is a folder, expected a file"), std::string::npos) << e;
  EXPECT_EQ(e.find("Success"), std::string::npos) << e;
  EXPECT_EQ(slurp(dir / "target" / "keep"), "kept");
  EXPECT_TRUE(others(dir, {"target"}).empty());
  EXPECT_NE(error_of([&] { check_output_file(dir / "target"); }).find("is a folder"), std::string::npos);
  // A missing folder to write into is named up front.
  const std::string m = error_of([&] { check_output_file(dir / "nodir" / "d.exr"); });
  EXPECT_NE(m.find("nodir is not an existing folder"), std::string::npos) << m;
  EXPECT_NE(error_of([&] { write_file_atomic(dir / "nodir" / "d.exr", "x"); }).find("cannot open for writing"),
            std::string::npos);
}

TEST(OutputPaths, StagedFilesCommitTogetherOrNotAtAll) {
  const fs::path dir = test::temp_dir();
  write_text(dir / "o.png", "old png");
  {
    // The second output cannot be written: the first must not be replaced.
    std::optional<StagedFile> png;
    const std::string e = error_of([&] {
      png.emplace(dir / "o.png", "new png");
      StagedFile exr(dir / "nodir" / "d.exr", "exr");
      commit_together({&*png, &exr});
    });
    EXPECT_NE(e.find("d.exr: cannot open for writing"), std::string::npos) << e;
  }
  EXPECT_EQ(slurp(dir / "o.png"), "old png");
  EXPECT_TRUE(others(dir, {"o.png"}).empty()) << "a temporary was left";
  {
    StagedFile png(dir / "o.png", "new png");
    StagedFile exr(dir / "d.exr", "exr");
    EXPECT_EQ(slurp(dir / "o.png"), "old png");  // nothing in place before the commit
    commit_together({&png, &exr, nullptr});
  }
  EXPECT_EQ(slurp(dir / "o.png"), "new png");
  EXPECT_EQ(slurp(dir / "d.exr"), "exr");
  EXPECT_TRUE(others(dir, {"o.png", "d.exr"}).empty());
  // A rename that fails at the commit (sweep 29: an immutable d.exr; here a folder that appeared
  // there after the staging): the renames before it are undone, the old o.png put back and a
  // new p.png removed (render wrote the PNG and then failed on the EXR, keeping the new one).
  {
    StagedFile png(dir / "o.png", "newer png");
    StagedFile fresh(dir / "p.png", "fresh");
    StagedFile exr(dir / "d.exr", "newer exr");
    fs::remove(dir / "d.exr");
    fs::create_directories(dir / "d.exr" / "inside");
    const std::string e = error_of([&] { commit_together({&png, &fresh, &exr}); });
    EXPECT_NE(e.find("d.exr: cannot rename into place"), std::string::npos) << e;
  }
  EXPECT_EQ(slurp(dir / "o.png"), "new png");
  EXPECT_FALSE(fs::exists(dir / "p.png"));
  EXPECT_TRUE(others(dir, {"o.png", "d.exr"}).empty()) << "a temporary or a backup was left";
}

TEST(OutputPaths, FolderOutputNeverReplacesAFile) {
  const fs::path dir = test::temp_dir();
  write_text(dir / "notes.txt", "precious");
  const std::string e = error_of([&] { AtomicDir d(dir / "notes.txt"); d.commit(); });
  EXPECT_NE(e.find("notes.txt: exists and is not a folder"), std::string::npos) << e;
  EXPECT_EQ(slurp(dir / "notes.txt"), "precious");
  EXPECT_TRUE(others(dir, {"notes.txt"}).empty());
  EXPECT_NE(error_of([&] { check_output_folder(dir / "notes.txt"); }).find("exists and is not a folder"), std::string::npos);
  // A folder is replaced; a trailing separator names the same folder; a link to a folder is followed.
  fs::create_directories(dir / "out");
  write_text(dir / "out" / "old", "old");
  {
    AtomicDir d(dir / "out/");
    write_text(d.path() / "new", "new");
    d.commit();
  }
  EXPECT_FALSE(fs::exists(dir / "out" / "old"));
  EXPECT_EQ(slurp(dir / "out" / "new"), "new");
  fs::create_directory_symlink("out", dir / "out_link");
  {
    AtomicDir d(dir / "out_link");
    write_text(d.path() / "newer", "newer");
    d.commit();
  }
  EXPECT_TRUE(fs::is_symlink(dir / "out_link"));
  EXPECT_EQ(slurp(dir / "out" / "newer"), "newer");
  EXPECT_TRUE(others(dir, {"notes.txt", "out", "out_link"}).empty());
  // A path through the folder itself ("out/../out", sweep 14 A1) once lost it: the old folder was
  // moved away, then the path no longer resolved.
  {
    AtomicDir d(dir / "out" / ".." / "out");
    write_text(d.path() / "newest", "newest");
    d.commit();
  }
  EXPECT_EQ(slurp(dir / "out" / "newest"), "newest");
  EXPECT_FALSE(fs::exists(dir / "out" / "newer"));
  EXPECT_TRUE(others(dir, {"notes.txt", "out", "out_link"}).empty());
  // Never the folder the command runs in, nor one above it ("." once replaced it).
  const fs::path was = fs::current_path();
  fs::current_path(dir / "out");
  for (const char* here : {".", "..", "./"}) {
    const std::string why = error_of([&] { AtomicDir d(here); d.commit(); });
    EXPECT_NE(why.find("is the current folder or holds it"), std::string::npos) << here << ": " << why;
  }
  const std::string abs = error_of([&] { AtomicDir d(dir / "out"); d.commit(); });
  fs::current_path(was);
  EXPECT_NE(abs.find("is the current folder or holds it"), std::string::npos) << abs;
  EXPECT_EQ(slurp(dir / "out" / "newest"), "newest");
}

// A folder output replaces the whole folder, so a command never takes with it the dataset it reads,
// a folder above it, or a folder of the user's that is not an earlier output of the same kind.
TEST(OutputPaths, FolderOutputNeverReplacesItsInputOrAForeignFolder) {
  const fs::path dir = test::temp_dir();
  fs::create_directories(dir / "data" / "scans");
  write_text(dir / "data" / "scans" / "transforms.json", "{}");
  const OutputFolderGuard eval{.marker = "report.json", .input = dir / "data" / "scans"};
  const OutputFolderGuard convert{.marker = "transforms.json", .input = dir / "data" / "scans"};
  auto refused = [](const fs::path& out, const OutputFolderGuard& g) {
    return error_of([&] { check_output_folder(out, g); });
  };
  EXPECT_NE(refused(dir / "data" / "scans", eval).find("is the folder of the input"), std::string::npos);
  EXPECT_NE(refused(dir / "data" / "scans" / ".", eval).find("is the folder of the input"), std::string::npos);
  EXPECT_NE(refused(dir / "data", eval).find("holds the input"), std::string::npos);
  EXPECT_NE(refused(dir / "data", convert).find("holds the input"), std::string::npos);
  EXPECT_NE(refused(dir, convert).find("holds the input"), std::string::npos);
  // A transforms.json names its folder.
  const OutputFolderGuard by_file{.marker = "report.json", .input = dir / "data" / "scans" / "transforms.json"};
  EXPECT_NE(refused(dir / "data" / "scans", by_file).find("is the folder of the input"), std::string::npos);
  // Nor over itself (it would lose the files texel does not write: notes, a source format's own);
  // a sibling whose name starts the same is not inside.
  EXPECT_NE(refused(dir / "data" / "scans", convert).find("is the folder of the input"), std::string::npos);
  EXPECT_NE(refused(dir / "data" / "scans" / ".." / "scans", convert).find("is the folder of the input"), std::string::npos);
  EXPECT_EQ(refused(dir / "data" / "scans2", eval), "");
  EXPECT_EQ(refused(dir / "data" / "scans" / "eval", eval), "");  // a new folder inside the input
  // An existing folder: empty, or an earlier output (its marker), is replaced; anything else is not.
  fs::create_directories(dir / "empty");
  EXPECT_EQ(refused(dir / "empty", eval), "");
  fs::create_directories(dir / "mine");
  write_text(dir / "mine" / "thesis.tex", "precious");
  EXPECT_NE(refused(dir / "mine", eval).find("holds no report.json"), std::string::npos);
  // A JSON marker must be texel's own (its texel_version key): one written by hand is not.
  write_text(dir / "mine" / "report.json", "{}");
  EXPECT_NE(refused(dir / "mine", eval).find("holds a report.json that texel did not write"), std::string::npos);
  write_text(dir / "mine" / "report.json", "{\"texel_version\": \"0.1.0\"}");
  EXPECT_EQ(refused(dir / "mine", eval), "");
  EXPECT_NE(refused(dir / "mine", convert).find("holds no transforms.json"), std::string::npos);
}

// Sweep 29: a folder output replaces the whole folder, and what someone added to an earlier output
// (notes, a copied dataset) went with it. Every folder output now lists what it holds
// (.texel-output), and an earlier output that holds anything else is not replaced.
TEST(OutputPaths, AnEarlierOutputWithAddedFilesIsNotReplaced) {
  const fs::path dir = test::temp_dir(), target = dir / "rep";
  const OutputFolderGuard guard{"report.json", {}};
  auto write_output = [&] {
    check_output_folder(target, guard);
    AtomicDir d(target);
    write_text(d.path() / "report.json", R"({"texel_version": "test"})");
    fs::create_directories(d.path() / "images");
    d.commit();
  };
  write_output();
  EXPECT_TRUE(fs::is_regular_file(target / kOutputList));
  EXPECT_EQ(slurp(target / kOutputList).find("notes.txt"), std::string::npos);
  write_output();  // its own earlier output: replaced
  write_text(target / "notes.txt", "mine");
  const std::string e = error_of(write_output);
  EXPECT_NE(e.find("rep: holds notes.txt, which the earlier output there did not write"), std::string::npos) << e;
  EXPECT_EQ(slurp(target / "notes.txt"), "mine");
  fs::remove(target / "notes.txt");
  write_output();
  EXPECT_TRUE(others(target, {"report.json", "images", kOutputList}).empty());
}
