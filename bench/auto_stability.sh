#!/usr/bin/env bash
# How stable `--basis auto`'s choice is on the real RTI captures (issue 22: "the same kind in
# every fold"): for each offset f = 0..7, every 8th light from f left out of the capture
# (the protocol of bench/real_captures.sh at offset 3), auto fitted on the rest; prints the
# kind each of the 8 fits chose, how many chose the most common one, and the held-out PSNR of
# each fit at its own left-out lights. Skips (exit 0) when ../shared/data/real-captures is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
ptm=${PTM:-build/bin/ptm}
real=${REAL:-../shared/data/real-captures}
work=${WORK:-/tmp/ptmkit-bench-stability}
captures=${CAPTURES:-realrti-item1 realrti-item3 realrti-item9}
if [ ! -d "$real" ]; then
  echo "auto_stability: $real is absent; nothing to measure"
  exit 0
fi
mkdir -p "$work"
echo "| capture | kinds chosen (offsets 0..7) | most common | held-out dB per fit |"
echo "|---|---|---|---|"
for c in $captures; do
  kinds=(); dbs=()
  for f in 0 1 2 3 4 5 6 7; do
    out=$work/$c/$f
    bench/split_lp.sh "$real/$c/dirs.lp" "$out" "$f"
    $ptm fit "$out/train.lp" --images "$real/$c" -o "$out/model.exr" --report "$out/fit.json" --quiet
    kinds+=("$(jq -r '.basis' "$out/fit.json")")
    dbs+=("$($ptm evaluate "$out/model.exr" "$out/heldout.lp" --images "$real/$c" |
      sed -nE 's/.*mean of the per-light PSNRs ([-0-9.]+) dB.*/\1/p')")
  done
  common=$(printf '%s\n' "${kinds[@]}" | sort | uniq -c | sort -rn | head -1 | awk '{print $2 " (" $1 " of 8)"}')
  echo "| $c | ${kinds[*]} | $common | ${dbs[*]} |"
done
