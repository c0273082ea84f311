#!/usr/bin/env bash
# Fit speed and memory (issue 2 target): 30 JPEG (q95) photos of 2048x2048,
#   ptm fit lights.lp -o model.ptm
# wall time at most 0.75x the one-thread OpenCV decode time of the 30 files, peak RSS at most
# 350 MiB. Each of REPEAT rounds (default 3) decodes once and fits once, back to back, so a
# round's ratio compares the two under the same conditions; prints the medians of the decode
# times, the fit times and the rounds' ratios. Usage: bench/fit_speed.sh [WORKDIR]
# FIFO=1 runs both under SCHED_FIFO (chrt -f 10, needs root): on a machine another job keeps
# busy, that comes near an idle machine's wall times, though the one-thread decode still
# shares the core's caches with whatever runs on the other core (it then reads a few per cent
# slow, which flatters the ratio; say so when quoting it).
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/ptmkit-bench-fit}
repeat=${REPEAT:-3}
ptm=build/bin/ptm
run=()
if [ "${FIFO:-0}" = 1 ]; then run=(chrt -f 10); fi
if [ ! -f "$work/capture/capture.json" ]; then
  $ptm simulate samples/big_jpeg.json -o "$work/capture" --quiet
fi
cp "$work/capture/truth/lights_camera.lp" "$work/capture/images/lights.lp"
files=$(ls "$work"/capture/images/*.jpg)
decodes=(); walls=(); ratios=(); rss=(); cpus=()
for i in $(seq "$repeat"); do
  d=$("${run[@]}" build/bin/decode_bench --repeat 1 $files)
  "${run[@]}" /usr/bin/time -f "%e %M %U %S" -o "$work/time.txt" $ptm fit "$work/capture/images/lights.lp" -o "$work/model.ptm" --quiet
  read -r w m u s < "$work/time.txt"
  decodes+=("$d"); walls+=("$w"); rss+=("$m"); cpus+=("$(awk -v u="$u" -v s="$s" 'BEGIN {print u + s}')")
  ratios+=("$(awk -v w="$w" -v d="$d" 'BEGIN {print w / d}')")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
decode=$(median "${decodes[@]}"); wall=$(median "${walls[@]}"); ratio=$(median "${ratios[@]}")
peak=$(median "${rss[@]}"); cpu=$(median "${cpus[@]}")
load=$(cut -d' ' -f1 /proc/loadavg)
awk -v f="${FIFO:+; run under SCHED_FIFO}" -v r="$ratio" -v n="$repeat" -v d="$decode" -v w="$wall" -v m="$peak" -v c="$cpu" -v l="$load" 'BEGIN {
  printf "one-thread decode of 30 JPEGs: %.3f s\n", d
  printf "ptm fit -> model.ptm:          %.3f s wall, %.2f s CPU\n", w, c
  printf "fit / decode, median of %d rounds: %.2fx (target <= 0.75x)\n", n, r
  printf "peak memory:                   %.0f MiB (target <= 350 MiB)\n", m / 1024
  printf "load average at the end:       %s (2 cores; above ~0.5 the timings are not quiet%s)\n", l, f }'
