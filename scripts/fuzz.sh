#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, -DDYNOJEPP_FUZZ=ON, ASan + UBSan) in
# build-fuzz/ and runs each for a bounded time. Seeds: test/fuzz/corpus/<t>/
# (read only); new inputs go to build-fuzz/corpus/<t>/; crashes, hangs and
# leaks to build-fuzz/findings/<t>/ (copy one to test/fuzz/regressions/<t>/
# once fixed: fuzz_regression_test replays it in every build).
# Usage: scripts/fuzz.sh [target ...]   (default: all targets)
# Environment: FUZZ_SECONDS per target (default 60), FUZZ_JOBS parallel
# fuzzing processes per target (default 1), JOBS build jobs (default 2),
# NICE (default 10), BUILD_DIR (default build-fuzz), FUZZ_ARGS (extra
# libFuzzer flags).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build-fuzz}
FUZZ_SECONDS=${FUZZ_SECONDS:-60}
JOBS=${JOBS:-2}
NICE=${NICE:-10}
ALL=(key_value scenario map_yaml map_image measurement_dataset vdo_dataset
     tum results_csv)
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=("${ALL[@]}")

CXX=${CXX:-clang++}
nice -n "$NICE" cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_CXX_COMPILER="$CXX" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDYNOJEPP_FUZZ=ON \
  -DDYNOJEPP_BUILD_TESTS=OFF -DDYNOJEPP_BUILD_APPS=OFF \
  -DDYNOJEPP_BUILD_BENCHMARKS=OFF >/dev/null
nice -n "$NICE" cmake --build "$BUILD_DIR" -j "$JOBS" \
  --target "${TARGETS[@]/#/fuzz_}"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
for t in "${TARGETS[@]}"; do
  corpus=$BUILD_DIR/corpus/$t
  findings=$BUILD_DIR/findings/$t
  mkdir -p "$corpus" "$findings"
  seeds=("$ROOT/test/fuzz/corpus/$t")
  [ -d "$ROOT/test/fuzz/regressions/$t" ] && seeds+=("$ROOT/test/fuzz/regressions/$t")
  echo "[fuzz] $t: ${FUZZ_SECONDS} s"
  # -timeout: an input taking > 10 s is a hang; -rss_limit_mb bounds memory.
  # shellcheck disable=SC2086
  if ! nice -n "$NICE" "$BUILD_DIR/fuzz/fuzz_$t" "$corpus" "${seeds[@]}" \
      -max_total_time="$FUZZ_SECONDS" -timeout=10 -rss_limit_mb=2048 \
      -max_len=16384 -print_final_stats=1 -artifact_prefix="$findings/" \
      ${FUZZ_JOBS:+-fork=$FUZZ_JOBS} ${FUZZ_ARGS:-} \
      >"$BUILD_DIR/fuzz_$t.log" 2>&1; then
    echo "[fuzz] $t: FAILED (see $BUILD_DIR/fuzz_$t.log, $findings/)"
    status=1
  fi
  grep -E "^(#[0-9]+.*DONE|stat::number_of_executed_units|stat::peak_rss_mb)" \
    "$BUILD_DIR/fuzz_$t.log" | sed "s/^/[fuzz] $t: /" || true
  grep -E "^#[0-9]+" "$BUILD_DIR/fuzz_$t.log" | tail -1 | sed "s/^/[fuzz] $t: /" || true
done
exit $status
