"""CSV loading shared by the scripts that compare a dataset's IMU with its ground truth
(gyro_gain_vs_gt.py, imu_noise_vs_gt.py): numeric rows, a minimum column and row count, strictly
increasing stamps in the first column — or the script exits with what is wrong and where."""
import sys

import numpy as np


def load_csv(path, columns, tool, min_rows=2):
    """The rows of `path` (comma-separated, '#' comments) as an array, checked; `tool` names the
    caller in the error message."""
    try:
        data = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
    except (OSError, ValueError) as e:
        sys.exit(f"{tool}: cannot read {path}: {e}")
    if data.shape[1] < columns or len(data) < min_rows:
        sys.exit(f"{tool}: {path}: expected at least {min_rows} rows of {columns} comma-separated columns")
    if not np.all(np.diff(data[:, 0]) > 0):
        sys.exit(f"{tool}: {path}: stamps are not strictly increasing")
    return data
