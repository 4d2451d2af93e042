#!/usr/bin/env python3
"""Thesis Table 5.3 analogue (issue 13): elevation and heading error at the end of the long spiral
climb (scenarios/spiral_climb.yaml) for the forward camera alone, the downward camera alone and
both (asynchronous, config/sim_rig_multicamera.yaml), over several seeds.

The errors are those of the last keyframe after aligning the first pose (`msvio eval --align
4dof-initial`, H.4-H.6): what a flight without ground truth reports when it ends (the thesis
measured the garage flight's end point against its start). The keyframe ATE after the 4-DOF
least-squares alignment is printed beside them.

  scripts/eval_spiral_climb.py [--seeds 1 2 3 4 5] [--out spiral_climb] [--msvio build/bin/msvio]
      [--configs off@0 off@1 asynchronous:quadratic]

A configuration is MODE[:INTERPOLATION][@MASTER] as in scripts/multicamera_ate.sh. Each seed's
dataset is rendered once into OUT/seedN and reused while the scenario file is unchanged.
"""
import argparse
import hashlib
import json
import math
import re
import subprocess
import sys
from pathlib import Path


def run(cmd, log=None):
    if log is None:
        return subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT).returncode == 0
    with open(log, "w") as out:
        return subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT).returncode == 0


def config_for(spec, out):
    """The preset with the mode, interpolation and master camera of `spec` (MODE[:INTERP][@MASTER])."""
    master = "0"
    if "@" in spec:
        spec, master = spec.split("@")
    mode, _, interp = spec.partition(":")
    text = Path("config/sim_rig_multicamera.yaml").read_text()
    text = re.sub(r"(?m)^  master_camera: .*$", f"  master_camera: {master}", text)
    text = re.sub(r"(?m)^    mode: .*$", f"    mode: {mode}", text)
    if interp:
        text = re.sub(r"(?m)^    interpolation: .*$", f"    interpolation: {interp}", text)
        if interp == "pose":  # App. F needs the Ceres solver
            text = re.sub(r"(?m)^  window:$", "  window:\n    solver: ceres", text)
    path = out / f"cfg_{mode}_{interp or 'none'}_{master}.yaml"
    path.write_text(text)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="scenarios/spiral_climb.yaml")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--configs", nargs="+", default=["off@0", "off@1", "asynchronous:quadratic"])
    ap.add_argument("--out", default="spiral_climb")
    ap.add_argument("--msvio", default="build/bin/msvio")
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    stamp = hashlib.sha1(Path(a.scenario).read_bytes()).hexdigest()
    for s in a.seeds:
        d = out / f"seed{s}"
        st = d / "dataset.stamp"
        if not st.exists() or st.read_text() != f"{stamp} {s}":
            subprocess.run(["rm", "-rf", str(d)], check=True)
            if not run([a.msvio, "sim", "--scenario", a.scenario, "--out", str(d), "--seed", str(s), "--no-landmarks"]):
                sys.exit(f"rendering seed {s} failed")
            st.write_text(f"{stamp} {s}")
    print("| configuration | seed | elevation error at the end [m] | heading error at the end [deg] | "
          "final drift [m] | ATE 4-DOF [m] | resets |")
    print("|---|---|---|---|---|---|---|")
    for spec in a.configs:
        cfg = config_for(spec, out)
        rows = []
        for s in a.seeds:
            r = out / f"run_{cfg.stem}_seed{s}"
            subprocess.run(["rm", "-rf", str(r)], check=True)
            ok = run([a.msvio, "run", "--quiet", "--dataset", str(out / f"seed{s}"), "--config", str(cfg), "--out", str(r)],
                     log=str(r) + ".log")
            row = [math.nan] * 4 + [0]
            if ok:
                ej, ej4 = Path(str(r) + ".initial.json"), Path(str(r) + ".4dof.json")
                est = str(r / "trajectory_keyframes.tum")
                gt = str(out / f"seed{s}")
                if run([a.msvio, "eval", "--est", est, "--gt", gt, "--align", "4dof-initial", "--json", str(ej)]) and \
                   run([a.msvio, "eval", "--est", est, "--gt", gt, "--align", "4dof", "--json", str(ej4), "--no-series"]):
                    e = json.loads(ej.read_text())
                    e4 = json.loads(ej4.read_text())
                    yaw = e["series"]["euler_error_deg"][-1][2]
                    row = [e["drift"]["final_error_m"][2], yaw, e["drift"]["final_drift_m"],
                           e4["ate"]["position_m"]["rmse"], 0]
                row[4] = json.loads((r / "summary.json").read_text()).get("resets", 0)
            rows.append(row)
            print(f"| {spec} | {s} | {row[0]:+.3f} | {row[1]:+.2f} | {row[2]:.3f} | {row[3]:.4f} | {row[4]} |", flush=True)
        n = len(rows)
        mean_abs = [sum(abs(x[i]) for x in rows) / n for i in range(4)]
        print(f"| **{spec}**, mean of abs | | {mean_abs[0]:.3f} | {mean_abs[1]:.2f} | {mean_abs[2]:.3f} | "
              f"{mean_abs[3]:.4f} | {sum(x[4] for x in rows)} |", flush=True)


if __name__ == "__main__":
    main()
