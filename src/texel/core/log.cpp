#include "texel/core/log.h"

#include "texel/core/interrupt.h"

#include <unistd.h>

#include <cstdio>

#include <spdlog/sinks/stdout_color_sinks.h>

namespace texel {

void init_logging(int verbosity) {
  auto logger = spdlog::stderr_color_mt("texel");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%^%l%$: %v");
  spdlog::set_level(verbosity >= 2 ? spdlog::level::debug
                    : verbosity == 1 ? spdlog::level::info
                                     : spdlog::level::warn);
}

Progress::Progress(std::string label, size_t total)
    : label_(std::move(label)), total_(total), tty_(isatty(STDERR_FILENO) != 0) {}

Progress::~Progress() {
  if (tty_ && total_ > 0) draw(true);
}

void Progress::step(size_t n) {
  throw_if_interrupted();  // long loops step their progress: a clean place to stop on SIGINT
  done_ += n;
  auto now = std::chrono::steady_clock::now();
  if (tty_ && (now - last_draw_ > std::chrono::milliseconds(100) || done_ >= total_)) {
    draw(false);
    last_draw_ = now;
  }
}

void Progress::draw(bool final) {
  const int width = 30;
  const size_t shown = std::min(done_, total_);
  const int filled = total_ ? static_cast<int>(width * shown / total_) : width;
  std::string bar(filled, '#');
  bar.resize(width, ' ');
  std::fprintf(stderr, "\r%s [%s] %zu/%zu%s", label_.c_str(), bar.c_str(), shown, total_, final ? "\n" : "");
  std::fflush(stderr);
}

StageTimer::~StageTimer() { spdlog::info("{}: {:.1f} ms", stage_, elapsed_ms()); }

double StageTimer::elapsed_ms() const {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
}

}  // namespace texel
