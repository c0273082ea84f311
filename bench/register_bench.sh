#!/usr/bin/env bash
# Register stage (issue 3): registration error against the simulator's truth (mean and worst
# displacement of the image corners), held-out PSNR after registration against a fit on
# perfectly aligned images, and seconds per image, for the default and for each knob.
#
#   bash bench/register_bench.sh            # hard captures (issue 12), then the knob sweep
#   SWEEP=0 bash bench/register_bench.sh    # the hard captures only
#   BIG=1 bash bench/register_bench.sh      # also the 2048x2048 scene (samples/turntable_2048.json)
#
# Hard captures: samples/turntable.json, turntable_hard.json (periodic texture, whole frame
# turning at random within +-25 degrees, a ball on the table) and turntable_spin.json (within
# +-180), each without nominal angles and with nominal angles off by up to 1.5 degrees, from a
# centre 0.7 px off. Per row: how many images ended ok / suspect / failed, how many ok ones are
# more than 1 px off (must be 0), the corner error over every image not failed (suspect
# included), held-out PSNR and its gap to the fit on perfectly aligned images.
#
# The start is what a turntable gives: nominal angles off by up to 0.5 degrees (uniform) and a
# centre 0.7 px (400x300) or 3.5 px (2048) from the truth. Times are the stage's own total
# (reading, estimation, writing images; overlays off unless said) as printed by `ptm register`,
# the median of REPEATS runs, and the process's CPU seconds (user + system) per image, also the
# median; the machine's load average is printed with them.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD:-build}
ptm=$build/bin/ptm
tool=$build/bin/register_tool
work=${WORK:-/tmp/ptmkit-bench-register}
repeats=${REPEATS:-3}
mkdir -p "$work"

# run NAME CAPTURE SIM CENTRE ARGS...: prints one table row.
run() {
  local name=$1 cap=$2 sim=$3 centre=$4
  shift 4
  local times=() cpus=()
  for ((k = 0; k < repeats; k++)); do
    local t
    t=$(/usr/bin/time -f "cpu %U %S" -o "$work/time.txt" \
        $ptm register "$cap" -o "$work/out" --center "$centre" --no-overlays "$@" 2>&1 |
        sed -nE 's/.*total ([0-9.]+) s \(([0-9.]+) s per image\).*/\2/p')
    times+=("$t")
    local images
    images=$(grep -c '"name"' "$work/out/registration.json")
    cpus+=("$(awk -v n="$images" '/^cpu/ {printf "%.3f", ($2 + $3) / n}' "$work/time.txt")")
  done
  local median cpu
  median=$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}')
  cpu=$(printf '%s\n' "${cpus[@]}" | sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}')
  local score
  score=$($tool score "$work/out/registration.json" "$sim/truth/turntable.json")
  local mean worst
  mean=$(echo "$score" | sed -E 's/.*mean_px ([0-9.na]+).*/\1/')
  worst=$(echo "$score" | sed -E 's/.*worst_px ([0-9.na]+).*/\1/')
  local psnr=""
  if [ "${PSNR:-1}" = 1 ]; then
    $ptm fit "$work/out/capture.json" -o "$work/out.exr" -q
    psnr=$($ptm evaluate "$work/out.exr" "$sim/truth/heldout.lp" --images "$sim/truth/heldout" |
           sed -nE '1s/.*PSNR ([-0-9.]+) dB.*/\1/p')
  fi
  echo "| $name | $mean | $worst | $psnr | $median | $cpu |"
}

aligned_psnr() {  # SIM CENTRE: a fit on images turned back with the true angles and centre
  local sim=$1 centre=$2
  $tool truth "$sim/capture.json" "$sim/truth/turntable.json" "$sim/capture_truth.json"
  $ptm register "$sim/capture_truth.json" -o "$work/aligned" --method nominal --center "$centre" \
    --fix-center --no-overlays -q
  $ptm fit "$work/aligned/capture.json" -o "$work/aligned.exr" -q
  $ptm evaluate "$work/aligned.exr" "$sim/truth/heldout.lp" --images "$sim/truth/heldout" |
    sed -nE '1s/.*PSNR ([-0-9.]+) dB.*/\1/p'
}

header() {
  echo
  echo "$1 (load average: $(cut -d' ' -f1-3 /proc/loadavg))"
  echo
  echo "| configuration | mean px | worst px | held-out PSNR dB | wall s per image | CPU s per image |"
  echo "|---|---|---|---|---|---|"
}

# hard NAME CAPTURE SIM ALIGNED_PSNR ARGS...: one row of the hard-capture table.
hard() {
  local name=$1 cap=$2 sim=$3 aligned=$4
  shift 4
  local t rc=0
  t=$($ptm register "$cap" -o "$work/out" --center 200,150 --no-overlays "$@" 2>&1 |
      sed -nE 's/.*total ([0-9.]+) s \(([0-9.]+) s per image\).*/\2/p') || rc=$?
  local score
  score=$($tool score "$work/out/registration.json" "$sim/truth/turntable.json")
  field() { echo "$score" | sed -E "s/.* $1 ([-0-9.na]+).*/\1/; s/^$1 ([-0-9.na]+).*/\1/"; }
  local psnr gap
  $ptm fit "$work/out/capture.json" -o "$work/out.exr" -q
  psnr=$($ptm evaluate "$work/out.exr" "$sim/truth/heldout.lp" --images "$sim/truth/heldout" |
         sed -nE '1s/.*PSNR ([-0-9.]+) dB.*/\1/p')
  gap=$(awk -v a="$aligned" -v b="$psnr" 'BEGIN {printf "%.3f", a - b}')
  echo "| $name | $(field ok) / $(field suspect) / $(field failed) | $(field ok_over_1px) | $(field mean_px) | $(field worst_px) | $psnr ($gap) | $t | $rc |"
}

echo
echo "Hard captures (load average: $(cut -d' ' -f1-3 /proc/loadavg))"
echo
echo "| capture, start | ok / suspect / failed | ok but > 1 px | mean px | worst px | held-out PSNR dB (below aligned) | s per image | exit |"
echo "|---|---|---|---|---|---|---|---|"
for scene in turntable turntable_hard turntable_spin; do
  sim=$work/$scene
  $ptm simulate "samples/$scene.json" -o "$sim" -q > /dev/null
  $tool strip "$sim/capture.json" "$sim/capture_nonom.json"
  $tool perturb "$sim/capture.json" "$sim/capture_p15.json" 1.5 1
  aligned=$(aligned_psnr "$sim" 199.5,149.5)
  hard "$scene, no angles" "$sim/capture_nonom.json" "$sim" "$aligned"
  hard "$scene, nominal +-1.5 deg" "$sim/capture_p15.json" "$sim" "$aligned"
done
[ "${SWEEP:-1}" = 1 ] || exit 0

small=$work/turntable
$ptm simulate samples/turntable.json -o "$small" -q > /dev/null
$tool perturb "$small/capture.json" "$small/capture_p05.json" 0.5 1
$tool strip "$small/capture.json" "$small/capture_nonom.json"
cap=$small/capture_p05.json
c=200,150
header "400x300, 40 images (samples/turntable.json); perfectly aligned: $(aligned_psnr "$small" 199.5,149.5) dB"
run "**default** (search,features,turntable,relit)" "$cap" "$small" $c
run "overlays on" "$cap" "$small" $c --overlays
run "no nominal angles (search start)" "$small/capture_nonom.json" "$small" $c
run "relit-levels 1" "$cap" "$small" $c --relit-levels 1
run "relit-levels 2 (the default before)" "$cap" "$small" $c --relit-levels 2
run "relit-levels 2, relit-iterations 6 (before)" "$cap" "$small" $c --relit-levels 2 --relit-iterations 6
run "relit-iterations 3" "$cap" "$small" $c --relit-iterations 3
run "relit-iterations 6" "$cap" "$small" $c --relit-iterations 6
run "no angle search (features start)" "$cap" "$small" $c --method features,turntable,relit
run "relit-steps 5" "$cap" "$small" $c --relit-steps 5
run "relit-basis linear" "$cap" "$small" $c --relit-basis linear
run "relit-basis quadratic" "$cap" "$small" $c --relit-basis quadratic
run "relit-align ecc" "$cap" "$small" $c --relit-align ecc
run "free euclidean (no turntable model)" "$cap" "$small" $c --method features,relit
run "features,turntable (no relit)" "$cap" "$small" $c --method features,turntable
run "nominal,ecc,turntable (gradient ECC)" "$cap" "$small" $c --method nominal,ecc,turntable
run "nominal only (the turntable's angles)" "$cap" "$small" $c --method nominal
run "interpolation linear" "$cap" "$small" $c --interpolation linear

if [ "${BIG:-0}" = 1 ]; then
  big=$work/turntable_2048
  $ptm simulate samples/turntable_2048.json -o "$big" -q > /dev/null
  $tool perturb "$big/capture.json" "$big/capture_p05.json" 0.5 1
  cap=$big/capture_p05.json
  c=1026,1026
  header "2048x2048, 40 images (samples/turntable_2048.json); perfectly aligned: $(aligned_psnr "$big" 1023.5,1023.5) dB"
  run "**default** (work-size 1024)" "$cap" "$big" $c
  run "work-size 512" "$cap" "$big" $c --work-size 512
  run "work-size 512, relit-steps 5" "$cap" "$big" $c --work-size 512 --relit-steps 5
  run "work-size 1024, relit-iterations 3" "$cap" "$big" $c --relit-iterations 3
  run "relit-steps 5 (the default before)" "$cap" "$big" $c --relit-steps 5
  run "interpolation linear" "$cap" "$big" $c --interpolation linear
fi
