#!/usr/bin/env bash
# ASan + UBSan build of the library and the whole test suite, in build-asan/
# (RelWithDebInfo at -O1), then runs ctest in it. Any sanitizer report fails
# the test that triggered it (UBSan does not recover; ASan aborts).
# Environment: BUILD_DIR (default build-asan), JOBS (default 2), NICE (default
# 10), CTEST_ARGS (extra ctest arguments, e.g. "-R io"), SKIP_TESTS=1 to build
# only, TEST_TIMEOUT (per test, default 5400 s: the sanitized tests run 3-10x
# slower than Release). Apps and benchmarks are not built (no ctest test runs
# them). -O1 -g1: fast enough to run, cheap to compile, line numbers in
# reports. Exits non-zero if the build or any test fails.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build-asan}
JOBS=${JOBS:-2}
NICE=${NICE:-10}

# Sanitizer runtime options (also picked up by ctest's child processes).
# detect_leaks=1: leaks in our code fail the test. The suppression file lists
# third-party (glog/Ceres/OpenCV) reports only, each with a comment.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:suppressions=$ROOT/scripts/ubsan.supp}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$ROOT/scripts/lsan.supp}

start=$(date +%s)
nice -n "$NICE" cmake -S "$ROOT" -B "$BUILD_DIR" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DDYNOJEPP_SANITIZE=ON \
  -DDYNOJEPP_TEST_TIMEOUT="${TEST_TIMEOUT:-5400}" \
  -DDYNOJEPP_TEST_DISCOVERY_TIMEOUT=600 \
  -DDYNOJEPP_BUILD_APPS=OFF -DDYNOJEPP_BUILD_BENCHMARKS=OFF
nice -n "$NICE" cmake --build "$BUILD_DIR" -j "$JOBS"
built=$(date +%s)
echo "[sanitize] build: $((built - start)) s"
[ "${SKIP_TESTS:-0}" = 1 ] && exit 0
cd "$BUILD_DIR"
# shellcheck disable=SC2086
status=0
nice -n "$NICE" ctest --output-on-failure -j "$JOBS" ${CTEST_ARGS:-} || status=$?
echo "[sanitize] ctest: $(( $(date +%s) - built )) s (exit $status)"
exit "$status"
