#include "texel/core/interrupt.h"

#include <dirent.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cstring>

namespace texel {

namespace {

constexpr int kSlots = 64;
constexpr size_t kPathMax = 4096;
char g_paths[kSlots][kPathMax];
std::atomic<bool> g_claimed[kSlots];  // slot taken by a TempRegistration
std::atomic<bool> g_ready[kSlots];    // its path is complete: the forced clean-up may use it
volatile sig_atomic_t g_signal = 0;

// Recursive removal with plain system calls (the last-resort path, from a signal handler).
void remove_tree(const char* path, int depth) {
  struct stat st;
  if (lstat(path, &st) != 0) return;
  if (S_ISDIR(st.st_mode) && depth < 32) {
    if (DIR* d = opendir(path)) {
      while (dirent* e = readdir(d)) {
        if (!std::strcmp(e->d_name, ".") || !std::strcmp(e->d_name, "..")) continue;
        char child[kPathMax];
        const size_t n = std::strlen(path), m = std::strlen(e->d_name);
        if (n + 1 + m >= kPathMax) continue;
        std::memcpy(child, path, n);
        child[n] = '/';
        std::memcpy(child + n + 1, e->d_name, m + 1);
        remove_tree(child, depth + 1);
      }
      closedir(d);
    }
    rmdir(path);
  } else {
    unlink(path);
  }
}

[[noreturn]] void force_exit(int signo) {
  for (int i = 0; i < kSlots; ++i)
    if (g_ready[i].load()) remove_tree(g_paths[i], 0);
  static const char msg[] = "texel: interrupted; temporary outputs removed\n";
  [[maybe_unused]] const ssize_t w = write(STDERR_FILENO, msg, sizeof msg - 1);
  _exit(128 + signo);
}

void on_signal(int signo) {
  if (signo == SIGALRM) force_exit(g_signal ? g_signal : SIGINT);
  if (g_signal) force_exit(signo);  // a second signal: do not wait
  g_signal = signo;
  alarm(5);  // the command has 5 s to reach a progress step and unwind
}

}  // namespace

Interrupted::Interrupted(int signo)
    : Error(signo == SIGTERM ? "interrupted (SIGTERM); no output written" : "interrupted (SIGINT); no output written"),
      signo_(signo) {}

void install_interrupt_handlers() {
  static bool installed = false;
  if (installed) return;
  installed = true;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGALRM, &sa, nullptr);
}

int interrupt_signal() { return g_signal; }

void throw_if_interrupted() {
  if (const int s = g_signal) throw Interrupted(s);
}

TempRegistration::TempRegistration(const std::filesystem::path& p) {
  const std::string s = std::filesystem::absolute(p).string();
  if (s.size() >= kPathMax) return;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (!g_claimed[i].compare_exchange_strong(expected, true)) continue;
    std::memcpy(g_paths[i], s.c_str(), s.size() + 1);
    g_ready[i].store(true);
    slot_ = i;
    return;
  }
}

TempRegistration::~TempRegistration() {
  if (slot_ < 0) return;
  g_ready[slot_].store(false);
  g_claimed[slot_].store(false);
}

}  // namespace texel
