# texel: the two README commands are `make demo` and `make test`.
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
CTEST_ARGS ?=
FUZZ_SECONDS ?= 60

.PHONY: deps configure build demo test bench sanitize fuzz clean

deps:
	@./scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	@./scripts/demo.sh $(BUILD)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) $(CTEST_ARGS)

bench: configure
	@cmake --build $(BUILD) -j $(JOBS) --target texel_bench
	@$(BUILD)/bin/texel_bench

# The whole suite under ASan + UBSan with leak detection (docs/SANITIZE.md). -O1 -g1: a third of the
# compile time of -O2 -g, and reports still have file:line. exitcode=86: a sanitizer report in a CLI
# child that a test runs is never taken for texel's own exit 1. TEXEL_SANITIZE_RUN: the registration
# tests refine fewer points (tests/register/analytic_scans.h). intercept_tls_get_addr=0: with it, GCC
# 12's LeakSanitizer records a bogus dynamic-TLS range on Debian 12's glibc and its tracer segfaults
# at exit (docs/SANITIZE.md); dynamic TLS blocks stay reachable through the malloc'd DTV without it.
SANITIZE_ENV = ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:exitcode=86:intercept_tls_get_addr=0 \
  LSAN_OPTIONS=suppressions=$(CURDIR)/scripts/lsan.supp \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:exitcode=86 TEXEL_SANITIZE_RUN=1

sanitize: deps
	@cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
	  -DTEXEL_SANITIZE=ON >/dev/null
	@cmake --build build-asan -j $(JOBS)
	@$(SANITIZE_ENV) ctest --test-dir build-asan --output-on-failure -j $(JOBS) $(CTEST_ARGS)

fuzz: build
	@./scripts/install-deps.sh fuzz
	@./scripts/fuzz.sh $(FUZZ_SECONDS) $(JOBS)

clean:
	@rm -rf $(BUILD) build-asan build-fuzz
