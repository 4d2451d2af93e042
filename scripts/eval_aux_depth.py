#!/usr/bin/env python3
"""Depth-aided against planar-flow auxiliary velocity (thesis 7.5 / Fig. 7.8; docs/aux.md,
"Depth-aided velocity (7.5)"). For each seed: renders the scenario, runs `msvio run` twice on the
same data — estimator.aux.velocity_source planar_flow and depth — with the primary never
declared safe (estimator.aux.fsm.max_velocity_diff_m_s 1e-9), so that the final stream is the
auxiliary estimator's from the first sample to the last; then compares odometry.csv with the
ground truth:

  - velocity RMS error in flight (ground-truth height more than 5 cm above its start): the
    body-frame velocity R_wb^T v of each (independent of the frames' yaw), per axis and norm;
  - the final position error: the output aligned onto the ground truth at its first row (4-DOF:
    yaw and translation), the distance at the last row (after the landing).

  scripts/eval_aux_depth.py --scenario scenarios/takeoff_uneven_floor_depth.yaml \
      [--cameras cam0] [--seeds 1 2 3 4 5] [--out /work/exp/aux13/depth] [--no-range] [--keep]

--no-range: also a run without the rangefinder (depth only; estimator.aux.mode on).
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys

import yaml


def run(cmd):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        sys.exit("failed (%d): %s\n%s" % (r.returncode, " ".join(cmd), r.stdout[-3000:]))
    return r.stdout


def quat_to_R(qw, qx, qy, qz):
    return [[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
            [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
            [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]]


def rt_v(R, v):  # R^T v
    return [sum(R[i][j] * v[i] for i in range(3)) for j in range(3)]


def yaw_of(R):
    return math.atan2(R[1][0], R[0][0])


def evaluate(run_dir, gt):
    rows = []
    for line in open(os.path.join(run_dir, "odometry.csv")):
        if line.startswith("#"):
            continue
        v = line.strip().split(",")
        rows.append((int(v[0]), [float(x) for x in v[1:4]], [float(x) for x in v[4:8]], [float(x) for x in v[8:11]],
                     v[11], v[12]))
    z0 = gt[min(gt)][0][2]
    se = [0.0, 0.0, 0.0]
    n = 0
    for t, p, q, v, src, st in rows:
        if t not in gt:
            continue
        gp, gq, gv = gt[t]
        if gp[2] - z0 < 0.05:
            continue
        Rg = quat_to_R(*gq)
        Re = quat_to_R(q[3], q[0], q[1], q[2])
        eb = [a - b for a, b in zip(rt_v(Re, v), rt_v(Rg, gv))]
        for i in range(3):
            se[i] += eb[i] * eb[i]
        n += 1
    rms = [math.sqrt(s / max(n, 1)) for s in se]
    # Final position: 4-DOF alignment at the first row.
    t0, p0, q0 = rows[0][0], rows[0][1], rows[0][2]
    t1, p1 = rows[-1][0], rows[-1][1]
    gp0, gq0, _ = gt[t0]
    gp1 = gt[t1][0]
    dyaw = yaw_of(quat_to_R(*gq0)) - yaw_of(quat_to_R(q0[3], q0[0], q0[1], q0[2]))
    c, s = math.cos(dyaw), math.sin(dyaw)
    d = [p1[i] - p0[i] for i in range(3)]
    d = [c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]]
    final = math.sqrt(sum((gp0[i] + d[i] - gp1[i]) ** 2 for i in range(3)))
    states = set(r[5] for r in rows)
    return rms, math.sqrt(sum(x * x for x in rms)), final, n, states


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--cameras", nargs="+", default=["cam0"])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--out", default="/work/exp/aux13/depth")
    ap.add_argument("--msvio", default="build/bin/msvio")
    ap.add_argument("--no-range", action="store_true")
    ap.add_argument("--keep", action="store_true", help="keep the rendered datasets")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    variants = [("planar_flow", True), ("depth", True)] + ([("depth", False)] if a.no_range else [])
    cfgs = {}
    for src, rng in variants:
        cfg = yaml.safe_load(open("config/sim_rig.yaml"))
        cfg["dataset"].update({"cameras": a.cameras, "use_depth": True, "use_range": rng})
        # the auxiliary estimator published throughout: the primary is never safe
        cfg["estimator"]["aux"] = {"mode": "on", "velocity_source": src, "fsm": {"max_velocity_diff_m_s": 1e-9}}
        name = "%s_%s" % (src, "range" if rng else "norange")
        cfgs[name] = os.path.join(a.out, name + ".yaml")
        yaml.safe_dump(cfg, open(cfgs[name], "w"))
    results = {k: [] for k in cfgs}
    for seed in a.seeds:
        d = os.path.join(a.out, "seed%d" % seed)
        run([a.msvio, "sim", "--scenario", a.scenario, "--out", d + "/data", "--seed", str(seed), "--no-landmarks",
             "--png-compression", "1"])
        gt = {}
        for line in open(d + "/data/mav0/state_groundtruth_estimate0/data.csv"):
            if line.startswith("#"):
                continue
            v = [float(x) for x in line.strip().split(",")]
            gt[int(v[0])] = (v[1:4], v[4:8], v[8:11])
        for name, cfg in cfgs.items():
            rd = os.path.join(d, name)
            run([a.msvio, "run", "--dataset", d + "/data", "--config", cfg, "--out", rd, "--force", "--quiet"])
            rms, norm, final, n, states = evaluate(rd, gt)
            summ = json.load(open(os.path.join(rd, "summary.json")))
            dv = summ.get("aux", {}).get("depth_velocity", {})
            results[name].append((seed, rms, norm, final, n, dv))
            print("seed %d %s: velocity RMS [%.4f %.4f %.4f] |%.4f| m/s over %d rows, final position error %.4f m, "
                  "states %s, depth velocity %s" % (seed, name, rms[0], rms[1], rms[2], norm, n, final, sorted(states),
                                                    dv), flush=True)
        if not a.keep:
            shutil.rmtree(d + "/data")
    print()
    print("| seed | " + " | ".join("%s: velocity RMS x/y/z, norm [m/s] | final position [m]" % k for k in cfgs) + " |")
    print("|---|" + "---|---|" * len(cfgs))
    for i, seed in enumerate(a.seeds):
        cells = []
        for k in cfgs:
            _, rms, norm, final, _, _ = results[k][i]
            cells.append("%.4f / %.4f / %.4f, %.4f | %.4f" % (rms[0], rms[1], rms[2], norm, final))
        print("| %d | %s |" % (seed, " | ".join(cells)))


if __name__ == "__main__":
    main()
