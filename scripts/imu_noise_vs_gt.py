#!/usr/bin/python3
"""In-flight IMU noise from preintegrated deltas against a ground-truth trajectory.

A datasheet (or a static Allan-variance run) gives the noise of an IMU at rest. On a flying
multirotor the same IMU also sees rotor vibration, and the trajectory the images follow (a motion-
capture reconstruction) disagrees with the IMU at low frequencies; the estimator must weight the IMU
by the errors it will really see. This script measures them the way the estimator uses the IMU:

  for intervals [t, t+T] of the moving part of the flight, preintegrate the gyro and accelerometer
  with the ground truth's biases (thesis 3.2.2, first-order Euler as in the estimator) and compare
  the rotation and velocity deltas with the ground truth's:
      e_R = Log(ΔR_imuᵀ R_aᵀ R_b),   e_v = R_aᵀ (v_b − v_a − g T) − Δv_imu
  per axis, for T = 0.1 ... 4 s. A white noise of density σ_w plus a bias random walk σ_rw predict
      E[e²](T) = σ_w² T + σ_rw² T³ / 3        (per axis; the usual two-term Allan model)
  and both are fitted to the measured variances by non-negative least squares. The printed values
  are the estimator's imu keys (acc_noise_density, acc_random_walk, gyro_noise_density,
  gyro_random_walk). docs/backend.md, "IMU noise on a real vehicle", has the measurement on EuRoC.

Input: EuRoC/ASL imu0 data.csv and a ground truth with the EuRoC state_groundtruth_estimate0 column
order (t ns, p, q wxyz, v, b_w, b_a). Needs python3-numpy and python3-scipy.

  scripts/imu_noise_vs_gt.py --imu IMU.csv --gt GT.csv [--start-after 6] [--time-offset-ms 0]
"""
import argparse
import sys

import numpy as np
from scipy.optimize import nnls
from scipy.spatial.transform import Rotation, Slerp

from gt_csv import load_csv



def preintegrate(t, gyro, acc, i0, i1, b_w, b_a):
    """Rotation and velocity deltas over samples i0..i1 (thesis 3.2.2, Euler steps)."""
    dR = np.eye(3)
    dv = np.zeros(3)
    for k in range(i0, i1):
        dt = t[k + 1] - t[k]
        dv += dR @ (acc[k] - b_a) * dt
        dR = dR @ Rotation.from_rotvec((gyro[k] - b_w) * dt).as_matrix()
    return dR, dv


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--imu", required=True, help="EuRoC imu0/data.csv")
    ap.add_argument("--gt", required=True, help="ground truth CSV: t ns, p, q wxyz, v, b_w, b_a")
    ap.add_argument("--start-after", type=float, default=6.0,
                    help="[s] skip this much of the ground truth's start (the vehicle at rest)")
    ap.add_argument("--time-offset-ms", type=float, default=0.0, help="[ms] added to the IMU stamps")
    ap.add_argument("--gravity", type=float, default=9.81, help="[m/s^2] |g|")
    ap.add_argument("--intervals", default="0.1,0.25,0.5,1,2,4", help="[s] interval lengths T")
    args = ap.parse_args()

    gt = load_csv(args.gt, 17, "imu_noise_vs_gt")
    imu = load_csv(args.imu, 7, "imu_noise_vs_gt")
    tg = gt[:, 0] * 1e-9
    ti = (imu[:, 0] + args.time_offset_ms * 1e6) * 1e-9
    slerp = Slerp(tg, Rotation.from_quat(gt[:, [5, 6, 7, 4]]))
    g_w = np.array([0.0, 0.0, -args.gravity])
    col = lambda t, c: np.array([np.interp(t, tg, gt[:, j]) for j in c])  # noqa: E731

    intervals = [float(x) for x in args.intervals.split(",")]
    rows = []
    scale_rows = []  # (motion part of the ground truth's delta, IMU velocity-delta error) at T = 1 s
    print(f"{'T [s]':>6} {'n':>4}  rotation error RMS per axis [rad]        velocity error RMS per axis [m/s]")
    for T in intervals:
        e_r, e_v = [], []
        for t0 in np.arange(tg[0] + args.start_after, tg[-1] - T - 0.05, max(T, 0.25)):
            i0, i1 = np.searchsorted(ti, t0), np.searchsorted(ti, t0 + T)
            if i1 >= len(ti) or ti[i0] < tg[0] or ti[i1] > tg[-1]:
                continue
            a, b = ti[i0], ti[i1]
            dR, dv = preintegrate(ti, imu[:, 1:4], imu[:, 4:7], i0, i1, col(a, (11, 12, 13)), col(a, (14, 15, 16)))
            R_a, R_b = slerp(a).as_matrix(), slerp(b).as_matrix()
            e_r.append(Rotation.from_matrix(dR.T @ R_a.T @ R_b).as_rotvec())
            e_v.append(R_a.T @ (col(b, (8, 9, 10)) - col(a, (8, 9, 10)) - g_w * (b - a)) - dv)
            if T == 1.0:
                scale_rows.append((R_a.T @ (col(b, (8, 9, 10)) - col(a, (8, 9, 10))), -R_a.T @ g_w * (b - a), e_v[-1]))
        if len(e_r) < 3:
            sys.exit(f"imu_noise_vs_gt: too few intervals of {T} s in the ground truth's moving part")
        e_r, e_v = np.array(e_r), np.array(e_v)
        # Remove the mean (a constant ground-truth bias error is not noise), then per-axis RMS.
        var_r = ((e_r - e_r.mean(0)) ** 2).mean(0)
        var_v = ((e_v - e_v.mean(0)) ** 2).mean(0)
        rows.append((T, var_r.mean(), var_v.mean(), e_v.mean(0) / T))
        print(f"{T:6.2f} {len(e_r):4d}  {np.sqrt(var_r)}  {np.sqrt(var_v)}")

    A = np.array([[T, T ** 3 / 3.0] for T, *_ in rows])
    # Relative least squares (each interval weighted by 1/variance) so short intervals count.
    fits = {}
    for name, k in (("gyro", 1), ("acc", 2)):
        y = np.array([r[k] for r in rows])
        q, _ = nnls(A / y[:, None], np.ones_like(y))
        fits[name] = np.sqrt(q)
    print("\nfit E[e^2](T) = sigma_w^2 T + sigma_rw^2 T^3/3 (per axis):")
    print(f"  gyro_noise_density: {fits['gyro'][0]:.3g}   # [rad/s/sqrt(Hz)]")
    print(f"  gyro_random_walk:   {fits['gyro'][1]:.3g}   # [rad/s^2/sqrt(Hz)]")
    print(f"  acc_noise_density:  {fits['acc'][0]:.3g}   # [m/s^2/sqrt(Hz)]")
    print(f"  acc_random_walk:    {fits['acc'][1]:.3g}   # [m/s^3/sqrt(Hz)]")
    print(f"mean velocity error / T (ground-truth accelerometer bias error) [m/s^2]: {rows[-1][3]}")
    if scale_rows:
        # A scale error of the accelerometer against the trajectory makes the 1 s velocity-delta error
        # proportional to the delta: fit e = k_motion * motion + k_gravity * gravity part + c per axis.
        # A true accelerometer scale factor scales both parts alike; a larger motion coefficient
        # means the trajectory's motion itself is larger than the IMU's (its scale, or a lever arm).
        mot = np.array([r[0] for r in scale_rows])
        grav = np.array([r[1] for r in scale_rows])
        err = np.array([r[2] for r in scale_rows])
        print("velocity-delta error vs the delta (T = 1 s), per IMU axis: k_motion, k_gravity [-]")
        for i, axis in enumerate("xyz"):
            A = np.stack([mot[:, i], grav[:, i], np.ones(len(mot))], 1)
            c = np.linalg.lstsq(A, err[:, i], rcond=None)[0]
            print(f"  {axis}: {c[0]:+.4f} {c[1]:+.4f}")


if __name__ == "__main__":
    main()
