#!/usr/bin/env python3
"""The auxiliary estimator and odometry state machine on scenarios/takeoff_hover_land.yaml for
several seeds (issue 14, docs/aux.md): renders each seed, runs `msvio run` with the rangefinder
read (config/sim_rig.yaml + dataset.use_range: true), and prints a Markdown table per seed:
ATE (4-DOF) of the final stream (trajectory_imu.tum) and of the primary's keyframes, the state
sequence, the source switches and their largest position / yaw step, the output's spread on the
ground before takeoff (from the moment the auxiliary UKF is ready) and in the last 0.5 s, and
the auxiliary rows' largest own step (range / velocity corrections; after the UKF is ready).

  scripts/eval_aux_takeoff.py [--seeds 1 2 3 4 5] [--out eval_aux] [--msvio build/bin/msvio]
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys


def run(cmd):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        sys.exit("failed (%d): %s\n%s" % (r.returncode, " ".join(cmd), r.stdout[-2000:]))
    return r.stdout


def ate(msvio, est, gt):
    out = run([msvio, "eval", "--est", est, "--gt", gt])
    pos = re.search(r"^position \[m\]\s+([\d.]+)", out, re.M)
    rot = re.search(r"^rotation \[deg\]\s+([\d.]+)", out, re.M)
    return float(pos.group(1)), float(rot.group(1))


def yaw(qx, qy, qz, qw):
    return math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--out", default="eval_aux")
    ap.add_argument("--msvio", default="build/bin/msvio")
    ap.add_argument("--ready-after-s", type=float, default=0.25)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    cfg = os.path.join(a.out, "config.yaml")
    with open("config/sim_rig.yaml") as f:
        text = f.read().replace("use_range: false", "use_range: true")
    with open(cfg, "w") as f:
        f.write(text)
    print("| seed | ATE final [m / deg] | ATE primary kf [m / deg] | states | switches | max switch step [mm / deg] "
          "| ground before takeoff [mm / deg] | last 0.5 s [mm] | aux own step max [mm] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for seed in a.seeds:
        d = os.path.join(a.out, "seed%d" % seed)
        run([a.msvio, "sim", "--scenario", "scenarios/takeoff_hover_land.yaml", "--out", d + "/data", "--seed",
             str(seed), "--no-landmarks", "--png-compression", "1"])
        run([a.msvio, "run", "--dataset", d + "/data", "--config", cfg, "--out", d + "/run", "--force", "--quiet"])
        gt = d + "/data/groundtruth.tum"
        af, rf = ate(a.msvio, d + "/run/trajectory_imu.tum", gt)
        ap_, rp = ate(a.msvio, d + "/run/trajectory_keyframes.tum", gt)
        s = json.load(open(d + "/run/summary.json"))
        rows = [l.strip().split(",") for l in open(d + "/run/odometry.csv") if not l.startswith("#")]
        gtp = {}
        for l in open(d + "/data/mav0/state_groundtruth_estimate0/data.csv"):
            if l.startswith("#"):
                continue
            v = l.strip().split(",")
            gtp[int(v[0])] = tuple(float(x) for x in v[1:4])
        states = []
        for r in rows:
            if not states or states[-1] != r[12]:
                states.append(r[12])
        t_ready = int(rows[0][0]) + int(a.ready_after_s * 1e9)
        p0 = gtp[int(rows[0][0])]
        ground = []  # until the ground truth first moves (it lands on the same spot later)
        for r in rows:
            if gtp[int(r[0])] != p0:
                break
            if int(r[0]) >= t_ready:
                ground.append(r)
        first = ground[0] if ground else rows[0]

        def dist(r, q):
            return math.sqrt(sum((float(r[i]) - float(q[i])) ** 2 for i in (1, 2, 3)))
        g_dp = max((dist(r, first) for r in ground), default=float("nan"))
        y0 = yaw(*map(float, first[4:8]))
        g_dy = max((abs(math.remainder(yaw(*map(float, r[4:8])) - y0, 2 * math.pi)) for r in ground), default=0.0)
        t_end = int(rows[-1][0])
        l_dp = max(dist(r, rows[-1]) for r in rows if int(r[0]) >= t_end - 500_000_000)
        own = 0.0
        for p, q in zip(rows, rows[1:]):
            if p[11] != "aux" or q[11] != "aux" or int(p[0]) < t_ready:
                continue  # (the UKF's first 0.25 s converge from one range reading)
            dt = (int(q[0]) - int(p[0])) * 1e-9
            own = max(own, math.sqrt(sum((float(q[i]) - float(p[i]) - float(p[7 + i]) * dt) ** 2 for i in (1, 2, 3))))
        ax = s.get("aux", {})
        print("| %d | %.4f / %.3f | %.4f / %.3f | %s | %d | %.3f / %.5f | %.2f / %.4f | %.2f | %.2f |" %
              (seed, af, rf, ap_, rp, " → ".join(states), ax.get("source_switches", 0),
               ax.get("max_switch_position_step_m", 0) * 1e3, ax.get("max_switch_yaw_step_deg", 0), g_dp * 1e3,
               math.degrees(g_dy), l_dp * 1e3, own * 1e3))


if __name__ == "__main__":
    main()
