#!/usr/bin/python3
"""Where does the attitude error of the first seconds come from? The tilt error of each published
state against the accelerometer-bias error it would absorb.

While the body has not rotated enough, gravity and an accelerometer bias are one measurement: a
bias error δb_a (body) tilts the estimated gravity by δθ ≈ (R δb_a)_horizontal / g. This prints,
at times after the first state, the tilt error of the estimate (world frame, after msvio eval's
alignment and against its levelled reference when it used --level-with-imu), the tilt that the
estimate's own b_a error explains, the heading error and the reported σ_θ. When the two tilt
columns agree the initial attitude error is the bias, unobservable until the body turns.

Input: a `msvio run` folder (states.csv), the JSON of `msvio eval --json` on its keyframes (its
alignment and reference gravity are used) and a ground truth with biases in the EuRoC
state_groundtruth_estimate0 column order (t ns, p, q wxyz, v, b_w, b_a). Needs numpy, scipy.

  scripts/init_tilt_vs_bias.py --run RUN --eval EVAL.json --gt GT.csv [--times 0,0.5,1,2,3,5,10]
"""
import argparse
import json
import sys

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from gt_csv import load_csv


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", required=True, help="msvio run output folder (states.csv)")
    ap.add_argument("--eval", required=True, help="msvio eval --json output for the run's keyframes")
    ap.add_argument("--gt", required=True, help="ground truth with biases (EuRoC state layout)")
    ap.add_argument("--times", default="0,0.25,0.5,1,1.5,2,3,4,5,7,10,20", help="[s] after the first state")
    a = ap.parse_args()
    ev = json.load(open(a.eval))
    A = np.array(ev["alignment"]["rotation"])
    R_level = Rotation.identity()
    if "reference_gravity" in ev:
        d = np.array(ev["reference_gravity"]["gravity"])
        d /= np.linalg.norm(d)
        axis = np.cross(d, [0.0, 0.0, -1.0])
        if np.linalg.norm(axis) > 0:
            R_level = Rotation.from_rotvec(axis / np.linalg.norm(axis) *
                                           np.arctan2(np.linalg.norm(axis), -d[2]))
    tool = "init_tilt_vs_bias.py"
    st = load_csv(f"{a.run}/states.csv", 23, tool)
    gt = load_csv(a.gt, 17, tool)
    t_gt = gt[:, 0] * 1e-9
    R_gt = Slerp(t_gt, R_level * Rotation.from_quat(gt[:, [5, 6, 7, 4]]))
    t = st[:, 0] * 1e-9
    keep = (t >= t_gt[0]) & (t <= t_gt[-1])
    st, t = st[keep], t[keep]
    if len(t) == 0:
        sys.exit("init_tilt_vs_bias.py: no state inside the ground truth")
    b_a_gt = np.column_stack([np.interp(t, t_gt, gt[:, 14 + k]) for k in range(3)])
    R_true = R_gt(t)
    R_est = Rotation.from_matrix(A) * Rotation.from_quat(st[:, [5, 6, 7, 4]])
    e = (R_true * R_est.inv()).as_rotvec()  # world-frame attitude error
    db = R_true.apply(st[:, 14:17] - b_a_gt)  # the bias error in the world
    sigma = np.degrees(st[:, 20:23])
    print("| t [s] | tilt error [deg] | tilt a b_a error explains, \\|(R δb_a)_h\\|/g [deg] | heading error [deg] "
          "| δb_a (body) [m/s²] | σ_θ reported [deg] |")
    print("|---:|---:|---:|---:|---|---|")
    for tt in (float(x) for x in a.times.split(",")):
        i = int(np.searchsorted(t - t[0], tt))
        if i >= len(t):
            break
        print(f"| {t[i] - t[0]:.2f} | {np.degrees(np.hypot(e[i, 0], e[i, 1])):.2f} | "
              f"{np.degrees(np.linalg.norm(db[i, :2]) / 9.81):.2f} | {np.degrees(e[i, 2]):+.2f} | "
              f"{np.array2string(st[i, 14:17] - b_a_gt[i], precision=3)} | {np.array2string(sigma[i], precision=2)} |")


if __name__ == "__main__":
    main()
