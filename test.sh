#!/usr/bin/env bash
# Installs what is missing, builds, and runs the test suite; exits non-zero on any failure.
#   ./test.sh             all tests but the `long` label when CI=true, all tests otherwise
#   ./test.sh --sanitize  the same under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/)
# Then (not with --sanitize) the libFuzzer targets of our readers run for MENISCUS_FUZZ_SECONDS
# (15 by default) each when clang is installed (fuzz/run.sh, build-fuzz/); MENISCUS_FUZZ=0 skips.
set -euo pipefail
cd "$(dirname "$0")"
if [ "${1:-}" = "--sanitize" ]; then
  export BUILD_DIR=build-asan BUILD_TYPE=Release  # deal.II knows Debug and Release only
  scripts/setup.sh -DMENISCUS_SANITIZE=ON
  # Memory errors and undefined behaviour are checked; leak detection is off because deal.II's
  # dependencies (Open MPI, Trilinos plugins) keep allocations until exit in every program.
  export ASAN_OPTIONS="detect_leaks=0"
else
  scripts/setup.sh
fi
build_dir="${BUILD_DIR:-build}"
exclude=()
if [ "${CI:-}" = "true" ]; then
  exclude=(-LE long)
fi
(cd "$build_dir" && ctest --output-on-failure -j "$(nproc)" "${exclude[@]}")
if [ "${1:-}" != "--sanitize" ] && [ "${MENISCUS_FUZZ:-1}" != 0 ]; then
  fuzz/run.sh "${MENISCUS_FUZZ_SECONDS:-15}"
fi
