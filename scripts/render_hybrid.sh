#!/usr/bin/env bash
# Renders the hybrid real-IMU dataset (../shared/data/README.md, "hybrid_sources"): the real EuRoC
# V1_01 IMU and trajectory of its first 60 s, with images rendered by ../shared/tools/render_hybrid.py
# (which shares no code with msvio), with exactly the README's arguments, so the output is
# byte-for-byte the reference everyone measures on. About 8-10 min on 2 cores, 0.55 GB.
#
#   scripts/render_hybrid.sh OUT_DIR
#
# Renders into OUT_DIR.partial and renames it when complete; an existing OUT_DIR whose
# .complete stamp records the same command is reused (nothing is rendered). Needs /usr/bin/python3
# with numpy, scipy and OpenCV (python3-numpy python3-scipy python3-opencv; scripts/setup.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -ne 1 || "$1" == -* ]]; then
  sed -n '2,11p' "$0" >&2
  exit 2
fi
out="$1"
src=../shared/data/hybrid_sources/euroc_v101_first60s
tool=../shared/tools/render_hybrid.py
for f in "$tool" "$src/groundtruth.csv" "$src/mav0/imu0/data.csv" "$src/mav0/cam0/sensor.yaml" "$src/mav0/cam1/sensor.yaml"; do
  [[ -f "$f" ]] || { echo "render_hybrid.sh: missing $f (the shared data folder next to the repository)" >&2; exit 2; }
done
args=(--gt "$src/groundtruth.csv" --imu "$src/mav0/imu0/data.csv" --cam0-yaml "$src/mav0/cam0/sensor.yaml"
      --cam1-yaml "$src/mav0/cam1/sensor.yaml" --seed 0 --workers 2 --png-compression 1)
stamp="render_hybrid.py ${args[*]} (tool sha256 $(sha256sum "$tool" | cut -d' ' -f1))"
if [[ -f "$out/.complete" && "$(cat "$out/.complete")" == "$stamp" ]]; then
  echo "render_hybrid.sh: $out is complete (same command), not rendered again"
  exit 0
fi
if ! /usr/bin/python3 -c 'import numpy, scipy, cv2' 2>/dev/null; then
  echo "render_hybrid.sh: /usr/bin/python3 lacks numpy, scipy or cv2: apt-get install python3-numpy python3-scipy python3-opencv (scripts/setup.sh does)" >&2
  exit 2
fi
rm -rf "$out" "$out.partial"
mkdir -p "$(dirname "$out")"
/usr/bin/python3 "$tool" "${args[@]}" --out "$out.partial"
echo "$stamp" > "$out.partial/.complete"
mv "$out.partial" "$out"
echo "render_hybrid.sh: rendered $out"
