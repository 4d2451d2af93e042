#!/usr/bin/env python3
"""ATE versus compute per strategy (issue 15, thesis Fig. 6.9c) from the runs that
scripts/selection_multicamera_ate.sh left in its output folder (run_STRATEGY_BUDGET_seedN/ and
run_STRATEGY_BUDGET_seedN.eval.json).

For each strategy and budget, over the seeds found: the mean keyframe ATE (4-DOF), the back-end
thread's CPU time per keyframe (summary.json thread_cpu_s.backend / keyframes_published: the
optimization, the selection inside it, marginalization and the IMU bookkeeping of the back-end
thread; thread CPU, so it is much less sensitive to other jobs on a shared machine than wall clock),
the mean `optimize` wall time per optimization (timing.csv, selection included) and the mean trails
per optimization. Prints one Markdown table, strategies in turn, budgets ascending: the curve.

    scripts/selection_curve.py OUT [--strategies "even_split information_gain longest"]
"""
import argparse
import glob
import json
import math
import os
import re
import sys


def mean(v):
    v = [x for x in v if not math.isnan(x)]
    return sum(v) / len(v) if v else math.nan


def run_figures(run):
    ate = math.nan
    try:
        ate = json.load(open(run + '.eval.json'))['ate']['position_m']['rmse']
    except (OSError, KeyError, ValueError):
        pass
    cpu_ms = math.nan
    try:
        s = json.load(open(os.path.join(run, 'summary.json')))
        if s['keyframes_published'] > 0:
            cpu_ms = 1e3 * s['thread_cpu_s']['backend'] / s['keyframes_published']
    except (OSError, KeyError, ValueError):
        pass
    opt, feats = [], []
    try:
        lines = open(os.path.join(run, 'timing.csv')).read().splitlines()
        head = lines[0].lstrip('#').split(',')
        io, ifeat = head.index('optimize [ms]'), head.index('features')
        for line in lines[1:]:
            f = line.split(',')
            if float(f[ifeat]) > 0:
                opt.append(float(f[io]))
                feats.append(float(f[ifeat]))
    except (OSError, ValueError, IndexError):
        pass
    return ate, cpu_ms, mean(opt), mean(feats)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('out')
    ap.add_argument('--strategies', default='even_split information_gain longest')
    a = ap.parse_args()
    runs = {}
    for d in glob.glob(os.path.join(a.out, 'run_*_seed*')):
        if not os.path.isdir(d):
            continue
        m = re.match(r'run_(.+)_(\d+)_seed(\d+)$', os.path.basename(d))
        if m:
            runs.setdefault((m.group(1), int(m.group(2))), []).append(d)
    if not runs:
        sys.exit('no run_STRATEGY_BUDGET_seedN folders in ' + a.out)
    print('| strategy | budget | seeds | mean ATE [m] | back-end CPU per keyframe [ms] | optimize [ms] (wall) '
          '| trails per optimization |')
    print('|---|---|---|---|---|---|---|')
    for strategy in a.strategies.split():
        for budget in sorted(b for (s, b) in runs if s == strategy):
            figs = [run_figures(r) for r in sorted(runs[(strategy, budget)])]
            print('| %s | %d | %d | %.4f | %.2f | %.1f | %.0f |' % (
                strategy, budget, len(figs), mean([f[0] for f in figs]), mean([f[1] for f in figs]),
                mean([f[2] for f in figs]), mean([f[3] for f in figs])))


if __name__ == '__main__':
    main()
