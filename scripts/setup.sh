#!/usr/bin/env bash
# Shared set-up of ./run.sh and ./test.sh: install the Debian packages that are missing, then
# configure and build Release in build/ with every core (ccache when installed).
# Usage: scripts/setup.sh [extra cmake arguments]   (BUILD_DIR overrides build/)
set -euo pipefail
cd "$(dirname "$0")/.."

# clang and libclang-rt-14-dev (libFuzzer, a Recommends that --no-install-recommends skips):
# the fuzzing step of ./test.sh (fuzz/run.sh).
packages=(cmake make g++ git libdeal.ii-dev libeigen3-dev libgtest-dev openmpi-bin libopenmpi-dev
          ccache python3-matplotlib clang libclang-rt-14-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing missing Debian packages: ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    echo "setup: not root; install them with: sudo apt-get install ${missing[*]}" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

build_dir="${BUILD_DIR:-build}"
mkdir -p "$build_dir"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" "$@" >"$build_dir/configure.log" 2>&1 \
  || { cat "$build_dir/configure.log"; exit 1; }
cmake --build "$build_dir" -j "$(nproc)"
