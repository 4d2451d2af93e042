#!/usr/bin/python3
"""Which accelerometer bias does an estimator without IMU intrinsics estimate? NEES of states.csv's
b_a against the simulator's bias and against the effective bias its IMU shows.

The simulator's IMU follows a = L_a (â − b_a) (thesis 3.8, 3.11), so â = L_a⁻¹ a + b_a. An
estimator that assumes the nominal L̄_a (`imu.L_a`, the identity unless configured) explains the
same reading with b̂ = â − L̄_a⁻¹ a = b_a + (L_a⁻¹ − L̄_a⁻¹) a: a bias that contains the
scale/misalignment error acting on the specific force a (in flight mostly gravity, ~0.02 m/s² for a
0.2 % scale error). That effective bias, averaged over --window seconds (the part of it a slowly
walking bias state can follow), is the truth of the b_a state when the intrinsics are not
estimated; the simulator's b_a is the truth of a model that knows L_a. Both NEES (diagonal σ of
states.csv, 3 dof) are printed, with the per-axis RMS errors and σ.

Input: a `msvio run` folder (states.csv), the dataset's ground truth with biases at the IMU rate
(EuRoC state_groundtruth_estimate0 column order: t ns, p, q wxyz, v, b_w, b_a; the simulator writes
it) and the scenario YAML the dataset was rendered from (its imu.L_a). Needs numpy, scipy, yaml.

  scripts/effective_bias_nees.py --run RUN --gt GT.csv --scenario SCENARIO.yaml [--window 1.0]
      [--nominal-L-a "1,0,0;0,1,0;0,0,1"]
"""
import argparse
import sys

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from gt_csv import load_csv

TOOL = "effective_bias_nees.py"


def matrix(text, what):
    try:
        m = np.array([[float(x) for x in row.split(",")] for row in text.split(";")])
    except ValueError:
        sys.exit(f"{TOOL}: {what}: expected 'a,b,c;d,e,f;g,h,i', got {text!r}")
    if m.shape != (3, 3) or abs(np.linalg.det(m)) < 1e-6:
        sys.exit(f"{TOOL}: {what}: expected an invertible 3x3 matrix, got {text!r}")
    return m


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", required=True, help="msvio run output folder (states.csv)")
    ap.add_argument("--gt", required=True, help="ground truth with biases at the IMU rate (EuRoC state layout)")
    ap.add_argument("--scenario", required=True, help="scenario YAML the dataset was rendered from (imu.L_a)")
    ap.add_argument("--window", type=float, default=1.0, help="[s] averaging window of the effective bias")
    ap.add_argument("--nominal-L-a", default="1,0,0;0,1,0;0,0,1", help="the estimator's imu.L_a (rows ';')")
    ap.add_argument("--gravity", type=float, default=9.81, help="[m/s^2] the simulator's gravity")
    a = ap.parse_args()
    if not a.window > 0:
        sys.exit(f"{TOOL}: --window must be > 0")
    try:
        scenario = yaml.safe_load(open(a.scenario))
        L_a = np.array(scenario.get("imu", {}).get("L_a", np.eye(3).tolist()), dtype=float)
    except (OSError, yaml.YAMLError, TypeError, ValueError) as e:
        sys.exit(f"{TOOL}: cannot read imu.L_a from {a.scenario}: {e}")
    if L_a.shape != (3, 3) or abs(np.linalg.det(L_a)) < 1e-6:
        sys.exit(f"{TOOL}: {a.scenario}: imu.L_a is not an invertible 3x3 matrix")
    L_nominal = matrix(a.nominal_L_a, "--nominal-L-a")

    st = load_csv(f"{a.run}/states.csv", 32, TOOL)
    gt = load_csv(a.gt, 17, TOOL, min_rows=10)
    t_gt = gt[:, 0] * 1e-9
    # Specific force in the IMU frame from the ground truth's velocity (central differences) and
    # attitude: a = R_wbᵀ (v̇ − g_w), g_w = (0, 0, −g).
    acc_w = np.gradient(gt[:, 8:11], t_gt, axis=0)
    R_wb = Rotation.from_quat(gt[:, [5, 6, 7, 4]])
    f_b = R_wb.inv().apply(acc_w + np.array([0.0, 0.0, a.gravity]))
    b_eff = gt[:, 14:17] + f_b @ (np.linalg.inv(L_a) - np.linalg.inv(L_nominal)).T
    n = max(1, int(round(a.window / np.median(np.diff(t_gt)))))
    kernel = np.ones(n) / n
    # Moving average; the first and last half windows average over what there is.
    norm = np.convolve(np.ones(len(t_gt)), kernel, "same")
    b_eff = np.column_stack([np.convolve(b_eff[:, k], kernel, "same") / norm for k in range(3)])

    t = st[:, 0] * 1e-9
    keep = (t >= t_gt[0]) & (t <= t_gt[-1])
    st, t = st[keep], t[keep]
    if len(t) == 0:
        sys.exit(f"{TOOL}: no state of {a.run}/states.csv inside the ground truth")
    sigma = st[:, 29:32]
    if not np.all(sigma > 0):
        sys.exit(f"{TOOL}: {a.run}/states.csv has states without a b_a sigma")
    truths = {"simulator's b_a": gt[:, 14:17], f"effective b_a ({a.window:g} s mean)": b_eff}
    print(f"{len(t)} states; σ_b_a RMS per axis {np.array2string(np.sqrt(np.mean(sigma**2, 0)), precision=4)} m/s²")
    print("| truth | NEES b_a (3) | error RMS per axis [m/s²] |")
    print("|---|---:|---|")
    for name, truth in truths.items():
        ref = np.column_stack([np.interp(t, t_gt, truth[:, k]) for k in range(3)])
        e = st[:, 14:17] - ref
        nees = np.mean(np.sum((e / sigma) ** 2, axis=1))
        print(f"| {name} | {nees:.2f} | {np.array2string(np.sqrt(np.mean(e**2, 0)), precision=4)} |")


if __name__ == "__main__":
    main()
