#!/usr/bin/env bash
# Installs the Debian 12 packages gridwalk builds and tests with (as root, or through sudo).
# Packages already installed are skipped, so this is cheap to run again.
set -euo pipefail
PACKAGES=(
  cmake make g++ pkg-config
  libopencv-dev libpcl-dev libeigen3-dev liboctomap-dev libyaml-cpp-dev zlib1g-dev
  libsimbody-dev liburdfdom-dev libfcl-dev
  libassimp-dev                  # the URDFs' collision meshes
  libceres-dev                   # the odometry's bundle adjustment
  libcli11-dev nlohmann-json3-dev
  libgtest-dev libbenchmark-dev
  gnuplot-nox fonts-dejavu-core  # the figures
  chromium                       # the report's browser test
)
# The report's 3D view is bundled with npm at build time (Node.js from Debian where none is
# installed yet).
command -v npm >/dev/null 2>&1 || PACKAGES+=(nodejs npm)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  echo "gridwalk: installing ${missing[*]}" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
