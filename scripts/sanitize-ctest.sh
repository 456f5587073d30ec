#!/usr/bin/env bash
# Runs ctest in a sanitizer build (make sanitize; docs/SANITIZE.md). LeakSanitizer's stop-the-world
# tracer itself sometimes segfaults at process exit ("Tracer caught signal 11 ... LeakSanitizer has
# encountered a fatal error": google/sanitizers#1353, not a leak report, the test body has passed).
# Only when that signature is in the log are the failed tests run once more; a leak, an ASan or
# UBSan report, or a failed assertion fails the first run and fails again on the rerun.
set -uo pipefail
cd "$1" && shift
ctest --output-on-failure "$@" && exit 0
log=Testing/Temporary/LastTest.log
if grep -q "LeakSanitizer has encountered a fatal error" "$log"; then
  echo "sanitize-ctest: LeakSanitizer's tracer crashed at exit (google/sanitizers#1353); running the failed tests once more"
  ctest --output-on-failure --rerun-failed "$@"
  exit $?
fi
exit 1
