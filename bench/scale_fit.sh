#!/usr/bin/env bash
# Fit speed and memory at camera size (issue 15): the big_jpeg scene (samples/big_jpeg.json)
# scaled to 6000x4000 with 40 lights (its relief, albedo regions and strokes scaled with the
# image; its fine texture and noise at their own pixel scales, so the JPEGs are about as dense
# as big_jpeg's), JPEG q95, fitted with default options to .ptm, .rti and .exr:
#   ptm fit lights.lp -o model.{ptm,rti,exr}
# Targets: .rti and .exr each at most 512 MiB peak RSS and at most 3x the .ptm fit's wall time
# measured in the same round. Each of REPEAT rounds (default 3) runs the three fits back to
# back; prints the medians of the wall times, peak RSS, basis-selection seconds (from
# --report) and of the rounds' ratios.
# Usage: bench/scale_fit.sh [WORKDIR]  (default /tmp/ptmkit-bench-scale; about 1 GB of images
# plus 5 GB for the .exr and as much page-cache scratch for the .rti while it is written).
# The work folder is deleted at the end unless KEEP=1. PTM=path picks another binary;
# GENERATE_ONLY=1 only simulates the capture.
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/ptmkit-bench-scale}
repeat=${REPEAT:-3}
ptm=${PTM:-build/bin/ptm}
free_kb=$(df -Pk "$(dirname "$work")" | awk 'NR == 2 {print $4}')
if [ "$free_kb" -lt $((12 * 1024 * 1024)) ]; then
  echo "bench/scale_fit.sh: needs about 12 GB free beside $work, $((free_kb / 1024)) MiB there" >&2
  exit 2
fi
mkdir -p "$work"
if [ ! -f "$work/capture/capture.json" ]; then
  sx=$(awk 'BEGIN {print 6000 / 2048}'); sy=$(awk 'BEGIN {print 4000 / 2048}'); s=$(awk 'BEGIN {print sqrt(6000 * 4000) / 2048}')
  jq --argjson sx "$sx" --argjson sy "$sy" --argjson s "$s" '
    def xy: [.[0] * $sx, .[1] * $sy];
    .description = "bench/scale_fit.sh: big_jpeg scaled to 6000x4000, 40 lights"
    | .image = {"width": 6000, "height": 4000} | .lights.count = 40
    | .surface.features |= map(
        (if .center_px then .center_px |= xy else . end)
        | (if .points_px then .points_px |= map(xy) else . end)
        | .sigma_px *= $s
        | (if .height_px then .height_px *= $s else . end)
        | (if .depth_px then .depth_px *= $s else . end))
    | .albedo.regions |= map(
        (if .center_px then .center_px |= xy else . end)
        | (if .radius_px then .radius_px *= $s else . end)
        | (if .min_px then .min_px |= xy else . end)
        | (if .max_px then .max_px |= xy else . end))' samples/big_jpeg.json > "$work/scene.json"
  $ptm simulate "$work/scene.json" -o "$work/capture" --quiet
fi
cp "$work/capture/truth/lights_camera.lp" "$work/capture/images/lights.lp"
if [ "${GENERATE_ONLY:-0}" = 1 ]; then exit 0; fi
echo "capture: $(ls "$work"/capture/images/*.jpg | wc -l) JPEGs, $(du -sm --apparent-size "$work"/capture/images | cut -f1) MB"
kinds=(ptm)
for k in ${KINDS:-rti exr rbf}; do [ "$k" = ptm ] || kinds+=("$k"); done
declare -A wall rss select last ratio
for i in $(seq "$repeat"); do
  for kind in "${kinds[@]}"; do
    case $kind in
      rbf) out=$work/model_rbf.exr; extra=(--basis rbf) ;;
      rti_hsh16) out=$work/model_hsh16.rti; extra=(--basis hsh16) ;;  # The .rti's largest basis.
      *) out=$work/model.$kind; extra=() ;;
    esac
    /usr/bin/time -f "%e %M" -o "$work/time.txt" $ptm fit "$work/capture/images/lights.lp" \
      -o "$out" "${extra[@]}" --report "$work/fit_$kind.json" --quiet
    read -r w m < "$work/time.txt"
    wall[$kind]+="$w "; rss[$kind]+="$m "
    select[$kind]+="$(jq '.seconds.basis_selection' "$work/fit_$kind.json") "
    rm -f "$out"
    last[$kind]=$w
  done
  for kind in "${kinds[@]}"; do
    [ "$kind" != ptm ] || continue
    ratio[$kind]+="$(awk -v a="${last[$kind]}" -v b="${last[ptm]}" 'BEGIN {print a / b}') "
  done
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
for kind in "${kinds[@]}"; do
  # shellcheck disable=SC2086
  printf '%s: %.2f s wall, %.0f MiB peak, basis selection %.2f s (kind %s; medians of %d)\n' "$kind" \
    "$(median ${wall[$kind]})" "$(awk -v k="$(median ${rss[$kind]})" 'BEGIN {print k / 1024}')" \
    "$(median ${select[$kind]})" "$(jq -r '.learned.kind // .basis' "$work/fit_$kind.json")" "$repeat"
done
for kind in "${kinds[@]}"; do
  [ "$kind" != ptm ] || continue
  # shellcheck disable=SC2086
  printf '%s / .ptm wall, median of the rounds: %.2fx (target <= 3x); rounds: %s\n' "$kind" "$(median ${ratio[$kind]})" "${ratio[$kind]}"
done
echo "peak targets: <= 512 MiB each; load average at the end: $(cut -d' ' -f1 /proc/loadavg) (2 cores)"
if [ "${KEEP:-0}" != 1 ]; then rm -rf "$work"; fi
