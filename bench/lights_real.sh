#!/usr/bin/env bash
# Lights on spheres as real photographs show them (issue 11): the simulator's chrome ball
# (faint rim, dark backdrop, table edge, window, floor, stand, flare, response), two small
# glossy spheres by the top corners, and balls cut by the image border. Each scene three ways:
# the true circles as hints (--sphere), rough hints (centre 5 px off, radius 5% large, given
# with --hint-tolerance 5,5%), and no hint (--detect). Per run: spheres found, their worst
# centre and radius errors (% of the radius), the `ok` lights' mean and worst error against
# truth/lights_camera.lp, how many `ok` lights are more than 5 degrees off (target: none), and
# the exit code. Targets: centre and radius within 2%; lights 0.5 / 1.5 deg (radius >= 20 px).
# Writes a markdown table to stdout. PTM=path/to/ptm overrides build/bin/ptm.
set -uo pipefail
cd "$(dirname "$0")/.."
work=${WORK:-/tmp/ptmkit-bench-lights-real}
ptm=${PTM:-build/bin/ptm}
tool=${LIGHTS_TOOL:-$(dirname "$ptm")/lights_tool}
mkdir -p "$work"

echo "| scene | hint | exit | spheres | centre / radius err % | ok / images | suspect | mean / worst deg | ok > 5 deg |"
echo "|---|---|---|---|---|---|---|---|---|"
for s in ${SCENES:-chrome_ball small_spheres border_spheres}; do
  d=$work/$s
  $ptm simulate "samples/$s.json" -o "$d/sim" --quiet > /dev/null || { echo "simulate $s failed" >&2; exit 1; }
  for mode in exact rough none; do
    case $mode in
      exact) args=$($tool hints "samples/$s.json") ;;
      rough) args="$($tool hints "samples/$s.json" 3.5355 -3.5355 0.05) --hint-tolerance 5,5%" ;;
      none) args="--detect" ;;
    esac
    out=$d/$mode
    rm -rf "$out"
    # shellcheck disable=SC2086
    $ptm lights "$d/sim/capture.json" -o "$out" --quiet $args \
      2> "$out.stderr"
    code=$?
    if [ -f "$out/lights.json" ]; then
      read -r found cpct rpct ok mean worst bad images suspect < <($tool score "$out/lights.json" "samples/$s.json" "$d/sim/truth/lights_camera.lp")
      printf "| %s | %s | %d | %s | %s / %s | %s / %s | %s | %s / %s | %s |\n" "$s" "$mode" "$code" "$found" "$cpct" "$rpct" \
        "$ok" "$images" "$suspect" "$mean" "$worst" "$bad"
    else
      printf "| %s | %s | %d | %s | - | - | - | - | - |\n" "$s" "$mode" "$code" "$(tail -c 120 "$out.stderr" | tr '\n|' '  ')"
    fi
  done
done
