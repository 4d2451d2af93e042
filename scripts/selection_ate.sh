#!/usr/bin/env bash
# ATE versus trail budget for each trail-selection strategy (issue 15, thesis Ch. 6): renders a
# scenario (master camera only) for several seeds, runs the estimator with
# estimator.window.max_features = budget and estimator.window.selection.strategy = strategy, and
# prints a Markdown table of the keyframe ATE (4-DOF alignment, H.3.2; mean over seeds, worst in
# parentheses), resets, and the mean optimize time per keyframe (selection included) [ms].
#
#   scripts/selection_ate.sh [--seeds "1 2 3"] [--duration 20] [--budgets "20 40 80 150"]
#       [--strategies "longest information_gain even_split random"] [--scenario scenarios/euroc_room.yaml]
#       [--extra FILE.yaml] [--out selection_ate] [--msvio build/bin/msvio]
#
# --extra is a YAML file merged under estimator.window.selection (e.g. horizon_keyframes: 5).
# A seed's dataset is rendered once (OUT/seedN) and reused while its stamp matches.
set -euo pipefail

seeds="1 2 3"
duration=20
budgets="20 40 80 150"
strategies="longest information_gain even_split random"
scenario=scenarios/euroc_room.yaml
extra=""
out=selection_ate
msvio=build/bin/msvio
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --budgets) budgets="$2"; shift 2 ;;
    --strategies) strategies="$2"; shift 2 ;;
    --scenario) scenario="$2"; shift 2 ;;
    --extra) extra="$2"; shift 2 ;;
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
    "$msvio" sim --scenario "$scenario" --out "$out/seed$s" --seed "$s" --duration "$duration" --cameras 1 \
      --no-landmarks > /dev/null
    echo "$stamp" > "$out/seed$s/dataset.stamp"
  fi
done
printf '| strategy | budget |'
for s in $seeds; do printf ' seed %s ATE [m] |' "$s"; done
printf ' mean ATE [m] | resets | optimize [ms] |\n|---|---|'
for s in $seeds; do printf -- '---|'; done
printf -- '---|---|---|\n'
for strategy in $strategies; do
  for b in $budgets; do
    cfg="$out/cfg_${strategy}_$b.yaml"
    {
      echo "estimator:"
      echo "  window:"
      echo "    max_features: $b"
      echo "    selection:"
      echo "      strategy: $strategy"
      [[ -n "$extra" ]] && sed 's/^/      /' "$extra"
    } > "$cfg"
    row="| $strategy | $b |"
    sum=0; resets=0; opt=0
    for s in $seeds; do
      run="$out/run_${strategy}_${b}_seed$s"
      rm -rf "$run" "$run.eval.json"
      ate=nan
      if "$msvio" run --quiet --dataset "$out/seed$s" --config "$cfg" --out "$run" > "$run.log" 2>&1 &&
         "$msvio" eval --est "$run/trajectory_keyframes.tum" --gt "$out/seed$s" --json "$run.eval.json" --no-series \
           > /dev/null 2>&1; then
        ate=$(python3 -c "import json,sys; print('%.4f' % json.load(open(sys.argv[1]))['ate']['position_m']['rmse'])" \
                "$run.eval.json")
      fi
      r=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['resets'])" "$run/summary.json" 2>/dev/null || echo 0)
      o=$(awk -F, 'NR > 1 && $6 > 0 { s += $3; n++ } END { printf "%.2f", n ? s / n : 0 }' "$run/timing.csv" 2>/dev/null || echo 0)
      row="$row $ate |"
      sum=$(python3 -c "print($sum + float('$ate'))")
      resets=$((resets + r))
      opt=$(python3 -c "print($opt + $o)")
    done
    n=$(echo $seeds | wc -w)
    printf '%s %.4f | %d | %.2f |\n' "$row" "$(python3 -c "print($sum / $n)")" "$resets" "$(python3 -c "print($opt / $n)")"
  done
done
