#pragma once
// Logging goes to stderr (stdout is kept for --json output); a progress bar for long loops.
#include <chrono>
#include <string>
#include <string_view>

#include <spdlog/spdlog.h>

namespace texel {

// Control bytes (an escape sequence from an input file) as \xNN, so that messages quoting file
// names or contents cannot drive the terminal.
std::string escape_control(std::string_view text);

// While alive, log messages show `from` (a staging folder) as `to` (the output the user named),
// so a warning about a file being written names the file the user will find.
class ShowPathAs {
 public:
  ShowPathAs(std::string from, std::string to);
  ~ShowPathAs();
  ShowPathAs(const ShowPathAs&) = delete;
  ShowPathAs& operator=(const ShowPathAs&) = delete;

 private:
  std::string from_;
};

// `text` with the staging folders of the live ShowPathAs shown as their outputs.
std::string with_paths_shown(std::string text);

// verbosity: 0 = warnings and errors only, 1 = info, 2 = debug.
void init_logging(int verbosity);

// Prints "label [#####     ] k/n" on stderr when it is a terminal; silent otherwise.
class Progress {
 public:
  Progress(std::string label, size_t total);
  ~Progress();
  void step(size_t n = 1);
  void add_to_total(size_t n) { total_ += n; }  // more work than planned (a second round)
  void finish() { done_ = total_; }  // the work ended early (converged): the bar shows it done
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

 private:
  void draw(bool final);
  std::string label_;
  size_t total_, done_ = 0;
  bool tty_;
  std::chrono::steady_clock::time_point last_draw_;
};

// Logs "stage: N ms" at info level when it goes out of scope.
class StageTimer {
 public:
  explicit StageTimer(std::string stage) : stage_(std::move(stage)), start_(std::chrono::steady_clock::now()) {}
  ~StageTimer();
  double elapsed_ms() const;

 private:
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace texel
