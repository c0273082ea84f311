#!/usr/bin/env bash
# The demo: installs and builds ptmkit, simulates the bundled sample scene, and runs the
# pipeline on it (apps/ptm-pipeline.mk: fit to a native .exr and an RTIViewer .ptm, relit PNGs,
# normals, and the web site of the model), then a specular render and an LRGB .ptm. Prints
# where everything is and how to open the site. Builds only the `ptm` CLI, not the tests.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh ptm
out=${1:-demo-out}
ptm=build/bin/ptm
$ptm simulate samples/demo_srgb.json -o "$out/capture"
make --no-print-directory -f apps/ptm-pipeline.mk CAPTURE="$out/capture/capture.json" OUT="$out" PTM="$ptm" \
  PUBLISH=yes TITLE="ptmkit demo: a simulated relief" CREDIT="Simulated by ptm simulate (samples/demo_srgb.json)"
$ptm fit "$out/capture/capture.json" -o "$out/model_lrgb.ptm" --format lrgb --quiet
$ptm render "$out/model_lrgb.ptm" --light az=45,el=35 -o "$out/relit/ptm_lrgb.png" --quiet
$ptm render "$out/model.exr" --light az=30,el=35 --mode specular -o "$out/relit/specular.png" --quiet
echo
echo "demo: capture in $out/capture, models $out/model.exr (native) and $out/model.ptm (RTIViewer),"
echo "      fit report $out/fit.json, relit images:"
ls -1 "$out/relit" | sed "s|^|        $out/relit/|"
echo "      web site $out/site: serve it and open it in a browser with WebGL2:"
echo "        python3 -m http.server --bind 127.0.0.1 8000 --directory $out/site   # then http://127.0.0.1:8000/"
