#!/usr/bin/env bash
# Master camera only versus both cameras (issue 13, thesis Ch. 5): renders a two-camera scenario
# for several seeds, runs the estimator with config/sim_rig_multicamera.yaml and
# estimator.multicamera.mode / interpolation per configuration, and prints a Markdown table of the
# keyframe ATE (4-DOF alignment, H.3.2) per seed, the mean, the resets, the mean optimize time
# per keyframe [ms], the mean trails per optimization of each camera (timing.csv) and the mean
# final drift (the last keyframe's position error after the alignment, `msvio eval`) [m].
#
#   scripts/multicamera_ate.sh [--scenario scenarios/async_rig_forward_down.yaml] [--seeds "6 7 8"]
#       [--duration 20] [--modes "off asynchronous:linear asynchronous:quadratic"]
#       [--strategy even_split] [--solver native] [--interpolation-noise] [--no-derotate] [--out multicamera_ate]
#       [--msvio build/bin/msvio]
#
# --strategy replaces the preset's estimator.window.selection.strategy (longest, even_split, ...);
# --solver sets estimator.window.solver (native or ceres; asynchronous:pose, the App. F
# pose interpolation, needs ceres); --interpolation-noise turns estimator.multicamera.interpolation_noise
# on (pseudo-observations weighted by their estimated interpolation error); --no-derotate turns
# estimator.multicamera.derotate off (the thesis' plain trail interpolation, without rotating the
# frames to the keyframe's orientation with the gyro first).
# A mode is off (the master camera only), synchronized, or asynchronous:linear /
# asynchronous:quadratic / asynchronous:pose, optionally followed by @N for master_camera N (default 0): off@1 is the
# downward camera alone, synchronized@1 both cameras with the downward one as the master. A seed's dataset is
# rendered once (OUT/seedN) and reused while its stamp matches.
set -euo pipefail

scenario=scenarios/async_rig_forward_down.yaml
seeds="6 7 8"
duration=20
modes="off asynchronous:linear asynchronous:quadratic"
strategy=even_split
solver=native
noise=false
derotate=true
out=multicamera_ate
msvio=build/bin/msvio
while [[ $# -gt 0 ]]; do
  case "$1" in
    --scenario) scenario="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --modes) modes="$2"; shift 2 ;;
    --strategy) strategy="$2"; shift 2 ;;
    --solver) solver="$2"; shift 2 ;;
    --interpolation-noise) noise=true; shift ;;
    --no-derotate) derotate=false; shift ;;
    --out) out="$2"; shift 2 ;;
    --msvio) msvio="$2"; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
for s in $seeds; do
  stamp="$(sha1sum "$scenario" | cut -c1-40) $s $duration"
  if [[ ! -f "$out/seed$s/dataset.stamp" || "$(cat "$out/seed$s/dataset.stamp")" != "$stamp" ]]; then
    rm -rf "$out/seed$s"
    "$msvio" sim --scenario "$scenario" --out "$out/seed$s" --seed "$s" --duration "$duration" --no-landmarks > /dev/null
    echo "$stamp" > "$out/seed$s/dataset.stamp"
  fi
done
printf '| mode |'
for s in $seeds; do printf ' seed %s ATE [m] |' "$s"; done
printf ' mean ATE [m] | resets | optimize [ms] | trails cam0 / cam1 | final drift [m] |\n|---|'
for s in $seeds; do printf -- '---|'; done
printf -- '---|---|---|---|---|\n'
for m in $modes; do
  spec=${m%%@*}
  master=0
  [[ "$m" == *@* ]] && master=${m#*@}
  mode=${spec%%:*}
  interp=linear
  [[ "$spec" == *:* ]] && interp=${spec#*:}
  tag="${mode}${master}_${interp}_${strategy}_${solver}"
  [[ $noise == true ]] && tag="${tag}_noise"
  [[ $derotate == false ]] && tag="${tag}_plain"
  cfg="$out/cfg_$tag.yaml"
  sed -e "s/^  master_camera: .*/  master_camera: $master/" -e "s/^    mode: .*/    mode: $mode/" -e "s/^    interpolation: .*/    interpolation: $interp\n    interpolation_noise: $noise\n    derotate: $derotate/" \
    -e "s/^      strategy: .*/      strategy: $strategy/" -e "s/^  window:$/  window:\n    solver: $solver/" \
    config/sim_rig_multicamera.yaml > "$cfg"
  row="| $m |"
  sum=0; resets=0; opt=0; c0=0; c1=0; drift=0
  for s in $seeds; do
    run="$out/run_${tag}_seed$s"
    rm -rf "$run" "$run.eval.json"
    ate=nan
    if "$msvio" run --quiet --dataset "$out/seed$s" --config "$cfg" --out "$run" > "$run.log" 2>&1 &&
       "$msvio" eval --est "$run/trajectory_keyframes.tum" --gt "$out/seed$s" --align 4dof --json "$run.eval.json" \
         --no-series > /dev/null 2>&1; then
      ate=$(python3 -c "import json,sys; print('%.4f' % json.load(open(sys.argv[1]))['ate']['position_m']['rmse'])" \
              "$run.eval.json")
      d=$(python3 -c "import json,sys; print('%.4f' % json.load(open(sys.argv[1]))['drift']['final_drift_m'])" \
              "$run.eval.json")
      drift=$(python3 -c "print($drift + $d)")
    fi
    r=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['resets'])" "$run/summary.json" 2>/dev/null || echo 0)
    read -r o a b < <(python3 - "$run/timing.csv" <<'PY' 2>/dev/null || echo "0 0 0"
import sys
rows = [l.strip().split(',') for l in open(sys.argv[1]) if not l.startswith('#')]
rows = [r for r in rows if len(r) >= 9 and int(r[5]) > 0]  # columns: timing.csv header
n = max(len(rows), 1)
per = [[int(x) for x in r[8].split(';')] + [0, 0] for r in rows]
print('%.2f %.1f %.1f' % (sum(float(r[2]) for r in rows) / n, sum(p[0] for p in per) / n, sum(p[1] for p in per) / n))
PY
)
    row="$row $ate |"
    sum=$(python3 -c "print(float('$sum') + float('$ate'))")  # a seed that never initializes: nan, not an abort
    resets=$((resets + r))
    opt=$(python3 -c "print($opt + $o)"); c0=$(python3 -c "print($c0 + $a)"); c1=$(python3 -c "print($c1 + $b)")
  done
  n=$(echo $seeds | wc -w)
  printf '%s %.4f | %d | %.2f | %.0f / %.0f | %.4f |\n' "$row" "$(python3 -c "print(float('$sum') / $n)")" "$resets" \
    "$(python3 -c "print($opt / $n)")" "$(python3 -c "print($c0 / $n)")" "$(python3 -c "print($c1 / $n)")" \
    "$(python3 -c "print($drift / $n)")"
done
