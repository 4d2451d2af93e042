#!/usr/bin/env bash
# Simulates the EuRoC-like room flight (scenarios/euroc_room.yaml, cam0 only) for several seeds,
# runs the monocular estimator on each rendered dataset (config/sim_rig.yaml), evaluates the
# keyframe trajectory (4-DOF alignment, thesis H.3.2) and prints a Markdown table.
#
#   scripts/eval_seeds.sh [--seeds "1 2 3 4 5"] [--duration 60] [--out eval_seeds] [--msvio build/bin/msvio]
#
# Each seed changes the textures, the clutter and the IMU noise. Per seed: RMSE ATE (position,
# rotation), when the first state was published relative to the onset of motion (the room
# flight moves from t = 0), resets, tracking segments and the real-time factor of the run.
# Exit code 1 if a seed misses the issue's targets (ATE <= 0.10 m and <= 1.5 deg, initialized
# within 3 s); the table is printed either way.
set -euo pipefail

seeds="1 2 3 4 5"
duration=60
out=eval_seeds
msvio=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --msvio) msvio="$2"; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "eval_seeds.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

root="$(cd "$(dirname "$0")/.." && pwd)"
if [[ -z "$msvio" ]]; then
  for c in "$root/build/bin/msvio" "$root/build-lead/bin/msvio"; do
    [[ -x "$c" ]] && { msvio="$c"; break; }
  done
fi
[[ -x "$msvio" ]] || { echo "eval_seeds.sh: no msvio binary (build it, or pass --msvio)" >&2; exit 2; }
command -v python3 >/dev/null || { echo "eval_seeds.sh: python3 is needed to read the JSON results" >&2; exit 2; }

mkdir -p "$out"
# The monocular estimator reads cam0 only: leave the right camera out of the scenario so that
# it is not rendered (half the simulation time).
scenario="$out/euroc_room_mono.yaml"
awk '/^  - name: cam1/{skip=1; next} skip && /^[a-z]/{skip=0} !skip' "$root/scenarios/euroc_room.yaml" >"$scenario"

for s in $seeds; do
  d="$out/seed$s"
  echo "seed $s: simulating ${duration} s ..." >&2
  "$msvio" sim --scenario "$scenario" --seed "$s" --duration "$duration" --out "$d/dataset" --no-landmarks >"$d.sim.log" 2>&1
  echo "seed $s: running ..." >&2
  "$msvio" run --quiet --config "$root/config/sim_rig.yaml" --dataset "$d/dataset" --out "$d/run" --force 2>"$d.run.log"
  "$msvio" eval -q --no-series --align 4dof --est "$d/run/trajectory_keyframes.tum" --gt "$d/dataset" \
    --json "$d/eval.json" 2>"$d.eval.log"
done

python3 - "$out" "$duration" $seeds <<'EOF'
import json, sys
out, duration, seeds = sys.argv[1], float(sys.argv[2]), sys.argv[3:]
rows, ok = [], True
print(f"| seed | ATE pos [m] | ATE rot [deg] | first state after motion onset [s] | resets | segments | keyframes | real-time factor |")
print(f"|---:|---:|---:|---:|---:|---:|---:|---:|")
vals = []
for s in seeds:
    e = json.load(open(f"{out}/seed{s}/eval.json"))
    r = json.load(open(f"{out}/seed{s}/run/summary.json"))
    pos, rot = e["ate"]["position_m"]["rmse"], e["ate"]["rotation_deg"]["rmse"]
    first = r["segments"][0]["t_begin_s"] - 1.0 if r["segments"] else float("nan")  # stamps start at 1 s
    vals.append((pos, rot, first, r["real_time_factor"]))
    good = pos <= 0.10 and rot <= 1.5 and first <= 3.0
    ok &= good
    print(f"| {s} | {pos:.4f} | {rot:.3f} | {first:.2f} | {r['resets']} | {len(r['segments'])} | "
          f"{r['keyframes_published']} | {r['real_time_factor']:.1f}x |" + ("" if good else " **miss**"))
n = len(vals)
mean = [sum(v[i] for v in vals) / n for i in range(4)]
print(f"| mean | {mean[0]:.4f} | {mean[1]:.3f} | {mean[2]:.2f} | | | | {mean[3]:.1f}x |")
print(f"\n{duration:.0f} s flights, config/sim_rig.yaml, 4-DOF alignment; targets: ATE <= 0.10 m and <= 1.5 deg, "
      f"first state within 3 s: {'all met' if ok else 'MISSED'}")
sys.exit(0 if ok else 1)
EOF
