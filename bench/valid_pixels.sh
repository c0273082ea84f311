#!/usr/bin/env bash
# Valid pixels of registered turntable captures (issue 21, item 3): how well each registered
# image's validity mask (DIR/masks/) matches what its camera saw, per sample scene, through
# `ptm register` with default options (no angles given).
#
#   bash bench/valid_pixels.sh
#
# Per row: registration error (register_tool score), the masks against the simulator's truth
# (register_tool masks: the share of the pixels beyond the turned frame called valid, mean and
# worst over the images, must be 0; of the static surround inside the frame; of the truly seen
# pixels called invalid, mean and worst), the share valid in the least image and in every image at
# once (registration.json), the masks' seconds, and the same with --disc at the true disc.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD:-build}
ptm=$build/bin/ptm
tool=$build/bin/register_tool
work=${WORK:-/tmp/ptmkit-bench-valid}
mkdir -p "$work"

summary() {  # REG.json FIELD
  sed -nE "s/.*\"$2\": ([-0-9.e]+).*/\1/p" "$1" | head -1
}

row() {  # NAME SIM ARGS...
  local name=$1 sim=$2
  shift 2
  rm -rf "$work/out"
  $ptm register "$sim/capture.json" -o "$work/out" --no-overlays -q "$@" || true
  local reg=$work/out/registration.json
  local score masks
  score=$($tool score "$reg" "$sim/truth/turntable.json")
  masks=$($tool masks "$reg" "$sim/truth/turntable.json")
  field() { echo "$1" | sed -E "s/.*(^| )$2 ([-0-9.na]+).*/\2/"; }
  printf '| %s | %s / %s | %s / %s | %s | %s / %s | %.3f / %.3f | %s |\n' "$name" \
    "$(field "$score" mean_px)" "$(field "$score" worst_px)" \
    "$(field "$masks" leak_mean)" "$(field "$masks" leak_worst)" "$(field "$masks" surround_mean)" \
    "$(field "$masks" lost_mean)" "$(field "$masks" lost_worst)" \
    "$(summary "$reg" valid_fraction_min)" "$(summary "$reg" valid_fraction_common)" \
    "$(summary "$reg" masks)"
}

echo
echo "Validity masks (load average: $(cut -d' ' -f1-3 /proc/loadavg))"
echo
echo "| scene | mean / worst px | beyond frame valid, mean / worst | static surround valid | lost mean / worst | valid least / common | masks s |"
echo "|---|---|---|---|---|---|---|"
for scene in ${SCENES:-turntable_surround turntable}; do
  sim=$work/$scene
  [ -f "$sim/capture.json" ] || $ptm simulate "samples/$scene.json" -o "$sim" -q
  row "$scene" "$sim"
  disc=$(sed -nE 's/.*"surround_radius_px": ([0-9.]+).*/\1/p' "$sim/truth/turntable.json")
  if [ -n "$disc" ]; then
    centre=$(jq -r '.center_px | "\(.[0]),\(.[1])"' "$sim/truth/turntable.json")
    row "$scene --disc $centre,$disc" "$sim" --disc "$centre,$disc"
  fi
done
