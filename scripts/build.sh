#!/usr/bin/env bash
# Installs the dependencies (when missing) and builds ptmkit into build/ (Release):
# everything, or only the targets named (`bash scripts/build.sh ptm`: the CLI alone).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release ${PTM_CMAKE_ARGS:-} >/dev/null
cmake --build build -j"$(nproc)" ${1:+--target "$@"}
