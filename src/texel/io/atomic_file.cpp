#include "texel/io/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <random>

#include "texel/core/error.h"

namespace fs = std::filesystem;

namespace texel {

static std::string unique_tag() {
  static std::atomic<unsigned> counter{0};
  return fmt::format("{}-{}", static_cast<long>(getpid()), counter++);
}

fs::path temp_sibling(const fs::path& target) {
  fs::path dir = target.parent_path();
  std::string name = "." + target.stem().string() + ".tmp-" + unique_tag() + target.extension().string();
  return dir.empty() ? fs::path(name) : dir / name;
}

void write_file_atomic(const fs::path& target, std::string_view bytes) {
  const fs::path tmp = temp_sibling(target);
  const TempRegistration registration(tmp);
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) fail(target, "cannot open for writing");
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    f.flush();
    if (!f) {
      std::error_code ec;
      fs::remove(tmp, ec);
      fail(target, "write failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    fail(target, "cannot rename into place: " + ec.message());
  }
}

AtomicDir::AtomicDir(fs::path target) : target_(std::move(target)) {
  fs::path parent = target_.parent_path();
  if (parent.empty()) parent = ".";
  std::error_code ec;
  fs::create_directories(parent, ec);
  tmp_ = parent / ("." + target_.filename().string() + ".tmp-" + unique_tag());
  registration_ = std::make_unique<TempRegistration>(tmp_);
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
  if (fs::exists(target_)) {
    old = target_.parent_path() / ("." + target_.filename().string() + ".old-" + unique_tag());
    fs::rename(target_, old, ec);
    if (ec) fail(target_, "cannot replace existing output: " + ec.message());
  }
  throw_if_interrupted();  // the last moment to stop without leaving a new output
  fs::rename(tmp_, target_, ec);
  if (ec) fail(target_, "cannot rename output into place: " + ec.message());
  committed_ = true;
  registration_.reset();
  if (!old.empty()) fs::remove_all(old, ec);
}

std::string read_file(const fs::path& p, size_t max_bytes) {
  std::error_code ec;
  if (!fs::exists(p, ec)) fail(p, "file not found");
  if (fs::is_directory(p, ec)) fail(p, "is a folder, expected a file");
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
