#!/usr/bin/env bash
# The demo: installs and builds ptmkit, simulates the bundled sample scene, fits it, and
# writes relit PNGs. Prints where everything is.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
out=${1:-demo-out}
ptm=build/bin/ptm
$ptm simulate samples/demo.json -o "$out/capture"
$ptm fit "$out/capture/capture.json" -o "$out/model.exr" --report "$out/fit.json" --holdout 4
$ptm fit "$out/capture/capture.json" -o "$out/model.ptm" --quiet
$ptm fit "$out/capture/capture.json" -o "$out/model_lrgb.ptm" --format lrgb --quiet
mkdir -p "$out/relit"
for light in "-0.6,0.3,0.74" "0.6,0.3,0.74" "0,-0.7,0.71" "az=45,el=20"; do
  name=$(printf '%s' "$light" | tr -c 'a-z0-9.-' '_')
  $ptm render "$out/model.exr" --light "$light" -o "$out/relit/native_${name}.png" --quiet
done
$ptm render "$out/model.ptm" --light 0.5,0.3 -o "$out/relit/ptm_rgb.png" --quiet
$ptm render "$out/model_lrgb.ptm" --light 0.5,0.3 -o "$out/relit/ptm_lrgb.png" --quiet
$ptm render "$out/model.exr" --light 0,0,1 --mode normals -o "$out/relit/normals.png" --quiet
$ptm render "$out/model.exr" --light az=30,el=35 --mode specular -o "$out/relit/specular.png" --quiet
echo
echo "demo: capture in $out/capture, models $out/model.exr and $out/model.ptm,"
echo "      fit report $out/fit.json, relit images:"
ls -1 "$out/relit" | sed "s|^|        $out/relit/|"
