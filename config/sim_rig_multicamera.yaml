# Preset: the simulator's forward + downward rigs (scenarios/sync_rig_forward_down.yaml,
# scenarios/async_rig_forward_down.yaml) with both cameras (thesis Ch. 5, docs/multicamera.md):
# cam0 (forward) is the master camera whose keyframes drive the window, cam1 (downward) adds
# pseudo-keyframes interpolated on its image plane at each master keyframe (asynchronous; for
# synchronized cameras `mode: synchronized` takes the same-stamp frames as they are). The budget
# of trails per optimization is split evenly across the cameras (5.3.3).
# Load with --config; keys not given keep their defaults.
dataset:
  cameras: [cam0, cam1]
  use_depth: false
  use_range: false
estimator:
  master_camera: 0
  imu:
    gravity_magnitude: 9.81
  failure:
    max_rotation_jump_deg: 50.0
    max_acc_bias: 2.5
    max_gyro_bias: 1.0
  window:
    selection:
      strategy: even_split
    # Every trail of the marginalized keyframe enters the prior (the rule before session 9): with
    # two cameras "only solved trails" (the one-camera default) measured worse — synchronized room
    # flight, 5 seeds, 0.0136 vs 0.0123 m; hybrid stereo 0.0169 vs 0.0147 m (docs/multicamera.md).
    marginalize_only_solved_trails: false
  multicamera:
    mode: asynchronous
    interpolation: linear
