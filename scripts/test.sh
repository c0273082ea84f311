#!/usr/bin/env bash
# Installs, builds and runs the whole test suite (ctest). Tests that need ../shared/data/real
# skip when it is absent; GLFW window tests run under xvfb-run when it is installed.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cd build
if command -v xvfb-run >/dev/null 2>&1 && [ -z "${DISPLAY:-}" ]; then
  xvfb-run -a ctest --output-on-failure -j"$(nproc)" "$@"
else
  ctest --output-on-failure -j"$(nproc)" "$@"
fi
