#!/usr/bin/env bash
# Builds the test suite with AddressSanitizer + UndefinedBehaviorSanitizer (-DMSVIO_SANITIZE=ON)
# and with ThreadSanitizer (-DMSVIO_SANITIZE_THREAD=ON), runs ctest in each build and prints a
# summary: tests passed/failed and the sanitizer reports found in the test logs. Exit code 0
# only if every selected build compiled and every selected test passed without a report.
#
#   scripts/sanitize.sh [--only asan|tsan] [--targets "t1 t2 ..."] [--tests REGEX]
#                       [--labels REGEX] [--jobs N] [--test-jobs M]
#
# --targets builds only those targets (default: everything); --tests passes -R REGEX to ctest
# (default: every test); --labels passes -L REGEX (the module label every test carries, e.g.
# 'frontend|init|pipeline'). --jobs: build jobs (default: the cores); --test-jobs: ctest jobs
# (default: --jobs; the build needs ~1.5 GB per job, the tests far less). E.g. the estimator's
# threads under TSan, quickly:
#   scripts/sanitize.sh --only tsan --targets "msvio_cli pipeline_test_pipelined" --tests Pipelined
# Environment: ASAN_BUILD_DIR (build-asan), TSAN_BUILD_DIR (build-tsan), MSVIO_TEST_REALTIME_SPEED
# (playback factor of the real-time tests; default here 0.25 under ASan, 0.1 under TSan), CCACHE_DIR etc. as for
# the normal build. Sanitized code runs 2-3x (ASan) to 5-15x (TSan) slower: the per-test timeout
# is raised to MSVIO_TEST_TIMEOUT (default here 3600 s). Both full builds are CPU-heavy (each
# about as long as the Release build, the heaviest files need ~1.5 GB of memory per job).
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"

only=""
targets=""
tests=""
labels=""
jobs="${JOBS:-$(nproc)}"
test_jobs=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --only) only="$2"; shift 2 ;;
    --targets) targets="$2"; shift 2 ;;
    --tests) tests="$2"; shift 2 ;;
    --labels) labels="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --test-jobs) test_jobs="$2"; shift 2 ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "sanitize.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$only" in ""|asan|tsan) ;; *) echo "sanitize.sh: --only asan or tsan, not '$only'" >&2; exit 2 ;; esac

launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
timeout_s="${MSVIO_TEST_TIMEOUT:-3600}"

# Reports fail the test (halt_on_error) and name the test in ctest's log. Leak checking is on;
# TSan reads scripts/tsan.supp (races inside uninstrumented third-party libraries only).
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$root/scripts/tsan.supp}"

declare -A result
overall=0

run_one() {  # name build_dir cmake_flag realtime_speed_factor
  local name="$1" dir="$2" flag="$3" speed="$4" log
  log="$dir/sanitize.log"
  mkdir -p "$dir"
  echo "sanitize: [$name] configuring $dir ..."
  if ! cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "$flag=ON" -DMSVIO_BUILD_BENCH=OFF \
      -DMSVIO_TEST_TIMEOUT="$timeout_s" "${launcher[@]}" >"$log" 2>&1; then
    result[$name]="configure FAILED (see $log)"; overall=1; return
  fi
  echo "sanitize: [$name] building ${targets:-everything} (-j$jobs) ..."
  local tgt=()
  for t in $targets; do tgt+=(--target "$t"); done
  if ! cmake --build "$dir" -j "$jobs" "${tgt[@]}" >>"$log" 2>&1; then
    result[$name]="build FAILED (see $log)"; overall=1; return
  fi
  echo "sanitize: [$name] running ctest ${tests:+-R $tests }${labels:+-L $labels} ..."
  local sel=()
  [[ -n "$tests" ]] && sel+=(-R "$tests")
  [[ -n "$labels" ]] && sel+=(-L "$labels")
  local rc=0
  # The real-time tests play their data slower (tests/pipeline/realtime_speed.h): instrumented
  # code would otherwise drop keyframes for the sanitizer's cost, not msvio's.
  MSVIO_TEST_REALTIME_SPEED="${MSVIO_TEST_REALTIME_SPEED:-$speed}" \
    ctest --test-dir "$dir" -j "${test_jobs:-$jobs}" --output-on-failure "${sel[@]}" >>"$log" 2>&1 || rc=$?
  local summary reports
  summary=$(grep -E "tests passed|No tests were found" "$log" | tail -1 || true)
  # Sanitizer reports in the test output (ctest keeps it in LastTest.log).
  reports=$(cat "$log" "$dir"/Testing/Temporary/LastTest*.log 2>/dev/null |
    grep -cE "ERROR: AddressSanitizer|ERROR: LeakSanitizer|runtime error:|WARNING: ThreadSanitizer" || true)
  result[$name]="${summary:-ctest did not run}; sanitizer reports: $reports (log: $log)"
  if [[ $rc != 0 || $reports != 0 ]]; then
    overall=1
    result[$name]+=$'\n    failed: '"$(grep -E '^\s+[0-9]+ - ' "$log" | sed 's/^ *//' | tr '\n' ';' || true)"
  fi
}

[[ -z "$only" || "$only" == asan ]] && run_one asan "${ASAN_BUILD_DIR:-build-asan}" -DMSVIO_SANITIZE 0.25
[[ -z "$only" || "$only" == tsan ]] && run_one tsan "${TSAN_BUILD_DIR:-build-tsan}" -DMSVIO_SANITIZE_THREAD 0.1

echo
echo "sanitize: summary"
for k in asan tsan; do
  [[ -n "${result[$k]:-}" ]] && echo "  $k: ${result[$k]}"
done
exit $overall
