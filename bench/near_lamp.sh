#!/usr/bin/env bash
# Near lamps and uneven flash (issue 13 targets): held-out relighting of the near_lamp sample's
# scene, through `ptm lights` and `ptm fit` as a user runs them, against the same scene with
# distant lights of constant power; fit time and peak memory against that scene's fit.
#   target: lamp at 2 and at 1 image widths, 10% power jitter: PSNR within 0.5 dB of the
#   distant scene's (after one global gain: `ptm evaluate --fit-gain`); fit wall time within 2x
#   and peak memory no more than the distant fit's.
# Every variant is the near_lamp scene (samples/near_lamp.json) with one thing changed; the hard
# cases (0.75 widths, 30% jitter, one sphere, a grey card, a white card that clips) are rows too.
# Usage: bench/near_lamp.sh [WORKDIR]   (REPEAT=3: fit timing rounds, medians;
#   SCENE=samples/near_lamp_srgb.json: the same rows on what a camera writes, issue 21)
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/ptmkit-bench-near}
repeat=${REPEAT:-3}
export SCENE=${SCENE:-samples/near_lamp.json}
ptm=$PWD/build/bin/ptm
mkdir -p "$work"

# variant name | scene edit (python on dict s) | extra fit options
variants=(
  "distant, constant power|s.pop('near_lamp'); s.pop('flash')|"
  "2 widths, 10% jitter|pass|"
  "1 width, 10% jitter|s['near_lamp']['distance_px'] = 400|"
  "0.75 widths, 10% jitter|s['near_lamp']['distance_px'] = 300|"
  "2 widths, 30% jitter|s['flash']['power_sigma'] = 0.3|"
  "2 widths, 10%, power from the object only|pass|--power object"
  "2 widths, 10%, grey card marked|card(0.5)|--reference 10,90,50,50"
  "2 widths, 10%, white card that clips|card(1.0)|--reference 10,90,50,50"
  "2 widths, 10%, one sphere|s['spheres'] = s['spheres'][:1]|"
  "2 widths, 10%, one sphere, --dome-diameter 4|s['spheres'] = s['spheres'][:1]|--dome-diameter 4"
  "2 widths, 10%, no power normalisation|pass|--no-power-normalise"
  "2 widths, 10%, as fitted before (distant, power 1)|pass|--no-power-normalise --ignore-positions"
)

scene() {  # scene FILE EDIT
  python3 - "$1" "$2" <<'EOF'
import json, sys
import os
s = json.load(open(os.environ['SCENE']))
def card(v):
    s['albedo']['regions'].append({"shape": "rect", "min_px": [10, 90], "max_px": [60, 140], "color": [v, v, v]})
exec(sys.argv[2])
json.dump(s, open(sys.argv[1], 'w'), indent=1)
EOF
}

median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

printf '| capture | held-out PSNR | vs distant | fit s (median of %s) | vs distant | peak MiB | power error | lamp error px |\n' "$repeat"
printf '|---|---|---|---|---|---|---|---|\n'
base_psnr=""; base_time=""
i=0
for v in "${variants[@]}"; do
  IFS='|' read -r name edit extra <<<"$v"
  d="$work/v$i"; i=$((i + 1))
  rm -rf "$d"; mkdir -p "$d"
  scene "$d/scene.json" "$edit"
  $ptm simulate "$d/scene.json" -o "$d/sim" --quiet > /dev/null
  $ptm lights "$d/sim/capture.json" -o "$d/lights" --quiet 2> "$d/lights.err" || true
  manifest="$d/lights/capture.json"
  if [[ "$extra" == *--ignore-positions* ]]; then  # The manifest as the fit read it before issue 13.
    python3 -c "
import json, sys
c = json.load(open(sys.argv[1]))
for im in c['images']: im.pop('light_position_in_camera', None); im.pop('light_position_in_object', None)
json.dump(c, open(sys.argv[2], 'w'))" "$manifest" "$d/lights/distant.json"
    manifest="$d/lights/distant.json"; extra=${extra/--ignore-positions/}
  fi
  times=(); rss=()
  for r in $(seq "$repeat"); do
    # shellcheck disable=SC2086
    /usr/bin/time -f "%e %M" -o "$d/time.txt" $ptm fit "$manifest" -o "$d/model.exr" --report "$d/fit.json" $extra \
      --quiet 2> "$d/fit.err"
    read -r t m < "$d/time.txt"; times+=("$t"); rss+=("$m")
  done
  t=$(median "${times[@]}"); m=$(median "${rss[@]}")
  psnr=$($ptm evaluate "$d/model.exr" "$d/sim/truth/heldout.lp" --fit-gain --json "$d/eval.json" \
         | sed -E 's/.*PSNR ([0-9.]+) dB.*/\1/')
  errors=$(python3 - "$d" <<'EOF'
import json, math, sys
d = sys.argv[1]
try:
    truth = json.load(open(d + '/sim/truth/lamps.json'))
except FileNotFoundError:  # Distant lights of constant power: nothing to compare.
    print('- -')
    sys.exit(0)
fit = json.load(open(d + '/fit.json'))
lights = json.load(open(d + '/lights/capture.json'))
# Power: rms of the log ratio to the truth after one gain; lamp: mean distance of the positions.
p = fit.get('power', {}).get('per_image')
if p and truth['power_sigma'] > 0:
    logs = [math.log(a / b['power']) for a, b in zip(p, truth['images'])]
    m = sum(logs) / len(logs)
    power = '%.2f%%' % (100 * math.sqrt(sum((x - m) ** 2 for x in logs) / len(logs)))
elif truth['power_sigma'] > 0:
    logs = [math.log(b['power']) for b in truth['images']]
    m = sum(logs) / len(logs)
    power = '%.2f%% (none estimated)' % (100 * math.sqrt(sum((x - m) ** 2 for x in logs) / len(logs)))
else:
    power = '-'
dist = [math.dist(a['light_position_in_camera'], b['position_px'])
        for a, b in zip(lights['images'], truth['images']) if 'light_position_in_camera' in a and b.get('position_px')]
print(power, '%.1f' % (sum(dist) / len(dist)) if dist else '-')
EOF
)
  read -r perr lerr <<<"${errors/ (none estimated)/_(none_estimated)}"
  if [ -z "$base_psnr" ]; then base_psnr=$psnr; base_time=$t; fi
  awk -v n="$name" -v p="$psnr" -v bp="$base_psnr" -v t="$t" -v bt="$base_time" -v m="$m" -v pe="${perr//_/ }" -v le="$lerr" \
    'BEGIN {printf "| %s | %.2f dB | %+.2f dB | %.2f | %.2fx | %.0f | %s | %s |\n", n, p, p - bp, t, t / bt, m / 1024, pe, le}'
  grep -h "warning" "$d/lights.err" "$d/fit.err" | sed 's/^/    /' | cut -c1-220 >> "$work/warnings.txt" || true
done
echo
echo "warnings of the runs (lights, fit): $work/warnings.txt"
