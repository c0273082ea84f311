#!/usr/bin/env bash
# Installs every Debian 12 package that ptmkit's build, tests, demo and benchmarks need
# (chromium and chromium-driver: the published site's browser test and benchmark; jq: the
# scale benchmarks' scene).
# Idempotent: packages already present are left alone. Run as root (or with sudo available).
set -euo pipefail

packages=(
  cmake g++ make pkg-config
  libopencv-dev libceres-dev libceres3 libeigen3-dev libjpeg62-turbo-dev libpng-dev zlib1g-dev libtiff-dev
  libopenexr-dev libimath-dev
  libglfw3-dev libglm-dev libepoxy-dev libegl-dev libegl-mesa0 libgl1-mesa-dri libgbm1
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev
  gnuplot-nox xvfb xauth time
  chromium chromium-driver jq
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
