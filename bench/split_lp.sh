#!/usr/bin/env bash
# The real captures' protocol (../shared/data/real-captures/README.md): every 8th light, from
# OFFSET (default 3: indices 3, 11, 19, ...), held out of an .lp. Writes OUT/train.lp and
# OUT/heldout.lp (names resolve by basename, beside the photographs' folder).
# Usage: bench/split_lp.sh DIRS_LP OUT [OFFSET]
set -euo pipefail
mkdir -p "$2"
awk -v tr="$2/train.lp" -v ho="$2/heldout.lp" -v f="${3:-3}" 'NR == 1 { next } NF >= 4 {
    i = NR - 2; line[i] = $0; n = i + 1 }
  END { nt = 0; nh = 0
    for (i = 0; i < n; ++i) if (i % 8 == f) nh++; else nt++
    print nt > tr; print nh > ho
    for (i = 0; i < n; ++i) print line[i] > (i % 8 == f ? ho : tr) }' "$1"
