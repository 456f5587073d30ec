#pragma once
// Outputs are written to a temporary name in the target folder and renamed into place, so an
// interrupted run leaves no partial file or folder.
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "texel/core/interrupt.h"

namespace texel {

// A temporary sibling path of `target` that keeps its extension (codecs choose by it).
std::filesystem::path temp_sibling(const std::filesystem::path& target);

// Writes bytes to target atomically (temp file + rename). Throws texel::Error.
void write_file_atomic(const std::filesystem::path& target, std::string_view bytes);

// A temporary folder beside `target`; commit() renames it into place (replacing an existing
// folder); the destructor removes it when not committed.
class AtomicDir {
 public:
  explicit AtomicDir(std::filesystem::path target);
  ~AtomicDir();
  const std::filesystem::path& path() const { return tmp_; }
  void commit();
  AtomicDir(const AtomicDir&) = delete;
  AtomicDir& operator=(const AtomicDir&) = delete;

 private:
  std::filesystem::path target_, tmp_;
  std::unique_ptr<TempRegistration> registration_;  // removed by a forced exit on SIGINT/SIGTERM
  bool committed_ = false;
};

// Reads a whole file, refusing files over max_bytes. Throws texel::Error naming the file.
std::string read_file(const std::filesystem::path& p, size_t max_bytes = size_t(2) << 30);

}  // namespace texel
