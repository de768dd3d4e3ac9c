#!/usr/bin/env bash
# Installs what is missing, builds, and runs the test suite; exits non-zero on any failure.
#   ./test.sh             all tests but the `long` label when CI=true, all tests otherwise
#   ./test.sh --sanitize  the same under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/)
set -euo pipefail
cd "$(dirname "$0")"
if [ "${1:-}" = "--sanitize" ]; then
  export BUILD_DIR=build-asan BUILD_TYPE=Release  # deal.II knows Debug and Release only
  scripts/setup.sh -DMENISCUS_SANITIZE=ON
else
  scripts/setup.sh
fi
build_dir="${BUILD_DIR:-build}"
exclude=()
if [ "${CI:-}" = "true" ]; then
  exclude=(-LE long)
fi
cd "$build_dir"
ctest --output-on-failure -j "$(nproc)" "${exclude[@]}"
