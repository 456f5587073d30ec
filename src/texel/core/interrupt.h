#pragma once
// SIGINT / SIGTERM: a long command stops at its next progress step with texel::Interrupted, so
// the destructors of its temporary outputs remove them; if it does not get there within a few
// seconds (or on a second signal), the handler removes every registered temporary itself and
// exits. Either way an interrupted run leaves no partial file or folder.
#include <filesystem>

#include "texel/core/error.h"

namespace texel {

class Interrupted : public Error {
 public:
  explicit Interrupted(int signo);
  int signo() const { return signo_; }

 private:
  int signo_;
};

// Installs the handlers (idempotent). Commands call it at start-up.
void install_interrupt_handlers();

// The signal received so far, 0 if none.
int interrupt_signal();
// Throws Interrupted when a signal has arrived.
void throw_if_interrupted();

// Registers a temporary output path for the forced clean-up while it exists (RAII).
class TempRegistration {
 public:
  explicit TempRegistration(const std::filesystem::path& p);
  ~TempRegistration();
  TempRegistration(const TempRegistration&) = delete;
  TempRegistration& operator=(const TempRegistration&) = delete;

 private:
  int slot_ = -1;
};

}  // namespace texel
