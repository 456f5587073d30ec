#include "texel/core/log.h"

#include <cctype>

#include "texel/core/interrupt.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <mutex>
#include <utility>
#include <vector>

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>

namespace texel {

std::string escape_control(std::string_view text) {
  std::string shown;
  shown.reserve(text.size());
  for (const char ch : text) {
    const auto u = static_cast<unsigned char>(ch);
    if (u < 0x20 || u == 0x7f) shown += fmt::format("\\x{:02x}", u);
    else shown += ch;
  }
  return shown;
}

namespace {

std::mutex g_shown_mutex;
std::vector<std::pair<std::string, std::string>> g_shown;  // ShowPathAs's (from, to), newest last

// The message, with staging folders shown as their outputs and control bytes escaped: warnings
// quote file names and file contents.
class EscapedMessage : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&, spdlog::memory_buf_t& dest) override {
    const std::string shown = escape_control(with_paths_shown(std::string(msg.payload.data(), msg.payload.size())));
    dest.append(shown.data(), shown.data() + shown.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override { return std::make_unique<EscapedMessage>(); }
};

}  // namespace

std::string with_paths_shown(std::string text) {
  std::lock_guard lock(g_shown_mutex);
  // A staging path ends where a name cannot go on (".out.tmp-12-1" is not ".out.tmp-12-13").
  const auto ends_there = [&](size_t end) {
    if (end >= text.size()) return true;
    const unsigned char c = static_cast<unsigned char>(text[end]);
    return !(std::isalnum(c) || c == '-' || c == '_' || c == '.');
  };
  for (auto it = g_shown.rbegin(); it != g_shown.rend(); ++it)
    for (size_t at = text.find(it->first); at != std::string::npos; at = text.find(it->first, at + 1)) {
      if (!ends_there(at + it->first.size())) continue;
      text.replace(at, it->first.size(), it->second);
      at += it->second.size() - 1;
    }
  return text;
}

ShowPathAs::ShowPathAs(std::string from, std::string to) : from_(from) {
  if (from.empty()) return;
  std::lock_guard lock(g_shown_mutex);
  g_shown.emplace_back(std::move(from), std::move(to));
}

ShowPathAs::~ShowPathAs() {
  if (from_.empty()) return;
  std::lock_guard lock(g_shown_mutex);
  const auto it = std::find_if(g_shown.rbegin(), g_shown.rend(), [&](const auto& p) { return p.first == from_; });
  if (it != g_shown.rend()) g_shown.erase(std::next(it).base());
}

void init_logging(int verbosity) {
  auto logger = spdlog::stderr_color_mt("texel");
  spdlog::set_default_logger(logger);
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  formatter->add_flag<EscapedMessage>('*').set_pattern("%^%l%$: %*");
  spdlog::set_formatter(std::move(formatter));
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
