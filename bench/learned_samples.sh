#!/usr/bin/env bash
# The learned kind on the simulated sample scenes (issue 22's "no sample scene below today's
# auto by more than 0.1 dB"): each scene simulated, fitted with `--basis auto` (every kind),
# `--basis auto --no-learned` (the polynomial bases only: the choice before issue 22) and
# `--basis rbf` and `--basis bilinear`, and each model relit at the scene's held-out lights against the simulator's
# noise-free truth. Prints a markdown table: PSNR (dB) and the kind auto chose.
set -euo pipefail
cd "$(dirname "$0")/.."
ptm=${PTM:-build/bin/ptm}
work=${WORK:-/tmp/ptmkit-bench-learned-samples}
scenes=${SCENES:-relief specular_clip washed_out demo sphere}
echo "| scene | auto (chosen) | auto --no-learned (chosen) | rbf | bilinear | auto - no-learned |"
echo "|---|---|---|---|---|---|"
for s in $scenes; do
  $ptm simulate "samples/$s.json" -o "$work/$s" --quiet
  cap="$work/$s/capture.json"
  line="| $s |"
  declare -A db
  for fit in "auto:" "nolearned:--no-learned" "rbf:--basis rbf" "bilinear:--basis bilinear"; do
    name=${fit%%:*}
    # shellcheck disable=SC2086
    $ptm fit "$cap" -o "$work/$s/$name.exr" --quiet --report "$work/$s/$name.json" ${fit#*:} || { line="$line refused |"; continue; }
    db[$name]=$($ptm evaluate "$work/$s/$name.exr" "$work/$s/truth/heldout.lp" --images "$work/$s/truth/heldout" |
      sed -nE 's/.*PSNR ([-0-9.]+) dB.*/\1/p' | head -1)
    kind=$(sed -nE 's/^  "basis": "([a-z0-9]+)".*/\1/p' "$work/$s/$name.json" | head -1)
    case $name in rbf | bilinear) line="$line ${db[$name]} |" ;; *) line="$line ${db[$name]} ($kind) |" ;; esac
  done
  echo "$line $(echo "${db[auto]} - ${db[nolearned]}" | bc) |"
done
