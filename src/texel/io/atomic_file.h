#pragma once
// Outputs are written to a temporary name in the target folder and renamed into place, so an
// interrupted run leaves no partial file or folder.
//
// What an output path may name (every single-file and folder output goes through here):
//  - nothing, or a regular file: a temporary sibling is written, then renamed over it;
//  - a symbolic link: it is followed (to the end of a chain) and the file it names is the target:
//    the temporary is written beside that file and renamed onto it, the link stays;
//  - something that exists and is not a regular file or folder (a character device such as
//    /dev/null or /dev/stdout, a FIFO): a file output is opened and written in place, never
//    replaced (it cannot be partial in the sense a file can);
//  - a folder where a file is expected, or a non-folder where a folder is expected: an error,
//    and nothing is touched.
#include <filesystem>
#include <initializer_list>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "texel/core/interrupt.h"

namespace texel {

// A temporary sibling path of `target` that keeps its extension (codecs choose by it).
std::filesystem::path temp_sibling(const std::filesystem::path& target);

// Where an output named `target` really goes: symbolic links followed (a dangling link names the
// file it would create), a trailing separator dropped. Throws texel::Error on a link loop.
std::filesystem::path resolve_output_path(const std::filesystem::path& target);

// Up-front checks, so a command refuses a bad output path before it does any work. Throws
// texel::Error naming `target`:
//  - file outputs: an existing folder, or a folder to write into that does not exist;
//  - folder outputs: something that exists and is not a folder.
void check_output_file(const std::filesystem::path& target);
void check_output_folder(const std::filesystem::path& target);

// Whether two output paths name the same file (after symbolic links; hard links too when both
// exist). A device or FIFO (/dev/null) may take both: it is written in place, nothing is replaced.
bool same_output(const std::filesystem::path& a, const std::filesystem::path& b);

// Where an output really goes, absolute and normalised (links followed); empty when unresolvable.
std::filesystem::path canonical_output(const std::filesystem::path& target);

// Whether `ancestor` is `p` or a folder above it (both canonical: canonical_output).
bool is_within(const std::filesystem::path& p, const std::filesystem::path& ancestor);

// A folder output replaces the whole folder (AtomicDir), so commands also refuse, before any work,
// a folder that would take with it what they read or what they did not write:
//  - `target` is `input` (a dataset folder, or the folder of a transforms.json): written over
//    itself, a dataset would lose every file texel does not write (notes, a source format's own
//    files when converting);
//  - `target` is a folder above `input`;
//  - `target` exists, is not empty and holds no `marker` (the file every output of this kind has:
//    transforms.json for a dataset, report.json for an evaluation), so it is not an earlier output.
//  - `target` is an earlier output that holds entries it did not write (check_only_texel_wrote).
struct OutputFolderGuard {
  std::string marker;
  std::filesystem::path input;
};
void check_output_folder(const std::filesystem::path& target, const OutputFolderGuard& guard);

// Every folder output lists its top-level entries in this file (AtomicDir::commit).
inline constexpr const char* kOutputList = ".texel-output";

// One file output, staged: the constructor writes the bytes to a temporary sibling (or, for a
// target that is not a regular file, keeps them to write in place); commit() puts them in place.
// Not committed, the destructor removes the temporary and the target is unchanged.
class StagedFile {
 public:
  StagedFile(std::filesystem::path target, std::string_view bytes);
  ~StagedFile();
  // Refuses (texel::Interrupted) after SIGINT / SIGTERM: an interrupted command leaves no new output.
  void commit();
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;

 private:
  friend void commit_together(const std::vector<StagedFile*>& files);
  void commit_unchecked();
  std::filesystem::path target_;    // as the user named it (for messages)
  std::filesystem::path resolved_;  // what is written or replaced
  std::filesystem::path tmp_;       // empty when written in place
  std::string in_place_bytes_;
  std::unique_ptr<TempRegistration> registration_;
  bool committed_ = false;
};

// Commits several staged outputs: the in-place ones first (a failure there leaves every file
// untouched), then the renames, each replaced file kept under a hard link until all are done: a
// rename that fails puts the replaced files back and removes the created ones, so the group is
// in place whole or not at all (in-place outputs excepted). An interrupt is checked once, before
// the first. Null entries are skipped.
void commit_together(const std::vector<StagedFile*>& files);
void commit_together(std::initializer_list<StagedFile*> files);

// Writes bytes to target atomically (temp file + rename; see above). Throws texel::Error.
void write_file_atomic(const std::filesystem::path& target, std::string_view bytes);

// A temporary folder beside `target`; commit() renames it into place (replacing an existing
// folder); the destructor removes it when not committed. An existing `target` that is not a
// folder is refused (texel::Error), never replaced.
class ShowPathAs;

class AtomicDir {
 public:
  explicit AtomicDir(std::filesystem::path target);
  ~AtomicDir();
  const std::filesystem::path& path() const { return tmp_; }
  const std::filesystem::path& final_path() const { return resolved_; }  // where commit() puts it (absolute)
  void commit();
  AtomicDir(const AtomicDir&) = delete;
  AtomicDir& operator=(const AtomicDir&) = delete;

 private:
  std::filesystem::path target_, resolved_, tmp_;
  std::unique_ptr<TempRegistration> registration_;  // removed by a forced exit on SIGINT/SIGTERM
  std::unique_ptr<ShowPathAs> shown_;               // warnings name the target, not the staging folder
  bool committed_ = false;
};

// Reads a whole file, refusing files over max_bytes. Throws texel::Error naming the file.
std::string read_file(const std::filesystem::path& p, size_t max_bytes = size_t(2) << 30);

}  // namespace texel
