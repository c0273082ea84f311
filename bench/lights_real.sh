#!/usr/bin/env bash
# Lights on spheres as real photographs show them (issue 11): the simulator's chrome ball
# (faint rim, dark backdrop, table edge, window, floor, stand, flare, response), two small
# glossy spheres by the top corners, and balls cut by the image border. Each scene four ways:
# the true circles as hints (--sphere), rough hints (centre 5 px off, radius 5% large, given
# with --hint-tolerance 5,5%), no hint (--detect), and the true circles with --no-refine
# (closed: the closed form alone, whose checks must catch what the refinement would have).
# Per run: spheres found, their worst centre and radius errors (% of the radius), the `ok`
# lights' mean and worst error against truth/lights_camera.lp, how many `ok` lights are more
# than 5 degrees off (target: none), and the exit code. Targets: centre and radius within 2%;
# lights 0.5 / 1.5 deg (radius >= 20 px), 1 / 3 deg below.
# Then the real chrome ball of ../shared/data/real-captures/chrome-ball (issue 23; skipped when
# absent; REAL=0 skips it, REAL=only runs it alone): the mask's circle as the hint, rough (the
# same offsets as above), no hint, and the mask's circle with --no-refine; its reference lights
# are a measurement good to about 3 degrees. Targets: hinted, all 12 ok within 3.5 / 9.5 deg;
# no hint, the centre within 3 px and the radius within 3% of the mask's.
# Writes markdown tables to stdout. PTM=path/to/ptm overrides build/bin/ptm.
set -uo pipefail
cd "$(dirname "$0")/.."
work=${WORK:-/tmp/ptmkit-bench-lights-real}
ptm=${PTM:-build/bin/ptm}
tool=${LIGHTS_TOOL:-$(dirname "$ptm")/lights_tool}
mkdir -p "$work"

# Variants of samples/chrome_ball.json, one effect at a time on a plain chrome ball (a dark
# backdrop, a dim room with a window), then the sample with all of them.
ball='"center_px": [200, 140], "radius_px": 100, "material": "chrome"'
backdrop='"backdrop": {"radius_px": 260, "color": [0.004, 0.004, 0.004]'
plain=("spheres=[{$ball, $backdrop}}]" 'flare=null' 'response=null' 'vignetting=null' 'noise=null'
  'environment={"room_color": [0.02, 0.02, 0.022], "room_gradient": 0.5, "floor": null}')
variant() { local name=$1 && shift; $tool variant samples/chrome_ball.json "$work/$name.json" "$@"; }
variant chrome_plain "${plain[@]}"
variant chrome_floor "${plain[@]}" 'environment={"floor": {"elevation_deg": -15, "color": [0.07, 0.06, 0.05]}}'
variant chrome_table "${plain[@]}" "spheres=[{$ball, $backdrop, \"table_y_px\": 205, \"table_color\": [0.02, 0.018, 0.015]}}]"
variant chrome_stand "${plain[@]}" "spheres=[{$ball, $backdrop}, \"stand\": {\"width_px\": 26, \"color\": [0.012, 0.012, 0.012]}}]"
variant chrome_flare "${plain[@]}" 'flare={"threshold": 1, "bloom_radius_px": 3, "bloom_strength": 0.06, "star_points": 6, "star_length_px": 45, "star_strength": 0.08, "star_angle_deg": 15}'
variant chrome_camera "${plain[@]}" 'response={"knee": 0.6}' 'vignetting={"strength": 0.2}' 'noise={"sigma": 0.002}'
for s in chrome_ball small_spheres border_spheres; do cp "samples/$s.json" "$work/$s.json"; done
# A dark room and a cheap lens (tests/lights/real_spheres_test.cpp): a radius-90 chrome ball in
# 512x340, the rim 2-3 levels up, 12 lights, a 1.3 px blur, JPEG 75.
variant chrome_dark 'image={"width": 512, "height": 340}' 'seed=12' \
  'lights={"type": "spiral", "count": 12, "min_elevation_deg": 20, "max_elevation_deg": 70}' \
  "spheres=[{\"center_px\": [300, 150], \"radius_px\": 90, \"material\": \"chrome\", \"backdrop\": {\"radius_px\": 260, \"color\": [0.003, 0.003, 0.003], \"table_y_px\": 205, \"table_color\": [0.02, 0.018, 0.015]}, \"stand\": {\"width_px\": 26, \"color\": [0.012, 0.012, 0.012]}}]" \
  'environment={"room_color": [0.012, 0.012, 0.013]}' \
  'output={"format": "jpeg", "quality": 75, "bit_depth": null}' 'blur={"sigma_px": 1.3}'
# The three samples as a camera's JPEG (quality 95, 4:2:0): the rim and highlights carry its
# block and ringing errors, the same in every image wherever the scene does not change.
jpeg='output={"format": "jpeg", "quality": 95, "bit_depth": null}'
for s in chrome_ball small_spheres border_spheres; do
  $tool variant "samples/$s.json" "$work/${s}_jpeg.json" "$jpeg"
  # And through a lens that draws an edge over a pixel or two (blur sigma 1 px).
  $tool variant "samples/$s.json" "$work/${s}_blur.json" 'blur={"sigma_px": 1}'
done

real_chrome() {
  local src=${SHARED:-../shared}/data/real-captures/chrome-ball d=$work/real_chrome
  [ -f "$src/reference_lights.txt" ] || { echo "($src absent: the real chrome ball skipped)"; return; }
  mkdir -p "$d"
  read -r cx cy r < <($tool mask-circle "$src/mask.png")
  printf '{"spheres": [{"center_px": [%s, %s], "radius_px": %s}]}\n' "$cx" "$cy" "$r" > "$d/scene.json"
  awk 'BEGIN { print 12 } { printf "%02d.png %s %s %s\n", NR - 1, $1, $2, $3 }' \
    "$src/reference_lights.txt" > "$d/reference.lp"
  $ptm capture "$src"/[0-9][0-9].png -o "$d/capture.json" --quiet || { echo "capture failed" >&2; exit 1; }
  echo
  echo "The real chrome ball (mask circle $cx, $cy, $r):"
  echo
  echo "| hint | exit | circle used | centre px / radius % off the mask's | ok / images | suspect | mean / worst deg | ok > 5 deg | err / sigma |"
  echo "|---|---|---|---|---|---|---|---|---|"
  for mode in exact rough none closed; do
    case $mode in
      exact) args="--sphere $cx,$cy,$r" ;;
      rough) args="--sphere $(awk -v x="$cx" -v y="$cy" -v r="$r" 'BEGIN { printf "%.3f,%.3f,%.3f", x + 3.5355, y - 3.5355, r * 1.05 }') --hint-tolerance 5,5%" ;;
      none) args="--detect" ;;
      closed) args="--sphere $cx,$cy,$r --no-refine" ;;
    esac
    out=$d/$mode
    rm -rf "$out"
    # shellcheck disable=SC2086
    $ptm lights "$d/capture.json" -o "$out" --quiet $args 2> "$out.stderr"
    code=$?
    if [ -f "$out/lights.json" ]; then
      read -r _ cpct rpct ok mean worst bad images suspect ratio < <($tool score "$out/lights.json" "$d/scene.json" "$d/reference.lp")
      circle=$($tool circles "$out/lights.json")
      printf "| %s | %d | %s | %s / %s | %s / %s | %s | %s / %s | %s | %s |\n" "$mode" "$code" "$circle" \
        "$(awk -v p="$cpct" -v r="$r" 'BEGIN { printf "%.2f", p * r / 100 }')" "$rpct" "$ok" "$images" "$suspect" "$mean" "$worst" "$bad" "$ratio"
    else
      printf "| %s | %d | %s | - | - | - | - | - | - |\n" "$mode" "$code" "$(tail -c 120 "$out.stderr" | tr '\n|' '  ')"
    fi
  done
}
if [ "${REAL:-1}" = only ]; then real_chrome; exit 0; fi

echo "| scene | hint | exit | spheres | centre / radius err % | ok / images | suspect | mean / worst deg | ok > 5 deg | err / sigma |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for s in ${SCENES:-chrome_plain chrome_floor chrome_table chrome_stand chrome_flare chrome_camera chrome_ball small_spheres border_spheres chrome_ball_jpeg small_spheres_jpeg border_spheres_jpeg chrome_ball_blur small_spheres_blur border_spheres_blur chrome_dark}; do
  d=$work/$s
  scene=$work/$s.json
  $ptm simulate "$scene" -o "$d/sim" --quiet > /dev/null || { echo "simulate $s failed" >&2; exit 1; }
  for mode in exact rough none closed; do
    case $mode in
      exact) args=$($tool hints "$scene") ;;
      rough) args="$($tool hints "$scene" 3.5355 -3.5355 0.05) --hint-tolerance 5,5%" ;;
      none) args="--detect" ;;
      closed) args="$($tool hints "$scene") --no-refine" ;;
    esac
    out=$d/$mode
    rm -rf "$out"
    # shellcheck disable=SC2086
    $ptm lights "$d/sim/capture.json" -o "$out" --quiet $args 2> "$out.stderr"
    code=$?
    if [ -f "$out/lights.json" ]; then
      read -r found cpct rpct ok mean worst bad images suspect ratio < <($tool score "$out/lights.json" "$scene" "$d/sim/truth/lights_camera.lp")
      printf "| %s | %s | %d | %s | %s / %s | %s / %s | %s | %s / %s | %s | %s |\n" "$s" "$mode" "$code" "$found" "$cpct" "$rpct" \
        "$ok" "$images" "$suspect" "$mean" "$worst" "$bad" "$ratio"
    else
      printf "| %s | %s | %d | %s | - | - | - | - | - | - |\n" "$s" "$mode" "$code" "$(tail -c 120 "$out.stderr" | tr '\n|' '  ')"
    fi
  done
done
[ "${REAL:-1}" = 0 ] || real_chrome
