#pragma once
// Whether what went to stdout (--json, tables) arrived: a full disk is an error; a reader that
// stopped early (`| head`, EPIPE) is not, since the rest was not wanted.
#include <optional>
#include <string>

namespace texel::app {

// Flushes stdout; the error message ("stdout: write failed: ...") if a write failed, else nullopt.
std::optional<std::string> stdout_write_error();

// Prints `text` and flushes; throws texel::Error if it did not arrive (a reader that left is not
// an error), so a command can check before it commits its other outputs.
void print_to_stdout_checked(const std::string& text);

}  // namespace texel::app
