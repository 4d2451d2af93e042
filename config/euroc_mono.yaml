# Preset: EuRoC / ASL (or TUM-VI) with the left camera only. Load with --config; keys not
# given keep their defaults (msvio config --dump --config config/euroc_mono.yaml).
dataset:
  cameras: [cam0]
  use_depth: false
  use_range: false
