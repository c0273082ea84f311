#!/usr/bin/env bash
# Lights accuracy (issue 4): simulated captures with a glossy sphere of radius 30 px.
# For each scene: the light error of `ptm lights` against truth/lights_camera.lp (mean and
# worst, degrees), refined and closed form (--no-refine); the refinement's time; and the PSNR
# at the held-out lights of a PTM (--basis ptm, native .exr) fitted with the found lights
# versus one fitted with the true lights. Targets: <= 0.3 deg mean, <= 1 deg worst, within
# 0.3 dB of the true lights, refinement of 100 images < 1 s, <= 30 ms per 2048^2 image; the
# mean of the refined lights' error over their stated deviation between 0.67 and 1.5 (issue 23).
# Writes a markdown table to stdout. PTM=path/to/ptm overrides build/bin/ptm.
set -euo pipefail
cd "$(dirname "$0")/.."
work=${WORK:-/tmp/ptmkit-bench-lights}
ptm=${PTM:-build/bin/ptm}
mkdir -p "$work"

tool=${LIGHTS_TOOL:-$(dirname "$ptm")/lights_tool}
variant() { local name=$1 && shift; $tool variant samples/sphere.json "$work/$name.json" "$@"; }
lp_error() { $tool compare "$1" "$2"; }

seconds() { sed -nE "s/.*\"$2\": ([0-9.e+-]+),?$/\1/p" "$1" | head -1; }
psnr() { $ptm evaluate "$1" "$2/truth/heldout.lp" --images "$2/truth/heldout" | sed -nE '1s/.*PSNR ([-0-9.]+) dB.*/\1/p'; }

variant sphere
variant sphere100 'lights={"type": "spiral", "count": 100, "min_elevation_deg": 15, "max_elevation_deg": 75}'
variant broad_noise 'spheres=[{"center_px": [362, 36], "radius_px": 30, "exponent": 100, "strength": 0.6}]' 'noise={"sigma": 0.01}'
variant big 'image={"width": 2048, "height": 2048}' 'lights={"type": "spiral", "count": 12, "min_elevation_deg": 15, "max_elevation_deg": 75}' \
  'heldout_lights=null' 'spheres=[{"center_px": [1500, 400], "radius_px": 30}]'

echo "| scene | images | refined mean / worst deg | closed form mean / worst deg | refine + covariance s | highlight ms/image (decode) | PSNR found / true lights dB | closed-form lights dB | err / sigma |"
echo "|---|---|---|---|---|---|---|---|---|"
for s in sphere sphere100 broad_noise big; do
  d=$work/$s
  $ptm simulate "$work/$s.json" -o "$d/sim" --quiet > /dev/null
  extra=""
  [ "$s" = big ] && extra="--detect"  # No hint: time the detection pass too.
  $ptm lights "$d/sim/capture.json" -o "$d/refined" --quiet --no-overlays $extra
  $ptm lights "$d/sim/capture.json" -o "$d/closed" --quiet --no-overlays --no-refine $extra
  read -r rm rw n < <(lp_error "$d/refined/lights.lp" "$d/sim/truth/lights_camera.lp")
  read -r cm cw _ < <(lp_error "$d/closed/lights.lp" "$d/sim/truth/lights_camera.lp")
  j=$d/refined/lights.json
  solve=$(seconds "$j" refine); cov=$(seconds "$j" covariance); per=$(seconds "$j" highlight_finding_per_image_ms)
  decode=$(seconds "$j" decode_summed)
  ratio=$($tool score "$j" "$work/$s.json" "$d/sim/truth/lights_camera.lp" | awk '{ print $NF }')
  fit_cols="- | -"
  if [ -f "$d/sim/truth/heldout.lp" ]; then
    $ptm fit "$d/refined/capture.json" -o "$d/found.exr" --basis ptm --quiet
    $ptm fit "$d/closed/capture.json" -o "$d/closed.exr" --basis ptm --quiet
    $ptm fit "$d/sim/capture.json" -o "$d/true.exr" --basis ptm --quiet
    fit_cols="$(psnr "$d/found.exr" "$d/sim") / $(psnr "$d/true.exr" "$d/sim") | $(psnr "$d/closed.exr" "$d/sim")"
  fi
  printf "| %s | %d | %s / %s | %s / %s | %.3f + %.3f | %.2f (%.1f) | %s | %s |\n" "$s" "$n" "$rm" "$rw" "$cm" "$cw" \
    "$solve" "$cov" "$per" "$(awk -v t="$decode" -v n="$n" 'BEGIN { print 1000 * t / n }')" "$fit_cols" "$ratio"
done
