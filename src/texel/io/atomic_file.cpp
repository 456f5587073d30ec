#include "texel/io/atomic_file.h"

#include "texel/core/log.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "texel/core/error.h"

namespace fs = std::filesystem;

namespace texel {

namespace {

std::string unique_tag() {
  static std::atomic<unsigned> counter{0};
  return fmt::format("{}-{}", static_cast<long>(getpid()), counter++);
}

std::string errno_text(int e) { return std::strerror(e); }

// ".NAME" + suffix (".tmp-PID-N.png"), NAME cut so that the whole stays within the 255 bytes a
// file name may have: an output whose own name is near that limit must still get a temporary.
std::string hidden_name(std::string name, const std::string& suffix) {
  constexpr size_t kNameMax = 255;
  const size_t room = kNameMax - 1 - std::min(suffix.size(), kNameMax - 2);
  if (name.size() > room) name.resize(room);
  std::string out = "." + name + suffix;
  if (out.size() > kNameMax) out.resize(kNameMax);  // an extension of 250 bytes: the tag still unique
  return out;
}

// "out/" -> "out" (a folder named with its separator); "/" and "" stay.
fs::path without_trailing_separator(const fs::path& p) {
  if (p.has_filename() || !p.has_parent_path() || p == p.root_path()) return p;
  return p.parent_path();
}

// Writes all of `bytes` to fd; returns 0 or the errno of the failure.
int write_all(int fd, std::string_view bytes) {
  const char* data = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;
    data += n;
    left -= static_cast<size_t>(n);
  }
  return 0;
}

// A file output's name must end in a file name ("x.png/" is a folder's).
void check_file_name(const fs::path& target) {
  if (target.empty()) fail(target, "empty output file name");
  if (!target.has_filename()) fail(target, "names a folder (it ends with a separator), expected a file");
}

}  // namespace

fs::path temp_sibling(const fs::path& target) {
  fs::path dir = target.parent_path();
  const std::string name = hidden_name(target.stem().string(), ".tmp-" + unique_tag() + target.extension().string());
  return dir.empty() ? fs::path(name) : dir / name;
}

fs::path resolve_output_path(const fs::path& target) {
  fs::path p = without_trailing_separator(target);
  for (int hops = 0; hops < 40; ++hops) {
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (ec || st.type() != fs::file_type::symlink) return p;
    const fs::path link = fs::read_symlink(p, ec);
    if (ec) fail(target, "cannot read the symbolic link: " + ec.message());
    p = link.is_absolute() ? link : p.parent_path() / link;
  }
  fail(target, "too many levels of symbolic links");
}

// An output's absolute, normalised path (links followed, "x/../x" and "." resolved); empty when
// the file system cannot say.
fs::path canonical_output(const fs::path& target) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(resolve_output_path(target)), ec);
  return ec ? fs::path() : p;
}

bool same_output(const std::filesystem::path& a, const std::filesystem::path& b) {
  namespace fs = std::filesystem;
  std::error_code ec1, ec2;
  const fs::file_status st = fs::status(a, ec1);
  if (fs::exists(st) && !fs::is_regular_file(st) && !fs::is_directory(st)) return false;
  const fs::path ra = canonical_output(a), rb = canonical_output(b);
  if (!ra.empty() && ra == rb) return true;
  std::error_code ec;
  return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec);
}

void check_output_file(const fs::path& target) {
  check_file_name(target);
  const fs::path r = resolve_output_path(target);
  std::error_code ec;
  const fs::file_status st = fs::status(r, ec);
  if (fs::is_directory(st)) fail(target, "is a folder, expected a file");
  fs::path parent = r.parent_path();
  if (parent.empty()) parent = ".";
  if (!fs::is_directory(parent, ec)) failf(target, "cannot write there: {} is not an existing folder", parent.string());
}

void check_output_folder(const fs::path& target) {
  if (target.empty()) fail(target, "empty output folder name");
  const fs::path r = resolve_output_path(target);
  std::error_code ec;
  const fs::file_status st = fs::status(r, ec);
  if (fs::exists(st) && !fs::is_directory(st)) fail(target, "exists and is not a folder");
  // Replacing the folder the command runs in (".", "..", its own absolute path) would pull the
  // ground from under the shell that started it.
  const fs::path out = canonical_output(target), here = fs::weakly_canonical(fs::current_path(ec), ec);
  if (!out.empty() && !here.empty() && is_within(here, out))
    fail(target, "is the current folder or holds it; it would be replaced: choose another folder");
}

namespace {

// The folder a dataset argument names: itself, or the folder holding a transforms.json given as a file.
fs::path input_folder(const fs::path& input) {
  std::error_code ec;
  fs::path f = fs::is_directory(input, ec) ? input : input.parent_path();
  if (f.empty()) f = ".";
  return fs::weakly_canonical(f, ec);
}

}  // namespace

bool is_within(const fs::path& p, const fs::path& ancestor) {
  auto a = ancestor.begin(), b = p.begin();
  for (; a != ancestor.end(); ++a, ++b) {
    if (a->empty() && std::next(a) == ancestor.end()) break;  // a trailing separator
    if (b == p.end() || *a != *b) return false;
  }
  return true;
}

namespace {
// Refuses (naming `target`) an earlier output folder that lists what it wrote and also holds
// something else, which replacing the folder would delete.
void check_only_texel_wrote(const fs::path& target, const fs::path& folder) {
  // An earlier output lists what it wrote (AtomicDir::commit); anything else in it (notes, a
  // copied dataset) would go with the folder. Outputs of texel before session 29 have no list.
  std::error_code ec;
  const fs::path list = folder / kOutputList;
  if (!fs::is_regular_file(list, ec)) return;
  std::set<std::string> wrote;
  {
    std::istringstream in(read_file(list, size_t(1) << 24));
    for (std::string line; std::getline(in, line);)
      if (!line.empty()) wrote.insert(line);
  }
  std::vector<std::string> other;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    const std::string name = e.path().filename().string();
    if (name != kOutputList && !wrote.count(name)) other.push_back(name);
  }
  std::sort(other.begin(), other.end());
  if (!other.empty())
    failf(target, "holds {}{}, which the earlier output there did not write; the folder is replaced whole: move {} "
          "away or choose another folder", other.front(), other.size() > 1 ? fmt::format(" and {} more", other.size() - 1) : "",
          other.size() > 1 ? "them" : "it");
}
}  // namespace

void check_output_folder(const fs::path& target, const OutputFolderGuard& guard) {
  check_output_folder(target);
  std::error_code ec;
  const fs::path out = canonical_output(target);
  if (!guard.input.empty() && !out.empty()) {
    const fs::path in = input_folder(guard.input);
    if (out == in)
      failf(target, "is the folder of the input {}; it would be replaced: choose another folder", guard.input.string());
    if (is_within(in, out))
      failf(target, "holds the input {}; it would be replaced: choose another folder", guard.input.string());
  }
  if (guard.marker.empty() || !fs::is_directory(out, ec)) return;
  if (fs::is_empty(out, ec)) return;
  if (!fs::exists(out / guard.marker, ec))
    failf(target, "is a folder that holds no {}, so not an earlier output of this command; it is not replaced: "
          "remove it or choose another folder", guard.marker);
  // A JSON marker must be texel's own: a dataset the user wrote by hand (or another tool did)
  // holds a transforms.json too, and replacing the folder would delete it.
  if (fs::path(guard.marker).extension() != ".json") return;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(out / guard.marker, size_t(1) << 30));
  } catch (const Error& e) {
    failf(target, "cannot tell whether it is an earlier output of this command: {}", e.what());
  } catch (const std::exception&) {
    j = nullptr;  // not JSON: not texel's
  }
  if (!(j.is_object() && (j.contains("texel_version") || j.contains("texel_synth"))))
    failf(target, "holds a {} that texel did not write (no 'texel_version' key), so not an earlier output of this "
          "command; it is not replaced: remove it or choose another folder", guard.marker);
  check_only_texel_wrote(target, out);
}


StagedFile::StagedFile(fs::path target, std::string_view bytes) : target_(std::move(target)) {
  check_file_name(target_);
  resolved_ = resolve_output_path(target_);
  struct stat st {};
  const bool exists = ::stat(resolved_.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode)) fail(target_, "is a folder, expected a file");
  if (exists && !S_ISREG(st.st_mode)) {
    // A device, FIFO or socket: written in place at commit(), never replaced.
    in_place_bytes_.assign(bytes);
    return;
  }
  tmp_ = temp_sibling(resolved_);
  registration_ = std::make_unique<TempRegistration>(tmp_);
  const int fd = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    const int e = errno;
    fail(target_, "cannot open for writing: " + errno_text(e));
  }
  // Replacing a file keeps its permissions.
  if (exists) (void)::fchmod(fd, st.st_mode & 07777);
  int e = write_all(fd, bytes);
  if (::close(fd) != 0 && e == 0) e = errno;
  if (e != 0) {
    std::error_code ignored;
    fs::remove(tmp_, ignored);
    fail(target_, "write failed: " + errno_text(e));
  }
}

StagedFile::~StagedFile() {
  if (!committed_ && !tmp_.empty()) {
    std::error_code ignored;
    fs::remove(tmp_, ignored);
  }
}

void StagedFile::commit() {
  if (committed_) return;
  throw_if_interrupted();  // the last moment to stop without leaving a new output
  commit_unchecked();
}

void StagedFile::commit_unchecked() {
  if (committed_) return;
  if (tmp_.empty()) {
    const int fd = ::open(resolved_.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) {
      const int e = errno;
      fail(target_, "cannot open for writing: " + errno_text(e));
    }
    int e = write_all(fd, in_place_bytes_);
    if (::close(fd) != 0 && e == 0) e = errno;
    if (e != 0) fail(target_, "write failed: " + errno_text(e));
    committed_ = true;
    return;
  }
  std::error_code ec;
  fs::rename(tmp_, resolved_, ec);
  if (ec) {
    const std::string why = ec.message();  // before the clean-up can touch errno
    std::error_code ignored;
    fs::remove(tmp_, ignored);
    fail(target_, "cannot rename into place: " + why);
  }
  committed_ = true;
  registration_.reset();
}

void commit_together(const std::vector<StagedFile*>& files) {
  throw_if_interrupted();  // once: a group is committed whole or not at all
  for (StagedFile* f : files)
    if (f && f->tmp_.empty()) f->commit_unchecked();
  // The renames. Each file they replace stays reachable under a hard link until every rename is
  // done, so a rename that fails (a file that cannot be replaced) puts back what the earlier ones
  // replaced and removes what they created: the group is in place whole, or the old files are.
  struct Undo {
    fs::path target, backup;
    bool existed = false, renamed = false;
    std::unique_ptr<TempRegistration> registration;  // a forced exit removes the backup
  };
  std::vector<Undo> done;
  try {
    for (StagedFile* f : files) {
      if (!f || f->committed_) continue;
      Undo u;
      u.target = f->resolved_;
      std::error_code ec;
      if (fs::is_regular_file(fs::symlink_status(u.target, ec))) {
        u.existed = true;
        const fs::path b = u.target.parent_path() / hidden_name(u.target.filename().string(), ".old-" + unique_tag());
        fs::create_hard_link(u.target, b, ec);
        if (!ec) {
          u.backup = b;
          u.registration = std::make_unique<TempRegistration>(b);
        }
      }
      done.push_back(std::move(u));
      f->commit_unchecked();
      done.back().renamed = true;
    }
  } catch (...) {
    std::error_code ec;
    for (auto it = done.rbegin(); it != done.rend(); ++it) {
      if (it->renamed && !it->backup.empty()) fs::rename(it->backup, it->target, ec);
      else if (it->renamed && !it->existed) fs::remove(it->target, ec);
      else if (!it->backup.empty()) fs::remove(it->backup, ec);
    }
    throw;
  }
  std::error_code ec;
  for (const Undo& u : done)
    if (!u.backup.empty()) fs::remove(u.backup, ec);
}

void commit_together(std::initializer_list<StagedFile*> files) { commit_together(std::vector<StagedFile*>(files)); }

void write_file_atomic(const fs::path& target, std::string_view bytes) {
  StagedFile f(target, bytes);
  f.commit();
}

AtomicDir::AtomicDir(fs::path target) : target_(std::move(target)) {
  check_output_folder(target_);
  // Normalised: through "x/../x" the target would stop resolving once the old x is moved away.
  resolved_ = canonical_output(target_);
  if (resolved_.empty()) resolved_ = resolve_output_path(target_).lexically_normal();
  if (!resolved_.has_filename() || resolved_ == resolved_.root_path())
    fail(target_, "names no folder that can be replaced");
  fs::path parent = resolved_.parent_path();
  if (parent.empty()) parent = ".";
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) failf(target_, "cannot create the folder {}: {}", parent.string(), ec.message());
  tmp_ = parent / hidden_name(resolved_.filename().string(), ".tmp-" + unique_tag());
  registration_ = std::make_unique<TempRegistration>(tmp_);
  shown_ = std::make_unique<ShowPathAs>(tmp_.string(), target_.string());
  fs::create_directories(tmp_, ec);
  if (ec) fail(target_, "cannot create output folder: " + ec.message());
}

AtomicDir::~AtomicDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }
}

void AtomicDir::commit() {
  std::error_code ec;
  fs::path old;
  throw_if_interrupted();  // the last moment to stop without leaving a new output
  {
    // What this output holds, so that a later run can tell it from what someone added to it.
    std::vector<std::string> names;  // sorted: the same output gives the same bytes
    for (const auto& e : fs::directory_iterator(tmp_, ec)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    std::ofstream list(tmp_ / kOutputList, std::ios::binary);
    for (const std::string& n : names) list << n << '\n';
    list.close();
    if (!list) fail(target_, "cannot write the list of what it holds (disk full?)");
  }
  const fs::file_status st = fs::symlink_status(resolved_, ec);
  if (fs::exists(st)) {
    // Checked again: something may have appeared there while the output was being written.
    if (!fs::is_directory(st)) fail(target_, "exists and is not a folder");
    old = resolved_.parent_path() / hidden_name(resolved_.filename().string(), ".old-" + unique_tag());
    fs::rename(resolved_, old, ec);
    if (ec) fail(target_, "cannot replace existing output: " + ec.message());
  }
  fs::rename(tmp_, resolved_, ec);
  if (ec) {
    const std::string why = ec.message();
    std::error_code ignored;
    if (!old.empty()) fs::rename(old, resolved_, ignored);  // put the old output back
    fail(target_, "cannot rename output into place: " + why);
  }
  committed_ = true;
  registration_.reset();
  if (!old.empty()) fs::remove_all(old, ec);
}

std::string read_file(const fs::path& p, size_t max_bytes) {
  std::error_code ec;
  const fs::file_status link = fs::symlink_status(p, ec);
  if (!fs::exists(link)) fail(p, "file not found");
  const fs::file_status st = fs::status(p, ec);
  if (fs::is_symlink(link) && (ec || !fs::exists(st)))
    fail(p, "is a broken symbolic link" + (ec ? " (" + ec.message() + ")" : std::string()));
  if (fs::is_directory(st)) fail(p, "is a folder, expected a file");
  if (!fs::is_regular_file(st)) fail(p, "is not a regular file (a device, FIFO or socket?)");
  const auto size = fs::file_size(p, ec);
  if (ec) fail(p, "cannot read: " + ec.message());
  if (size > max_bytes) failf(p, "file too large ({} bytes, limit {})", size, max_bytes);
  std::ifstream f(p, std::ios::binary);
  if (!f) fail(p, "cannot open for reading");
  std::string data(size, '\0');
  f.read(data.data(), static_cast<std::streamsize>(size));
  if (static_cast<size_t>(f.gcount()) != size) fail(p, "short read");
  return data;
}

}  // namespace texel
