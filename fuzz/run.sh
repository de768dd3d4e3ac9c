#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (build-fuzz/, AddressSanitizer + UBSan) and runs each for
# a bounded time, starting from the seeds and past crashes in tests/robustness/corpus/<target>/.
#   fuzz/run.sh [SECONDS_PER_TARGET]     (default 20; MENISCUS_FUZZ_SECONDS overrides)
# Exits 1 if any target crashed. A crash input is left in build-fuzz/artifacts/<target>/: copy it
# into tests/robustness/corpus/<target>/ (the robustness_corpus test replays that directory in
# every normal build), then fix the reader.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-${MENISCUS_FUZZ_SECONDS:-20}}"
if ! command -v clang++ >/dev/null || [ ! -e "$(clang++ -print-file-name=libclang_rt.fuzzer-x86_64.a)" ]; then
  echo "fuzz: clang++ with libFuzzer not found (Debian: clang libclang-rt-14-dev); skipped"
  exit 0
fi
build=build-fuzz
mkdir -p "$build"
cmake -S fuzz -B "$build" -DCMAKE_CXX_COMPILER=clang++ >"$build/configure.log" 2>&1 \
  || { cat "$build/configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" >/dev/null
status=0
for target in cell_state sphere_list text_lists; do
  corpus="$build/corpus/$target" artifacts="$build/artifacts/$target"
  mkdir -p "$corpus" "$artifacts"
  # The fuzzer's own finds accumulate in build-fuzz/corpus across runs; the seeds stay in git.
  if "$build/fuzz_$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=1024 -max_len=4096 \
       -print_final_stats=1 -artifact_prefix="$artifacts/" "$corpus" "tests/robustness/corpus/$target" \
       >"$build/$target.log" 2>&1; then
    echo "fuzz: $target: $(grep -E '^stat::number_of_executed_units' "$build/$target.log" | awk '{print $2}') inputs in ${seconds} s, no crash"
  else
    echo "fuzz: $target CRASHED; input saved in $artifacts/:"
    grep -E 'ERROR|SUMMARY|contract violated|runtime error' "$build/$target.log" | head -5
    status=1
  fi
done
exit $status
