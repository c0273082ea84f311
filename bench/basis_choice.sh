#!/usr/bin/env bash
# The basis `ptm fit` chooses (--basis auto) on every sample scene (samples/*.json), as simulated
# and re-encoded as JPEG q95, with this build and with another (PTM_OLD, e.g. a build of the
# commit before a change to the selection): the scene, the basis and the leave-one-out RMS of
# each basis per binary, and whether the choices agree. Turntable captures, which need
# registering before `ptm fit` takes their manifest, are fitted to the simulator's
# object-frame lights (truth/lights_object.lp) on the unregistered photographs: not a
# meaningful model, but the same selection inputs for both binaries.
# Usage: PTM_OLD=/path/to/old/ptm bench/basis_choice.sh [WORKDIR]   (default /tmp/ptmkit-bench-basis)
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/ptmkit-bench-basis}
new=${PTM:-build/bin/ptm}
old=${PTM_OLD:?set PTM_OLD to the ptm binary to compare with}
mkdir -p "$work"
differ=0
printf '| scene | encoding | basis (new) | basis (old) | LOO RMS ptm/hsh4/hsh9/hsh16 (new) | (old) |\n|---|---|---|---|---|---|\n'
for scene in samples/*.json; do
  name=$(basename "$scene" .json)
  for enc in native jpeg; do
    dir="$work/$name-$enc"
    if [ ! -f "$dir/capture/capture.json" ]; then
      if [ "$enc" = jpeg ]; then
        jq '.output = {"format": "jpeg", "quality": 95}' "$scene" > "$work/$name-jpeg.json"
        src="$work/$name-jpeg.json"
      else
        src=$scene
      fi
      $new simulate "$src" -o "$dir/capture" --quiet > /dev/null 2>&1
    fi
    input=("$dir/capture/capture.json")
    if grep -q '"turntable"' "$dir/capture/capture.json" && [ -f "$dir/capture/truth/lights_object.lp" ]; then
      input=("$dir/capture/truth/lights_object.lp" --images "$dir/capture/images")
    fi
    row=()
    for bin in "$new" "$old"; do
      tag=$([ "$bin" = "$new" ] && echo new || echo old)
      if ! $bin fit "${input[@]}" -o "$dir/$tag.ptm.exr" --report "$dir/$tag.json" --quiet \
          > "$dir/$tag.log" 2>&1; then
        row+=("skipped ($(head -c 80 "$dir/$tag.log" | tr '\n|' '  '))" "")
        continue
      fi
      rm -f "$dir/$tag.ptm.exr"
      row+=("$(jq -r '.basis' "$dir/$tag.json")"
            "$(jq -r '[.basis_selection[] | (.loo_rmse * 1e6 | round / 1e6 | tostring)] | join(" / ")' "$dir/$tag.json")")
    done
    printf '| %s | %s | %s | %s | %s | %s |\n' "$name" "$enc" "${row[0]}" "${row[2]}" "${row[1]}" "${row[3]}"
    if [ "${row[0]}" != "${row[2]}" ]; then differ=$((differ + 1)); fi
  done
done
echo
echo "choices that differ: $differ"
