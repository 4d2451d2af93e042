#!/usr/bin/env bash
# Accuracy and covariance honesty with realistic IMU and calibration errors (issue 12): renders
# scenarios/euroc_room_realistic.yaml (biases, bias walk, band-limited vibration, IMU
# scale/misalignment, camera-IMU time offset, 0.5 deg / 1 cm nominal-vs-true extrinsics; see
# docs/sim.md) for several seeds, runs the estimator on each dataset, evaluates the keyframe
# trajectory and prints a Markdown table: ATE position/rotation (4-DOF alignment of the whole run,
# thesis H.3.2), mean NEES of position (3 dof), yaw (1), rotation (3), tilt (2), and of states.csv's
# velocity, accelerometer and gyroscope bias (3 each, diagonal) against the first-pose alignment
# (4dof-initial, H.4-H.6: the published covariance's gauge is the first published state,
# docs/backend.md "Consistency"), and the render and run times.
#
#   scripts/eval_realistic.sh [--seeds "1 2 3 4 5"] [--duration 60] [--out eval_realistic]
#       [--config config/sim_realistic.yaml] [--scenario scenarios/euroc_room_realistic.yaml]
#       [--msvio build/bin/msvio] [--reuse]
#
# --reuse keeps a seed's rendered dataset when it was rendered from the same scenario file
# contents, seed and duration (stamp file OUT/seedN/dataset.stamp): rendering is the expensive
# part, so estimator changes can be re-measured without it. NEES cells outside the issue's
# [0.5, 2] x dof are marked with '*'. Exit code 0 when every seed ran, else 1.
set -euo pipefail

seeds="1 2 3 4 5"
duration=60
out=eval_realistic
msvio=""
config=""
scenario=""
reuse=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --msvio) msvio="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --scenario) scenario="$2"; shift 2 ;;
    --reuse) reuse=1; shift ;;
    -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
    *) echo "eval_realistic.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

root="$(cd "$(dirname "$0")/.." && pwd)"
config="${config:-$root/config/sim_realistic.yaml}"
scenario="${scenario:-$root/scenarios/euroc_room_realistic.yaml}"
if [[ -z "$msvio" ]]; then
  for c in "$root/build/bin/msvio" "$root/build-lead/bin/msvio"; do
    [[ -x "$c" ]] && { msvio="$c"; break; }
  done
fi
[[ -x "$msvio" ]] || { echo "eval_realistic.sh: no msvio binary (build it, or pass --msvio)" >&2; exit 2; }
[[ -f "$config" ]] || { echo "eval_realistic.sh: no config '$config'" >&2; exit 2; }
[[ -f "$scenario" ]] || { echo "eval_realistic.sh: no scenario '$scenario'" >&2; exit 2; }
command -v python3 >/dev/null || { echo "eval_realistic.sh: python3 is needed to read the JSON results" >&2; exit 2; }

now() { date +%s.%N; }
mkdir -p "$out"
failed=0
for s in $seeds; do
  d="$out/seed$s"
  mkdir -p "$d"
  stamp="$(sha256sum <"$scenario" | cut -d' ' -f1) seed $s duration $duration"
  t0=$(now)
  if [[ $reuse -eq 1 && -f "$d/dataset.stamp" && "$(cat "$d/dataset.stamp")" == "$stamp" ]]; then
    echo "seed $s: reusing $d/dataset" >&2
    render_s=reused
  else
    echo "seed $s: rendering ${duration} s ..." >&2
    rm -f "$d/dataset.stamp"
    if ! "$msvio" sim --scenario "$scenario" --seed "$s" --duration "$duration" --out "$d/dataset" --no-landmarks \
        >"$d/sim.log" 2>&1; then
      echo "seed $s: msvio sim failed (see $d/sim.log)" >&2; failed=1; continue
    fi
    echo "$stamp" >"$d/dataset.stamp"
    render_s=$(python3 -c "print(f'{$(now) - $t0:.1f}')")
  fi
  echo "seed $s: running ..." >&2
  t1=$(now)
  if ! "$msvio" run --quiet --config "$config" --dataset "$d/dataset" --out "$d/run" --force 2>"$d/run.log"; then
    echo "seed $s: msvio run failed (see $d/run.log)" >&2; failed=1; continue
  fi
  run_s=$(python3 -c "print(f'{$(now) - $t1:.1f}')")
  if ! "$msvio" eval -q --no-series --align 4dof --est "$d/run/trajectory_keyframes.tum" \
      --gt "$d/dataset" --json "$d/eval.json" 2>"$d/eval.log" ||
     ! "$msvio" eval -q --no-series --align 4dof-initial --est "$d/run/trajectory_keyframes.tum" \
      --cov "$d/run/covariance_keyframes.txt" --states "$d/run/states.csv" --gt "$d/dataset" \
      --json "$d/eval_nees.json" 2>>"$d/eval.log"; then
    echo "seed $s: msvio eval failed (see $d/eval.log)" >&2; failed=1; continue
  fi
  echo "$render_s $run_s" >"$d/times.txt"
done

python3 - "$out" "$duration" "$config" "$scenario" $seeds <<'EOF'
import json, math, os, sys
out, duration, config, scenario, seeds = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5:]
blocks = [("position", 3), ("yaw", 1), ("rotation", 3), ("tilt", 2), ("velocity", 3), ("acc_bias", 3), ("gyro_bias", 3)]
rows = []
for s in seeds:
    p = f"{out}/seed{s}/eval.json"
    if not all(os.path.exists(f) for f in (p, f"{out}/seed{s}/eval_nees.json", f"{out}/seed{s}/times.txt")):
        print(f"seed {s}: no result", file=sys.stderr)
        continue
    e = json.load(open(p))
    en = json.load(open(f"{out}/seed{s}/eval_nees.json"))
    c = en.get("consistency") or {}
    st = en.get("states") or {}
    nees = {b: (c[b]["mean"] if b in c else st[b]["nees_diagonal"] if b in st else None) for b, _ in blocks}
    render, run = open(f"{out}/seed{s}/times.txt").read().split()
    rows.append((s, e["ate"]["position_m"]["rmse"], e["ate"]["rotation_deg"]["rmse"], nees, render, float(run)))
shown = [(b, dof) for b, dof in blocks if any(r[3][b] is not None for r in rows)]
def cell(v, dof):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return f"{v:.2f}" + ("" if 0.5 * dof <= v <= 2 * dof else "*")
print("| seed | ATE pos [m] | ATE rot [deg] | " + " | ".join(f"NEES {b} ({dof})" for b, dof in shown) +
      " | render [s] | run [s] |")
print("|---:|---:|---:|" + "---:|" * len(shown) + "---:|---:|")
for s, pos, rot, nees, render, run in rows:
    print(f"| {s} | {pos:.4f} | {rot:.3f} | " + " | ".join(cell(nees[b], dof) for b, dof in shown) +
          f" | {render} | {run:.1f} |")
if rows:
    n = len(rows)
    def mean(vals):
        vals = [v for v in vals if v is not None]
        return sum(vals) / len(vals) if vals else None
    print(f"| mean | {sum(r[1] for r in rows) / n:.4f} | {sum(r[2] for r in rows) / n:.3f} | " +
          " | ".join(cell(mean([r[3][b] for r in rows]), dof) for b, dof in shown) +
          f" | | {sum(r[5] for r in rows) / n:.1f} |")
print(f"\n{duration:.0f} s flights of {os.path.basename(scenario)}, config {os.path.basename(config)}, "
      f"keyframe trajectory, ATE after 4-DOF alignment, NEES (mean over keyframes) after the first-pose "
      f"alignment (4dof-initial), "
      f"'*' = outside [0.5, 2] x dof")
EOF
exit $failed
