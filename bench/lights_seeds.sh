#!/usr/bin/env bash
# Whether `ptm lights`' stated deviations are honest over many captures, not one (issue 23): a
# capture's lights share one draw of the circle's error (and of the lobe's model error), so
# their mean err / sigma over one capture is one sample, which for an honest deviation often
# falls outside 0.67-1.5 by chance. Each scene is simulated with SEEDS different seeds (noise,
# texture and every random effect drawn anew) and its spheres moved by a sub-pixel phase of the
# seed (the lights and the spheres' sizes the same), its lights
# found with the true circles as hints (exact) and with none (detect), and err / sigma taken per
# seed (lights_tool score: the mean over ok lights of the angle to the truth over the stated
# deviation). Prints per scene and mode the per-seed ratios, their median, the pooled ratio
# (over every ok light of every seed) and how many seeds fall inside 0.67-1.5. Target: the
# pooled ratio within 0.67-1.5 (docs/lights.md).
# Usage: SEEDS="1 2 3 4 5 6" SCENES="small_spheres sphere ..." bench/lights_seeds.sh
# Scenes: the samples/*.json names, NAME_jpeg / NAME_blur for their JPEG q95 and 1 px blur
# variants (as bench/lights_real.sh makes them), and broad_noise / big (bench/lights_accuracy.sh's
# variants of the sphere sample). PTM=path/to/ptm overrides build/bin/ptm.
set -uo pipefail
cd "$(dirname "$0")/.."
work=${WORK:-/tmp/ptmkit-bench-lights-seeds}
ptm=${PTM:-build/bin/ptm}
tool=${LIGHTS_TOOL:-$(dirname "$ptm")/lights_tool}
seeds=${SEEDS:-1 2 3 4 5 6 7 8}
scenes=${SCENES:-sphere broad_noise big small_spheres small_spheres_jpeg small_spheres_blur chrome_ball chrome_ball_jpeg chrome_ball_blur border_spheres border_spheres_jpeg border_spheres_blur}
mkdir -p "$work"
echo "| scene | hint | err / sigma per seed | median | pooled | seeds in 0.67-1.5 | ok lights |"
echo "|---|---|---|---|---|---|---|"
for s in $scenes; do
  base=${s%_jpeg}; base=${base%_blur}
  extra=()
  case $s in
    *_jpeg) extra=('output={"format": "jpeg", "quality": 95, "bit_depth": null}') ;;
    *_blur) extra=('blur={"sigma_px": 1}') ;;
    # bench/lights_accuracy.sh's variants of samples/sphere.json.
    broad_noise) base=sphere
      extra=('spheres=[{"center_px": [362, 36], "radius_px": 30, "exponent": 100, "strength": 0.6}]' 'noise={"sigma": 0.01}') ;;
    big) base=sphere
      extra=('image={"width": 2048, "height": 2048}' 'lights={"type": "spiral", "count": 12, "min_elevation_deg": 15, "max_elevation_deg": 75}'
             'heldout_lights=null' 'spheres=[{"center_px": [1500, 400], "radius_px": 30}]') ;;
  esac
  for mode in exact none; do
    ratios=(); pooled_sum=0; pooled_n=0; inside=0
    for seed in $seeds; do
      d=$work/$s/$seed
      scene=$d.json
      mkdir -p "$d"
      # The seed, and each sphere's centre moved by a sub-pixel phase of it (the circle's error
      # depends on where the rim falls on the pixel grid): golden-ratio steps within 1 px,
      # toward the image's middle (a ball cut by the border keeps its centre inside).
      $tool variant "samples/$base.json" "$d.base.json" "seed=$seed" "${extra[@]}" > /dev/null
      jq --argjson k "$seed" '(.image.width / 2) as $mx | (.image.height / 2) as $my |
          .spheres |= map(.center_px = [
            .center_px[0] + ($k * 0.6180339887 | . - floor) * (if .center_px[0] < $mx then 1 else -1 end),
            .center_px[1] + ($k * 0.7548776662 | . - floor) * (if .center_px[1] < $my then 1 else -1 end)])' \
        "$d.base.json" > "$scene"
      if ! cmp -s "$scene" "$d/simulated.json"; then  # Simulated once per scene file.
        rm -rf "$d/sim"
        $ptm simulate "$scene" -o "$d/sim" --quiet > /dev/null ||
          { echo "simulate $s seed $seed failed" >&2; exit 1; }
        cp "$scene" "$d/simulated.json"
      fi
      case $mode in
        exact) args=$($tool hints "$scene") ;;
        none) args="--detect" ;;
      esac
      rm -rf "$d/$mode"
      # shellcheck disable=SC2086
      $ptm lights "$d/sim/capture.json" -o "$d/$mode" --quiet --no-overlays $args 2> "$d/$mode.stderr"
      code=$?
      # Exit 3 (lights refused) still writes lights.json; other failures show as "exitN".
      if [ ! -f "$d/$mode/lights.json" ]; then ratios+=("exit$code"); continue; fi
      read -r _ _ _ ok _ _ _ _ _ ratio < <($tool score "$d/$mode/lights.json" "$scene" "$d/sim/truth/lights_camera.lp")
      ratios+=("$ratio")
      if [ "$ratio" != - ]; then
        pooled_sum=$(awk -v a="$pooled_sum" -v r="$ratio" -v n="$ok" 'BEGIN { print a + r * n }')
        pooled_n=$((pooled_n + ok))
        inside=$((inside + $(awk -v r="$ratio" 'BEGIN { print (r >= 0.67 && r <= 1.5) }')))
      fi
    done
    median=$(printf '%s\n' "${ratios[@]}" | grep -E '^[0-9.]+$' | sort -g |
      awk '{ v[NR] = $1 } END { if (NR == 0) print "-"; else if (NR % 2) print v[(NR + 1) / 2]; else printf "%.3f\n", (v[NR / 2] + v[NR / 2 + 1]) / 2 }')
    pooled=$(awk -v a="$pooled_sum" -v n="$pooled_n" 'BEGIN { if (n > 0) printf "%.3f", a / n; else print "-" }')
    echo "| $s | $mode | ${ratios[*]} | $median | $pooled | $inside / $(echo $seeds | wc -w) | $pooled_n |"
  done
done
