#!/usr/bin/env bash
# Two cameras under one trail budget: ATE versus budget per selection strategy (issue 15, thesis
# 6.4, Fig. 6.9 / Tables 6.1-6.2). Renders a two-camera scenario for several seeds (both cameras),
# runs the estimator with the preset config/sim_rig_multicamera.yaml (multicamera.mode replaced by
# --mode), estimator.window.max_features = budget and estimator.window.selection.strategy =
# strategy, and prints a Markdown table: keyframe ATE per seed (4-DOF alignment, `msvio eval
# --align 4dof`, H.3.2), the mean, the mean relative to even_split at the same budget, resets, the
# mean `optimize` time per optimization from timing.csv (selection included) [ms], and the mean
# trails per optimization of each camera (features_per_camera of timing.csv). With --split T the
# ATE of the keyframes before and from T s (each part aligned on its own) is printed too.
#
#   scripts/selection_multicamera_ate.sh [--scenario scenarios/altitude_yaw_change.yaml]
#       [--seeds "1 2 3 4 5"] [--duration 0 (= the scenario's)] [--budgets "20 40 60 150"]
#       [--strategies "even_split information_gain longest"] [--mode synchronized]
#       [--extra FILE.yaml] [--split SECONDS] [--out selection_multicamera_ate] [--msvio build/bin/msvio]
#
# --extra is a YAML file merged under estimator.window.selection (e.g. horizon_keyframes: 5).
# A seed's dataset is rendered once (OUT/seedN) and reused while its stamp matches; a run whose
# folder already holds an eval of the same configuration and dataset is not repeated: after
# changing the estimator, delete OUT (or the run_STRATEGY_* entries concerned) to run again.
set -euo pipefail

scenario=scenarios/altitude_yaw_change.yaml
seeds="1 2 3 4 5"
duration=0
budgets="20 40 60 150"
strategies="even_split information_gain longest"
mode=synchronized
extra=""
split=""
out=selection_multicamera_ate
msvio=build/bin/msvio
py=/usr/bin/python3
[[ -x "$py" ]] || py=python3
while [[ $# -gt 0 ]]; do
  case "$1" in
    --scenario) scenario="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --budgets) budgets="$2"; shift 2 ;;
    --strategies) strategies="$2"; shift 2 ;;
    --mode) mode="$2"; shift 2 ;;
    --extra) extra="$2"; shift 2 ;;
    --split) split="$2"; shift 2 ;;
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
    dur=()
    [[ "$duration" != 0 ]] && dur=(--duration "$duration")
    "$msvio" sim --scenario "$scenario" --out "$out/seed$s" --seed "$s" "${dur[@]}" --no-landmarks > /dev/null
    echo "$stamp" > "$out/seed$s/dataset.stamp"
  fi
done
nseeds=$(echo $seeds | wc -w)
printf '| strategy | budget |'
for s in $seeds; do printf ' seed %s |' "$s"; done
printf ' mean ATE [m] | / even split | resets | optimize [ms] | trails cam0 / cam1 |'
[[ -n "$split" ]] && printf ' ATE before / from %s s [m] |' "$split"
printf '\n|---|---|'
for s in $seeds; do printf -- '---|'; done
printf -- '---|---|---|---|---|'
[[ -n "$split" ]] && printf -- '---|'
printf '\n'
declare -A even_mean
for b in $budgets; do
  for strategy in $strategies; do
    cfg="$out/cfg_${strategy}_$b.yaml"
    "$py" - "$cfg" "$mode" "$b" "$strategy" "$extra" <<'PY'
import sys, yaml
cfg, mode, budget, strategy, extra = sys.argv[1:6]
c = yaml.safe_load(open('config/sim_rig_multicamera.yaml'))
e = c['estimator']
e['multicamera']['mode'] = mode
e['window']['max_features'] = int(budget)
e['window'].setdefault('selection', {})['strategy'] = strategy
if extra:
    e['window']['selection'].update(yaml.safe_load(open(extra)) or {})
yaml.safe_dump(c, open(cfg, 'w'), sort_keys=False)
PY
    cfgsum=$(cat "$cfg" | sha1sum | cut -c1-40)
    row="| $strategy | $b |"
    stats=()
    for s in $seeds; do
      run="$out/run_${strategy}_${b}_seed$s"
      key="$cfgsum $(cat "$out/seed$s/dataset.stamp")"
      if [[ ! -f "$run.key" || "$(cat "$run.key")" != "$key" || ! -f "$run.eval.json" ]]; then
        rm -rf "$run" "$run.eval.json" "$run.key"
        if "$msvio" run --quiet --dataset "$out/seed$s" --config "$cfg" --out "$run" > "$run.log" 2>&1; then
          "$msvio" eval --est "$run/trajectory_keyframes.tum" --gt "$out/seed$s" --align 4dof --json "$run.eval.json" \
            --no-series > /dev/null 2>&1 || true
        fi
        echo "$key" > "$run.key"
      fi
      stats+=("$run")
    done
    line=$("$py" - "$split" "$msvio" "$out" "${stats[@]}" <<'PY'
import json, math, os, subprocess, sys, tempfile
split, msvio, out, runs = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
ates, resets, opt, cams, parts = [], 0, [], [], []
def part_ate(tum, gt, keep):
    rows = [l for l in open(tum) if not l.startswith('#') and l.strip()]
    sel = [l for l in rows if keep(float(l.split()[0]))]
    if len(sel) < 3:
        return math.nan
    with tempfile.NamedTemporaryFile('w', suffix='.tum', delete=False) as f:
        f.writelines(sel)
    js = f.name + '.json'
    r = subprocess.run([msvio, 'eval', '--est', f.name, '--gt', gt, '--align', '4dof', '--json', js, '--no-series'],
                       capture_output=True)
    v = json.load(open(js))['ate']['position_m']['rmse'] if r.returncode == 0 else math.nan
    os.unlink(f.name)
    if os.path.exists(js):
        os.unlink(js)
    return v
for run in runs:
    try:
        ates.append(json.load(open(run + '.eval.json'))['ate']['position_m']['rmse'])
    except Exception:
        ates.append(math.nan)
    try:
        resets += json.load(open(os.path.join(run, 'summary.json')))['resets']
    except Exception:
        pass
    try:
        lines = open(os.path.join(run, 'timing.csv')).read().splitlines()
        head = lines[0].lstrip('#').split(',')
        io, ifeat, icam = head.index('optimize [ms]'), head.index('features'), head.index('features_per_camera')
        o, c = [], []
        for l in lines[1:]:
            f = l.split(',')
            if float(f[ifeat]) > 0:
                o.append(float(f[io]))
                if f[icam]:
                    v = [float(x) for x in f[icam].split(';')]
                    c.append(v + [0.0] * (2 - len(v)))
        if o:
            opt.append(sum(o) / len(o))
        if c:
            cams.append([sum(x[i] for x in c) / len(c) for i in range(2)])
    except Exception:
        pass
    if split:
        t = float(split)
        seed = run.rsplit('_seed', 1)[1]
        gt = os.path.join(out, 'seed' + seed)
        tum = os.path.join(run, 'trajectory_keyframes.tum')
        if os.path.exists(tum):
            parts.append((part_ate(tum, gt, lambda x: x < t), part_ate(tum, gt, lambda x: x >= t)))
mean = sum(ates) / len(ates) if ates else math.nan
cells = ' | '.join('%.4f' % a for a in ates)
o = sum(opt) / len(opt) if opt else math.nan
c0 = sum(c[0] for c in cams) / len(cams) if cams else math.nan
c1 = sum(c[1] for c in cams) / len(cams) if cams else math.nan
s = '%s\t%.4f\t%d\t%.1f\t%.0f / %.0f' % (cells, mean, resets, o, c0, c1)
if split:
    a = [p[0] for p in parts]; b = [p[1] for p in parts]
    s += '\t%.4f / %.4f' % (sum(a) / len(a) if a else math.nan, sum(b) / len(b) if b else math.nan)
print(s)
PY
)
    IFS=$'\t' read -r cells mean resets opt trails parts <<< "$line"
    [[ "$strategy" == even_split ]] && even_mean[$b]=$mean
    rel="–"
    if [[ -n "${even_mean[$b]:-}" ]]; then
      rel=$("$py" -c "import sys; print('%.2f' % (float(sys.argv[1]) / float(sys.argv[2])))" "$mean" "${even_mean[$b]}")
    fi
    printf '%s %s | %s | %s | %s | %s | %s |' "$row" "$cells" "$mean" "$rel" "$resets" "$opt" "$trails"
    [[ -n "$split" ]] && printf ' %s |' "$parts"
    printf '\n'
  done
done
