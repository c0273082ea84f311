#!/usr/bin/env bash
# The learned kind's compact 8-bit form (`ptm fit --basis rbf -o model.json`, docs/formats.md)
# against the float model (.exr) of the same fit: held-out PSNR of each (the real captures'
# protocol of bench/real_captures.sh: every 8th light left out, mean of the per-light PSNRs;
# the simulated scenes' truth at their held-out lights), the cost (float - compact, dB), and
# the bytes per pixel on disk. Variants (VARIANTS="name:args;..."): PNG planes over each
# plane's min..max, PNG with the default range (per plane, the clamp of least estimated error),
# PNG with a fixed 1e-4 of each end clamped, grey JPEG planes at quality 90.
# Skips the real captures when their folder is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
ptm=${PTM:-build/bin/ptm}
real=${REAL:-../shared/data/real-captures}
work=${WORK:-/tmp/ptmkit-bench-compact}
captures=${CAPTURES:-realrti-item1 realrti-item3 realrti-item9}
scenes=${SCENES:-relief demo}
variants=${VARIANTS:-png min..max:--compact-clip 0;png (default, per-plane clamp):;png clip 1e-4:--compact-clip 0.0001;jpeg q90:--compact-jpeg 90}
IFS=';' read -r -a vs <<< "$variants"
mkdir -p "$work"
measure() {  # model lights images -> "mean-per-light-dB bytes-per-pixel"
  $ptm evaluate "$1" "$2" --images "$3" |
    sed -nE 's/.*at [0-9]+ lights \(([0-9.]+) bytes per pixel.*/B \1/p; s/.*mean of the per-light PSNRs ([-0-9.]+) dB.*/P \1/p' |
    sort | awk '{v[$1] = $2} END {print v["P"], v["B"]}'
}
row() {  # name train-input train-images heldout-lp heldout-images
  local name=$1 dir=$work/$1
  mkdir -p "$dir"
  # shellcheck disable=SC2086
  $ptm fit "$2" ${3:+--images "$3"} -o "$dir/float.exr" --basis rbf --quiet
  read -r fdb fbytes <<< "$(measure "$dir/float.exr" "$4" "$5")"
  local line="| $name | $fdb ($fbytes) |"
  for v in "${vs[@]}"; do
    key=$(echo "${v%%:*}" | tr -c 'a-zA-Z0-9\n' '_')
    # shellcheck disable=SC2086
    $ptm fit "$2" ${3:+--images "$3"} -o "$dir/$key.json" --basis rbf --quiet --report "$dir/$key.fit.json" ${v#*:}
    read -r cdb cbytes <<< "$(measure "$dir/$key.json" "$4" "$5")"
    est=$(sed -nE 's/.*"quantisation_rms_levels_estimate": ([-0-9.e]+).*/\1/p' "$dir/$key.fit.json")
    line="$line $cdb | $(echo "$fdb - $cdb" | bc) | $cbytes | $(printf '%.3f' "$est") |"
  done
  echo "$line"
}
header="| data | float .exr dB (bytes/px) |"
rule="|---|---|"
for v in "${vs[@]}"; do header="$header ${v%%:*} dB | cost dB | bytes/px | quant. RMS est. (levels) |"; rule="$rule---|---|---|---|"; done
echo "$header"
echo "$rule"
if [ -d "$real" ]; then
  for c in $captures; do
    out=$work/$c
    bench/split_lp.sh "$real/$c/dirs.lp" "$out"
    row "$c" "$out/train.lp" "$real/$c" "$out/heldout.lp" "$real/$c"
  done
else
  echo "compact_cost: $real is absent; real captures skipped" >&2
fi
for s in $scenes; do
  $ptm simulate "samples/$s.json" -o "$work/sim-$s" --quiet
  row "sim-$s" "$work/sim-$s/capture.json" "" "$work/sim-$s/truth/heldout.lp" "$work/sim-$s/truth/heldout"
done
