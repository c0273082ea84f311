#!/usr/bin/env bash
# Held-out relighting on the real RTI captures in ../shared/data/real-captures (realrti-item1,
# item3, item9), with the protocol of their README: every 8th light (index 3, 11, 19, ...) left
# out of the fit, each model relit at those lights, PSNR over all pixels of the 8-bit images,
# the mean over the held-out lights. Each row is one `ptm fit` setting (FITS below; add your
# own with FITS="name:args;name:args"); prints a markdown table with the fits' seconds and
# each model's values a pixel (`ptm info`: bytes a pixel at 8 bits, before image compression).
# Skips (exit 0) when the folder is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
ptm=${PTM:-build/bin/ptm}
real=${REAL:-../shared/data/real-captures}
work=${WORK:-/tmp/ptmkit-bench-real}
captures=${CAPTURES:-realrti-item1 realrti-item3 realrti-item9}
default_fits="auto (code values):--fit-space code;auto (linear light):--fit-space linear;ptm .exr (code):--basis ptm --fit-space code;ptm .exr (linear):--basis ptm --fit-space linear;hsh9 (code):--basis hsh9 --fit-space code;hsh9 (linear):--basis hsh9 --fit-space linear;hsh16 (code):--basis hsh16 --fit-space code;hsh16 (linear):--basis hsh16 --fit-space linear;default .ptm:-o.ptm;default .rti:-o.rti"
fits=${FITS:-$default_fits}
if [ ! -d "$real" ]; then
  echo "real_captures: $real is absent; nothing to measure"
  exit 0
fi
mkdir -p "$work"
# The split: train.lp and heldout.lp beside the photographs' folder (names resolve by basename).
split() { bench/split_lp.sh "$real/$1/dirs.lp" "$work/$1"; }  # capture
declare -A result seconds values
IFS=';' read -r -a settings <<< "$fits"
for c in $captures; do
  split "$c"
  for s in "${settings[@]}"; do
    name=${s%%:*}
    args=${s#*:}
    ext=.exr
    case "$args" in -o.ptm*) ext=.ptm; args=${args#-o.ptm} ;; -o.rti*) ext=.rti; args=${args#-o.rti} ;; esac
    key=$(echo "$name" | tr -c 'a-zA-Z0-9\n' '_')
    model=$work/$c/$key$ext
    start=$(date +%s.%N)
    # shellcheck disable=SC2086
    $ptm fit "$work/$c/train.lp" --images "$real/$c" -o "$model" --quiet $args
    end=$(date +%s.%N)
    seconds[$c,$name]=$(echo "$end - $start" | bc)
    values[$name]=$($ptm info "$model" | sed -nE 's/^ *([0-9]+) values a pixel.*/\1/p')
    result[$c,$name]=$($ptm evaluate "$model" "$work/$c/heldout.lp" --images "$real/$c" |
      sed -nE 's/.*mean of the per-light PSNRs ([-0-9.]+) dB.*/\1/p')
  done
done
header="| fit | values a pixel |"
rule="|---|---|"
for c in $captures; do header="$header $c dB (s) |"; rule="$rule---|"; done
echo "$header"
echo "$rule"
for s in "${settings[@]}"; do
  name=${s%%:*}
  line="| $name | ${values[$name]} |"
  for c in $captures; do line="$line ${result[$c,$name]} (${seconds[$c,$name]%.*}.${seconds[$c,$name]#*.}) |"; done
  echo "$line" | sed -E 's/\(([0-9]*)\.([0-9]{2})[0-9]*\)/(\1.\2)/g'
done
