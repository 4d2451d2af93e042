#!/usr/bin/env bash
# Memory soak of the offline pipeline (issue 5: "resident memory flat over a 10-minute run").
# Simulates a long monocular room flight (scenarios/euroc_room.yaml, cam0 only, ~0.36 MB per
# frame at PNG level 0: ~4.3 GB for 10 min), runs `msvio run` on it under /usr/bin/time -v,
# samples the process's VmRSS every --interval seconds, and prints the RSS against the data
# time being processed (from the bytes the process has read, /proc/PID/io rchar: the images
# are almost all of it), the peak, the growth per minute of data, wall time and real-time factor.
#
#   scripts/soak.sh [--duration 600] [--dataset DIR] [--work DIR] [--interval 5] [--keep]
#                   [--msvio build/bin/msvio] [--config config/sim_rig.yaml] [--realtime]
#                   [--png-compression N] [--camera-scale S] [--max-growth 1.0]
#
# --dataset reuses a rendered dataset (else one is simulated into WORK/dataset and deleted at
# the end unless --keep). --realtime plays it back at the recorded rate instead (wall = data).
# --png-compression N renders the PNGs at zlib level N (default 0: ~0.36 MB per frame, 26 GB per
# hour of data; level 1: ~0.21 MB, 15 GB per hour, at a slower render and decode). A 1-hour soak:
#   scripts/soak.sh --duration 3600 --png-compression 1 --interval 10
# (rendering takes about as long as the flight on 2 cores; check the free disk space first).
# --camera-scale S renders cam0 at S times its size (width, height, fx, fy, cx, cy scaled; the
# distortion, in normalized coordinates, unchanged): S = 0.5 gives 376x240 images, about 4x
# cheaper to render, write and decode and 4x less disk. The memory that could grow over a long
# run is the estimator's state, not the image size (images are decoded a few frames ahead and
# freed), so a scaled soak tests the same thing; the front-end sees the same scene at half the
# resolution (its pixel thresholds are not scaled). The 1-hour soak as run for issue 11:
#   scripts/soak.sh --duration 3600 --png-compression 1 --camera-scale 0.5 --interval 10
# --max-growth M: exit 1 if the RSS grows by more than M MB per 10 minutes of data over the
# second half of the run (default 1.0, the issue-11 limit; the verdict is printed either way).
# Output: WORK/rss.csv (wall_s, data_s, rss_kb), WORK/time.txt, WORK/run/ (msvio's outputs,
# replaced when WORK is reused).
set -euo pipefail

duration=600
dataset=""
work=""
interval=5
keep=0
msvio=""
config=""
realtime=""
png_level=""
max_growth=1.0
camera_scale=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --dataset) dataset="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --interval) interval="$2"; shift 2 ;;
    --keep) keep=1; shift ;;
    --msvio) msvio="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --realtime) realtime="--realtime"; shift ;;
    --png-compression) png_level="$2"; shift 2 ;;
    --max-growth) max_growth="$2"; shift 2 ;;
    --camera-scale) camera_scale="$2"; shift 2 ;;
    -h|--help) sed -n '2,29p' "$0"; exit 0 ;;
    *) echo "soak.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

root="$(cd "$(dirname "$0")/.." && pwd)"
msvio="${msvio:-$root/build/bin/msvio}"
config="${config:-$root/config/sim_rig.yaml}"
work="${work:-$(mktemp -d /tmp/msvio_soak.XXXXXX)}"
mkdir -p "$work"
[[ -x "$msvio" ]] || { echo "soak.sh: no msvio binary at $msvio (build it, or pass --msvio)" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "soak.sh: /usr/bin/time is missing (Debian package 'time')" >&2; exit 2; }

simulated=0
if [[ -z "$dataset" ]]; then
  dataset="$work/dataset"
  simulated=1
  echo "soak: simulating ${duration} s (cam0 only) into $dataset ..."
  need_kb=$(awk -v d="$duration" -v l="${png_level:-0}" -v s="$camera_scale" \
    'BEGIN { printf "%d", d * 20 * (l > 0 ? 220 : 370) * s * s }')
  free_kb=$(df -Pk "$work" | awk 'NR == 2 { print $4 }')
  if ((free_kb < need_kb)); then
    echo "soak.sh: ${duration} s of images need ~$((need_kb / 1000000)) GB, $work has $((free_kb / 1000000)) GB free" >&2
    exit 2
  fi
  rm -rf "$dataset"
  scenario="$root/scenarios/euroc_room.yaml"
  if [[ "$camera_scale" != 1 ]]; then
    # A variant of the scenario with cam0's size and intrinsics scaled (pixel centres kept:
    # c' = (c + 0.5) s - 0.5); the defaults are EuRoC cam0's (sim/scenario.h).
    scenario="$work/euroc_room_scaled.yaml"
    python3 - "$root/scenarios/euroc_room.yaml" "$scenario" "$camera_scale" <<'EOF'
import sys
src, dst, s = sys.argv[1], sys.argv[2], float(sys.argv[3])
if not 0.1 <= s <= 1.0:
    sys.exit(f"soak.sh: --camera-scale {s:g} must be in [0.1, 1]")
w, h = round(752 * s), round(480 * s)
fx, fy, cx, cy = 458.654 * s, 457.296 * s, (367.215 + 0.5) * s - 0.5, (248.375 + 0.5) * s - 0.5
lines = open(src).read().split("\n")
i = lines.index("  - name: cam0")  # fails loudly if the scenario's layout changed
lines[i + 1:i + 1] = [f"    width: {w}", f"    height: {h}", f"    fx: {fx!r}", f"    fy: {fy!r}", f"    cx: {cx!r}",
                      f"    cy: {cy!r}"]
open(dst, "w").write("\n".join(lines))
print(f"soak: cam0 scaled by {s:g}: {w}x{h}, fx {fx:.3f} fy {fy:.3f} cx {cx:.3f} cy {cy:.3f}")
EOF
  fi
  "$msvio" sim --scenario "$scenario" --duration "$duration" --cameras 1 --no-landmarks \
    ${png_level:+--png-compression "$png_level"} --out "$dataset" >/dev/null
fi
cleanup() { if [[ $simulated == 1 && $keep == 0 ]]; then rm -rf "$dataset"; fi; }
trap cleanup EXIT

image_bytes=$(du -sb "$dataset/mav0/cam0/data" | cut -f1)
data_s=$(awk -F, 'NR > 1 && $1 !~ /^#/ { if (!t0) t0 = $1; t1 = $1 } END { printf "%.3f", (t1 - t0) * 1e-9 }' \
  "$dataset/mav0/imu0/data.csv")
echo "soak: $data_s s of data, $((image_bytes / 1000000)) MB of cam0 images; running msvio run $realtime ..."

rss_csv="$work/rss.csv"
echo "wall_s,data_s,rss_kb" >"$rss_csv"
/usr/bin/time -v "$msvio" run --dataset "$dataset" --config "$config" --out "$work/run" --force --quiet $realtime \
  2>"$work/time.txt" &
time_pid=$!
pid=""
for _ in $(seq 100); do
  pid=$(pgrep -P "$time_pid" || true)
  [[ -n "$pid" ]] && break
  sleep 0.05
done
[[ -n "$pid" ]] || { echo "soak.sh: msvio did not start" >&2; wait "$time_pid"; exit 1; }
t_start=$(date +%s.%N)
while kill -0 "$pid" 2>/dev/null; do
  rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status" 2>/dev/null || true)
  rchar=$(awk '/^rchar:/ { print $2 }' "/proc/$pid/io" 2>/dev/null || true)
  [[ -z "$rss" || -z "$rchar" ]] && break
  now=$(date +%s.%N)
  awk -v w="$now" -v w0="$t_start" -v r="$rchar" -v b="$image_bytes" -v d="$data_s" -v k="$rss" \
    'BEGIN { f = r / b; if (f > 1) f = 1; printf "%.1f,%.1f,%d\n", w - w0, f * d, k }' >>"$rss_csv"
  sleep "$interval"
done
rc=0
wait "$time_pid" || rc=$?
[[ $rc == 0 ]] || { echo "soak.sh: msvio run failed (exit $rc), see $work/time.txt" >&2; exit 1; }

peak_kb=$(awk -F: '/Maximum resident set size/ { gsub(/ /, "", $2); print $2 }' "$work/time.txt")
wall=$(awk '/Elapsed \(wall clock\)/ { print $NF }' "$work/time.txt")
growth_rc=0
python3 - "$rss_csv" "$work/run/summary.json" "$peak_kb" "$wall" "$max_growth" <<'EOF' || growth_rc=$?
import csv, json, sys
rows = [(float(r["wall_s"]), float(r["data_s"]), int(r["rss_kb"])) for r in csv.DictReader(open(sys.argv[1]))]
summary = json.load(open(sys.argv[2]))
peak_mb, wall = int(sys.argv[3]) / 1024, sys.argv[4]
data_s = summary["dataset_duration_s"]
def at(t):  # the sample nearest to data time t
    return min(rows, key=lambda r: abs(r[1] - t))
print("soak: RSS by data time (sampled every few seconds of wall time):")
for minute in (1, 2, 5, 8, 10, 20, 30, 60):
    if minute * 60 <= data_s + 1:
        w, d, k = at(minute * 60)
        print(f"  data {d / 60:5.2f} min (wall {w:6.1f} s): RSS {k / 1024:7.1f} MB")
# Growth: least squares over the second half of the run (after start-up and the first window).
half = [r for r in rows if r[1] >= data_s / 2]
growth_ok = True
if len(half) >= 3:
    n = len(half); mx = sum(r[1] for r in half) / n; my = sum(r[2] for r in half) / n
    sxx = sum((r[1] - mx) ** 2 for r in half)
    slope = sum((r[1] - mx) * (r[2] - my) for r in half) / sxx if sxx > 0 else 0.0
    per10 = slope * 600 / 1024
    limit = float(sys.argv[5])
    print(f"  growth over the second half: {slope * 60 / 1024:.2f} MB per minute of data = {per10:.2f} MB per 10 min "
          f"({'within' if per10 <= limit else 'ABOVE'} the {limit:g} MB per 10 min limit)")
    growth_ok = per10 <= limit
first = [r[2] for r in rows if 60 <= r[1] <= 120]  # the second minute: after start-up
last = [r[2] for r in rows if r[1] >= data_s - 60]
if first and last and data_s >= 180:
    print(f"  mean RSS in data minute 2: {sum(first) / len(first) / 1024:.1f} MB, in the last minute: "
          f"{sum(last) / len(last) / 1024:.1f} MB")
print(f"  peak RSS {peak_mb:.1f} MB; wall {wall} (msvio: {summary['wall_time_s']:.1f} s for {data_s:.1f} s of data, "
      f"{summary['real_time_factor']:.2f}x real time); keyframes {summary['keyframes_published']}, "
      f"resets {summary['resets']}, final status {summary['final_status']}")
sys.exit(0 if growth_ok else 3)
EOF
echo "soak: samples in $rss_csv"
[[ $growth_rc == 0 ]] || exit 1
