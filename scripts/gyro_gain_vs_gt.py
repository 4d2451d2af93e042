#!/usr/bin/python3
"""Does the gyroscope see the rotation the ground truth has? Gain and axes of the gyro against a
ground-truth attitude.

A hybrid dataset renders its images along a recorded trajectory and pairs them with a real IMU; an
estimator can only be as consistent as that trajectory is with the IMU. This fits

    ω_imu(t) = M ω_gt(t) + b_ω

by least squares over the whole flight, with ω_gt the ground truth's body rate (central
difference of its attitude over ±h) and ω_imu the gyro averaged over the same ±h (so both are the
same linear filter of the true rate). M = U S Vᵀ: the rotation U Vᵀ between the two frames, and the
gains S along the ground truth's body axes V. On data where the trajectory and the IMU agree the
gains are the IMU's scale errors (the realistic-error simulator: 0.997–1.003 with its 0.3 % scale
errors); docs/backend.md, "A real IMU", has the hybrid real-IMU flight.

Input: EuRoC/ASL imu0 data.csv and a ground truth with the EuRoC state_groundtruth_estimate0 column
order (t ns, p, q wxyz, ...). Needs python3-numpy and python3-scipy.

  scripts/gyro_gain_vs_gt.py --imu IMU.csv --gt GT.csv [--half-window 0.05] [--time-offset-ms 0]
"""
import argparse
import sys

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from gt_csv import load_csv



def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--imu", required=True, help="imu0/data.csv (t ns, gyro xyz, acc xyz)")
    ap.add_argument("--gt", required=True, help="ground truth CSV (t ns, p xyz, q wxyz, ...)")
    ap.add_argument("--half-window", type=float, default=0.05, help="h [s] of the ±h rate filter")
    ap.add_argument("--time-offset-ms", type=float, default=0.0, help="added to the IMU stamps [ms]")
    a = ap.parse_args()
    if not a.half_window > 0:
        sys.exit("gyro_gain_vs_gt: --half-window must be > 0")
    imu = load_csv(a.imu, 7, "gyro_gain_vs_gt", min_rows=10)
    gt = load_csv(a.gt, 8, "gyro_gain_vs_gt", min_rows=10)
    h = a.half_window
    t_imu = imu[:, 0] * 1e-9 + a.time_offset_ms * 1e-3
    t_gt = gt[:, 0] * 1e-9
    inside = (t_imu - h > t_gt[0]) & (t_imu + h < t_gt[-1])
    if inside.sum() < 100:
        sys.exit("gyro_gain_vs_gt: the IMU and the ground truth overlap by fewer than 100 samples")
    attitude = Slerp(t_gt, Rotation.from_quat(gt[:, [5, 6, 7, 4]]))
    t = t_imu[inside]
    w_gt = (attitude(t - h).inv() * attitude(t + h)).as_rotvec() / (2 * h)
    # The gyro through the same filter: the mean rate over [t - h, t + h] (box of the sample period).
    dt = np.median(np.diff(t_imu))
    n = max(1, int(round(h / dt)))
    box = np.ones(2 * n + 1) / (2 * n + 1)
    w_imu = np.stack([np.convolve(imu[:, 1 + k], box, mode="same") for k in range(3)], 1)[inside]
    A = np.concatenate([w_gt, np.ones((len(t), 1))], 1)
    X, *_ = np.linalg.lstsq(A, w_imu, rcond=None)
    M, b_w = X[:3].T, X[3]
    U, S, Vt = np.linalg.svd(M)
    R = U @ Vt
    resid = w_imu - A @ X
    print(f"samples {len(t)}, rate filter ±{h * 1e3:.0f} ms, IMU time offset {a.time_offset_ms:+.1f} ms")
    print(f"rotation ground-truth body -> gyro: {np.degrees(Rotation.from_matrix(R).as_rotvec()).round(3)} deg")
    print(f"gyro bias: {b_w.round(4)} rad/s; residual RMS per axis {resid.std(0).round(4)} rad/s")
    for k in range(3):
        print(f"gain {S[k]:.4f} along ground-truth body axis {Vt[k].round(3)}")


if __name__ == "__main__":
    main()
