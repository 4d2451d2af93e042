#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/) with clang in build-fuzz/ and runs each for a bounded
# time on a seed corpus made from the repository's own data and test inputs (nothing large is
# committed). Not part of CI: a run is CPU-heavy. Usage:
#   scripts/fuzz.sh [SECONDS_PER_TARGET (default 60)] [TARGET ...]
# Environment: CXX (default clang++), JOBS (default 2), FUZZ_DIR (default build-fuzz).
# Findings (crash-*, oom-*, timeout-* reproducers) are kept in $FUZZ_DIR/findings/<target>/
# and replayed by later runs;
# the corpora in $FUZZ_DIR/corpus/<target>/ grow across runs. Exit status 1 when any target
# found something. Reproduce one with: $FUZZ_DIR/bin/<target> <file>.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET=${1:-60}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(fuzz_euroc_csv fuzz_sensor_yaml fuzz_config_yaml fuzz_png fuzz_tum)
FUZZ_DIR=${FUZZ_DIR:-build-fuzz}
JOBS=${JOBS:-2}
CXX=${CXX:-clang++}
DATA=../shared/data/euroc_v101_static/mav0

mkdir -p "$FUZZ_DIR"
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B "$FUZZ_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$CXX" \
  -DMSVIO_BUILD_FUZZ=ON -DMSVIO_BUILD_TESTS=OFF -DMSVIO_BUILD_BENCH=OFF -DMSVIO_WERROR=OFF \
  "${launcher[@]}" > "$FUZZ_DIR/configure.log"
cmake --build "$FUZZ_DIR" -j "$JOBS" --target "${TARGETS[@]}" fuzz_seeds

# Seed corpora: small slices of the real EuRoC excerpt, the shipped configs and scenarios,
# generated PNGs and TUM files. Each seed starts with the target's selector byte.
seed() {  # seed TARGET NAME SELECTOR_BYTE < content
  local dir="$FUZZ_DIR/seeds/$1"
  mkdir -p "$dir"
  { printf "\\$(printf %03o "$3")"; cat; } > "$dir/$2"
}
plain() {  # plain TARGET NAME < content (targets without a selector byte)
  mkdir -p "$FUZZ_DIR/seeds/$1"
  cat > "$FUZZ_DIR/seeds/$1/$2"
}
rm -rf "$FUZZ_DIR/seeds"
if [ -d "$DATA" ]; then
  head -n 40 "$DATA/imu0/data.csv" | seed fuzz_euroc_csv imu 1
  { echo "#timestamp [ns],filename"; echo "1000,a.png"; echo "2000,b.png"; echo "2500,c.png"; } |
    seed fuzz_euroc_csv cam 0
  head -n 20 "$DATA/cam0/data.csv" | seed fuzz_euroc_csv cam_real 2
  for s in cam0 imu0; do plain fuzz_sensor_yaml "$s.yaml" < "$DATA/$s/sensor.yaml"; done
  gt="$DATA/state_groundtruth_estimate0/data.csv"
  head -n 30 "$gt" | seed fuzz_tum gt_euroc 2
  # TUM trajectory from the EuRoC ground truth: t[s] x y z qx qy qz qw.
  awk -F, 'NR > 1 && NR < 30 { printf "%d.%09d %s %s %s %s %s %s %s\n", $1 / 1e9, $1 % 1e9, $2, $3, $4, $6, $7, $8, $5 }' \
    "$gt" | tee >(seed fuzz_tum traj 0 > /dev/null) | seed fuzz_tum gt_tum 2
  awk -F, 'NR > 1 && NR < 10 { printf "%d.%09d", $1 / 1e9, $1 % 1e9; for (i = 0; i < 21; ++i) printf " %g", (i == 0 || i == 6 || i == 11 || i == 15 || i == 18 || i == 20) ? 0.01 : 0; print "" }' \
    "$gt" | seed fuzz_tum cov 1
fi
printf '# timestamp filename\n1305031102.175304 rgb/1.png\n1305031102.211214 rgb/1.png\n' | seed fuzz_tum rgb 3
for f in config/*.yaml scenarios/*.yaml; do plain fuzz_config_yaml "$(basename "$f")" < "$f"; done
printf 'flag: true\ninteger: -3\nunsigned_integer: 7\nbig: 9\nreal: 1e-3\ntext: "a b"\nchoice: dogleg\nlist: [1, 2.5]\nvec: [1, 2, 3]\nmat: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\ninner: {count: 4, names: [a, c]}\ndataset: {cameras: [cam0], use_imu: false}\n' |
  plain fuzz_config_yaml all_types.yaml
mkdir -p "$FUZZ_DIR/seeds/fuzz_png"
for flag in 0 1 3 5; do "$FUZZ_DIR/bin/fuzz_seeds" "$FUZZ_DIR/seeds/fuzz_png" "$flag" > /dev/null; done

status=0
summary="$FUZZ_DIR/summary.txt"
: > "$summary"
export MSVIO_FUZZ_TMP="$FUZZ_DIR/tmp"
mkdir -p "$MSVIO_FUZZ_TMP"
for t in "${TARGETS[@]}"; do
  corpus="$FUZZ_DIR/corpus/$t"
  findings="$FUZZ_DIR/findings/$t"
  mkdir -p "$corpus" "$findings"
  log="$FUZZ_DIR/$t.log"
  max_len=4096
  [ "$t" = fuzz_png ] && max_len=65536
  # -rss_limit_mb / -malloc_limit_mb: any single allocation or RSS beyond 2 GB is a finding
  # (a memory bomb); -timeout: one input taking over 10 s is a finding (a hang).
  set +e
  # Earlier findings are inputs too: a reproducer that still fails is found again at once.
  touch "$FUZZ_DIR/run_start"
  "$FUZZ_DIR/bin/$t" "$corpus" "$FUZZ_DIR/seeds/$t" "$findings" -max_total_time="$SECONDS_PER_TARGET" \
    -max_len=$max_len -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 \
    -artifact_prefix="$findings/" -print_final_stats=1 > "$log" 2>&1
  rc=$?
  set -e
  execs=$(grep -a -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  found=$(find "$findings" -type f -newer "$FUZZ_DIR/run_start" | wc -l)
  line="$t: ${SECONDS_PER_TARGET} s, $execs executions, exit $rc, $found finding(s), corpus $(ls "$corpus" | wc -l) files"
  echo "$line" | tee -a "$summary"
  if [ "$rc" -ne 0 ] || [ "$found" -ne 0 ]; then
    status=1
    grep -a -m 5 -E 'ERROR|invariant failed|SUMMARY' "$log" || true
  fi
done
rm -rf "$MSVIO_FUZZ_TMP"
echo "summary: $summary"
exit $status
