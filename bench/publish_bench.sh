#!/usr/bin/env bash
# The web site of a camera-size model (issue 24): bench/scale_fit.sh's capture (big_jpeg's
# scene at 6000x4000, 40 JPEG q95 lights) fitted to HSH-9 as .exr and as .rti, then
#   ptm publish model.exr -o site                 (REPEAT rounds, a new folder each; median
#                                                  wall and CPU, peak RSS)
#   site size against model.rti                   (target <= 1.5x)
#   build/bin/publish_view_bench site             (first view in headless Chromium from a
#                                                  127.0.0.1 server: < 3 s, < 15 MB fetched;
#                                                  relighting frames per second, software GL)
# Targets: publish <= 15 s on 2 cores. Usage: bench/publish_bench.sh [WORKDIR] (default
# /tmp/ptmkit-bench-publish; about 1 GB of JPEG, 2.6 GB .exr, 0.65 GB .rti, the site; deleted at
# the end unless KEEP=1). PTM=path picks another binary.
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/ptmkit-bench-publish}
repeat=${REPEAT:-3}
ptm=${PTM:-build/bin/ptm}
mkdir -p "$work"
if [ ! -f "$work/model.exr" ]; then
  GENERATE_ONLY=1 KEEP=1 PTM="$ptm" bash bench/scale_fit.sh "$work"
  $ptm fit "$work/capture/images/lights.lp" -o "$work/model.exr" --basis hsh9 --quiet
  $ptm fit "$work/capture/images/lights.lp" -o "$work/model.rti" --basis hsh9 --quiet
  rm -rf "$work/capture/images"/*.jpg
fi
walls=""
rss=""
cpus=""
for i in $(seq "$repeat"); do
  # Into a new folder each round (removing the last round's 650 MB of tiles is not publishing;
  # with --force into an existing site it adds 2-3 s, more while the disk is busy).
  rm -rf "$work/site"
  cat "$work/model.exr" > /dev/null  # The model in the page cache, as for every round.
  /usr/bin/time -f "%e %M %U %S" -o "$work/time.txt" $ptm publish "$work/model.exr" -o "$work/site" \
    --title "bench: 6000x4000 HSH-9" 2> "$work/publish.log"
  read -r w m u s < "$work/time.txt"
  walls+="$w "; rss+="$m "; cpus+="$(awk -v u="$u" -v s="$s" 'BEGIN {print u + s}') "
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
# shellcheck disable=SC2086
printf 'publish: %.2f s wall (median of %d: %s), %.2f s CPU (user + system, median of %s), %.0f MiB peak (target <= 15 s wall)\n' \
  "$(median $walls)" "$repeat" "$walls" "$(median $cpus)" "$cpus" "$(awk -v k="$(median $rss)" 'BEGIN {print k / 1024}')"
echo "load average after the rounds: $(cut -d' ' -f1 /proc/loadavg) (2 cores)"
grep -E "PSNR|->" "$work/publish.log" | sed 's/^/  /'
site=$(du -sb "$work/site" | cut -f1)
rti=$(stat -c %s "$work/model.rti")
exr=$(stat -c %s "$work/model.exr")
awk -v s="$site" -v r="$rti" -v e="$exr" 'BEGIN {printf "site: %.1f MB = %.2fx the .rti (%.1f MB; target <= 1.5x), %.3fx the .exr (%.1f MB)\n", s / 1e6, s / r, r / 1e6, s / e, e / 1e6}'
echo "files: $(find "$work/site" -type f | wc -l)"
build/bin/publish_view_bench "$work/site"
echo "load average at the end: $(cut -d' ' -f1 /proc/loadavg) (2 cores)"
if [ "${KEEP:-0}" != 1 ]; then rm -rf "$work"; fi
