#!/usr/bin/env bash
# Accuracy at held-out lights (issue 2): the three simulated 400x300, 40-light scenes, every
# basis x factoring as a native float model, plus the 8-bit .ptm and .rti exports and the
# default (cross-validated) native model. Writes a markdown table to stdout (and to
# docs/accuracy.md with --write). PSNR is against the simulator's noise-free truth renders
# at 16 held-out lights, over all pixels, peak = full scale.
set -euo pipefail
cd "$(dirname "$0")/.."
work=${WORK:-/tmp/ptmkit-bench-accuracy}
ptm=build/bin/ptm
scenes=(relief specular_clip washed_out)
declare -A psnr
row() {  # scene key model
  local scene=$1 key=$2 model=$3
  psnr[$scene,$key]=$($ptm evaluate "$model" "$work/$scene/truth/heldout.lp" --images "$work/$scene/truth/heldout" | sed -nE '1s/.*PSNR ([-0-9.]+) dB.*/\1/p')
}
for s in "${scenes[@]}"; do
  $ptm simulate "samples/$s.json" -o "$work/$s" --quiet
  cap="$work/$s/capture.json"
  $ptm fit "$cap" -o "$work/$s/default.exr" --quiet --report "$work/$s/default.json"
  row "$s" default "$work/$s/default.exr"
  for b in ptm hsh4 hsh9 hsh16; do
    for f in rgb malzbender length plane; do
      $ptm fit "$cap" -o "$work/$s/$b-$f.exr" --basis "$b" --factoring "$f" --quiet
      row "$s" "$b-$f" "$work/$s/$b-$f.exr"
      if [ "$f" != rgb ]; then
        $ptm fit "$cap" -o "$work/$s/$b-$f-norefit.exr" --basis "$b" --factoring "$f" --no-refit --quiet
        row "$s" "$b-$f-norefit" "$work/$s/$b-$f-norefit.exr"
      fi
    done
  done
  $ptm fit "$cap" -o "$work/$s/default.ptm" --quiet; row "$s" ptm-default-file "$work/$s/default.ptm"
  $ptm fit "$cap" -o "$work/$s/nocensor.ptm" --no-censor --quiet; row "$s" ptm-nocensor-file "$work/$s/nocensor.ptm"
  $ptm fit "$cap" -o "$work/$s/lrgb.ptm" --format lrgb --quiet; row "$s" ptm-lrgb-file "$work/$s/lrgb.ptm"
  $ptm fit "$cap" -o "$work/$s/lrgb-norefit.ptm" --format lrgb --no-refit --quiet; row "$s" ptm-lrgb-norefit-file "$work/$s/lrgb-norefit.ptm"
  $ptm fit "$cap" -o "$work/$s/plane.ptm" --format rgb --factoring plane --quiet; row "$s" ptm-plane-file "$work/$s/plane.ptm"
  for b in hsh9 hsh16; do
    $ptm fit "$cap" -o "$work/$s/$b.rti" --basis $b --quiet; row "$s" "$b-rti-file" "$work/$s/$b.rti"
  done
  $ptm fit "$cap" -o "$work/$s/linear.exr" --linear --quiet; row "$s" default-linear "$work/$s/linear.exr"
  $ptm fit "$cap" -o "$work/$s/nocensor.exr" --no-censor --quiet; row "$s" default-nocensor "$work/$s/nocensor.exr"
done
terms() { case $1 in ptm) echo 6;; hsh4) echo 4;; hsh9) echo 9;; hsh16) echo 16;; esac; }
{
  echo "| model | bytes/pixel (8-bit) | relief dB | specular+clip dB | washed-out dB |"
  echo "|---|---|---|---|---|"
  chosen=$(sed -nE 's/.*"basis": "([a-z0-9]+)".*/\1/p' "$work/relief/default.json" | head -1)
  line() { echo "| $1 | $2 | ${psnr[relief,$3]} | ${psnr[specular_clip,$3]} | ${psnr[washed_out,$3]} |"; }
  line "**default native .exr** (cross-validated basis, rgb)" "-" default
  line "default native without censoring clipped samples" "-" default-nocensor
  line "default native, fitted in linear light" "-" default-linear
  for b in ptm hsh4 hsh9 hsh16; do
    t=$(terms $b)
    line "$b rgb" $((3 * t)) "$b-rgb"
    for f in malzbender length plane; do
      line "$b $f (refit)" $((t + 3)) "$b-$f"
      line "$b $f (no refit)" $((t + 3)) "$b-$f-norefit"
    done
  done
  line "**default .ptm** (RGB, censored clipping, 8-bit)" 18 ptm-default-file
  line ".ptm RGB without censoring (8-bit)" 18 ptm-nocensor-file
  line ".ptm LRGB (malzbender + refit, 8-bit)" 9 ptm-lrgb-file
  line ".ptm LRGB (malzbender, no refit, 8-bit)" 9 ptm-lrgb-norefit-file
  line ".ptm RGB from the plane factoring (8-bit)" 18 ptm-plane-file
  line ".rti hsh9 (8-bit)" 27 hsh9-rti-file
  line ".rti hsh16 (8-bit)" 48 hsh16-rti-file
} > "$work/table.md"
cat "$work/table.md"
echo
for s in "${scenes[@]}"; do
  echo "$s: basis chosen by cross-validation: $(sed -nE 's/^  "basis": "([a-z0-9]+)".*/\1/p' "$work/$s/default.json")"
done
