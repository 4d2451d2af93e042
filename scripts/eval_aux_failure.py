#!/usr/bin/env python3
"""The mid-air failure flight (scenarios/failure_forward_down.yaml; issue 14, docs/aux.md) for
several seeds: renders each seed, runs `msvio run` with the forward camera as the primary and the
downward camera and rangefinder for the auxiliary estimator (config/sim_rig.yaml + dataset.cameras
[cam0, cam1] + dataset.use_range: true), and prints a Markdown table per seed:

- the failure detection (the primary's reset) and the switch to the auxiliary source after it, in
  seconds and in the primary's keyframe intervals (its median keyframe spacing before the outage);
- the published position error's growth over the outage: from the moment the forward camera goes
  dark (t_off) to the moment the light returns (t_on), the output's displacement since t_off
  against the ground truth's, turned by the output's yaw offset at t_off (so a constant frame
  offset does not count), largest value and the value at t_on;
- the re-initialization after the light returns, and the steps of every source switch (position /
  yaw against the previous row carried over the sample interval: summary.json);
- ATE (4-DOF) of the final stream (trajectory_imu.tum).

  scripts/eval_aux_failure.py [--seeds 1 2 3 4 5] [--out eval_aux_failure] [--msvio build/bin/msvio]
"""
import argparse
import bisect
import json
import math
import os
import re
import subprocess
import sys

T0_NS = 1_000_000_000  # the simulator's time origin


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


def event_time(events, pattern, after=0.0):
    """Seconds (dataset clock, as in summary.json) of the first event matching pattern after `after`."""
    for e in events:
        t, _, text = e.partition(": ")
        if float(t) > after and re.search(pattern, text):
            return float(t)
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--out", default="eval_aux_failure")
    ap.add_argument("--msvio", default="build/bin/msvio")
    ap.add_argument("--scenario", default="scenarios/failure_forward_down.yaml")
    ap.add_argument("--off", type=float, default=8.0, help="trajectory time the forward camera goes dark [s]")
    ap.add_argument("--on", type=float, default=11.0, help="trajectory time its light returns [s]")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    cfg = os.path.join(a.out, "config.yaml")
    with open("config/sim_rig.yaml") as f:
        text = f.read().replace("use_range: false", "use_range: true").replace("cameras: [cam0]", "cameras: [cam0, cam1]")
    with open(cfg, "w") as f:
        f.write(text)
    off_s, on_s = a.off + T0_NS * 1e-9, a.on + T0_NS * 1e-9  # dataset clock
    print("| seed | detected after dark [s] | switch to aux after detection [ms / keyframe intervals] "
          "| error growth over the outage, max / at light on [m] | re-initialized after light on [s] "
          "| switches | max switch step [mm / deg] | ATE final [m / deg] |")
    print("|---|---|---|---|---|---|---|---|")
    for seed in a.seeds:
        d = os.path.join(a.out, "seed%d" % seed)
        run([a.msvio, "sim", "--scenario", a.scenario, "--out", d + "/data", "--seed", str(seed), "--no-landmarks",
             "--png-compression", "1"])
        run([a.msvio, "run", "--dataset", d + "/data", "--config", cfg, "--out", d + "/run", "--force", "--quiet"])
        s = json.load(open(d + "/run/summary.json"))
        ev = s["events"]
        t_det = event_time(ev, r"^reset: failure detected", off_s)
        t_sw = event_time(ev, r"^odometry source primary -> aux", t_det or off_s)
        t_reinit = event_time(ev, r"-> tracking: initialized", on_s)
        t_back = event_time(ev, r"^odometry source aux -> primary", on_s)
        kf = [float(l.split()[0]) for l in open(d + "/run/trajectory_keyframes.tum") if not l.startswith("#")]
        before = [t for t in kf if t < off_s]
        gaps = sorted(b - a_ for a_, b in zip(before, before[1:]))
        kf_dt = gaps[len(gaps) // 2] if gaps else float("nan")
        rows = [l.strip().split(",") for l in open(d + "/run/odometry.csv") if not l.startswith("#")]
        gt = {}
        for l in open(d + "/data/mav0/state_groundtruth_estimate0/data.csv"):
            if l.startswith("#"):
                continue
            v = l.strip().split(",")
            gt[int(v[0])] = [float(x) for x in v[1:8]]
        t_rows = [int(r[0]) for r in rows]
        i0 = bisect.bisect_left(t_rows, int(round(off_s * 1e9)))
        r0 = rows[i0]
        g0 = gt[t_rows[i0]]
        dyaw = yaw(*[float(x) for x in r0[4:8]]) - yaw(g0[4], g0[5], g0[6], g0[3])
        c, sn = math.cos(dyaw), math.sin(dyaw)
        grow_max, grow_end = 0.0, 0.0
        for r in rows[i0:]:
            t = int(r[0])
            if t > on_s * 1e9:
                break
            g = gt[t]
            dgx, dgy, dgz = g[0] - g0[0], g[1] - g0[1], g[2] - g0[2]
            ex = float(r[1]) - float(r0[1]) - (c * dgx - sn * dgy)
            ey = float(r[2]) - float(r0[2]) - (sn * dgx + c * dgy)
            ez = float(r[3]) - float(r0[3]) - dgz
            e = math.sqrt(ex * ex + ey * ey + ez * ez)
            grow_max = max(grow_max, e)
            grow_end = e
        aux = s["aux"]
        af, rf = ate(a.msvio, d + "/run/trajectory_imu.tum", d + "/data/groundtruth.tum")
        sw_ms = (t_sw - t_det) * 1e3 if t_sw and t_det else float("nan")
        print("| %d | %s | %.0f / %.2f | %.4f / %.4f | %s | %d | %.2e / %.2e | %.4f / %.3f |" % (
            seed, "%.2f" % (t_det - off_s) if t_det else "none", sw_ms, sw_ms * 1e-3 / kf_dt, grow_max, grow_end,
            "%.2f" % (t_reinit - on_s) if t_reinit else "none", aux["source_switches"],
            aux["max_switch_position_step_m"] * 1e3, aux["max_switch_yaw_step_deg"], af, rf))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
