#!/usr/bin/env bash
# Installs what mocap needs from Debian 12's packages, only when something is missing.
set -euo pipefail
packages=(build-essential cmake ninja-build pkg-config git
  libmujoco-dev libegl-dev libegl-mesa0 libgl-dev libosmesa6-dev mesa-utils-bin
  libeigen3-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libpng-dev
  libceres-dev libopencv-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libtinygltf-dev python3 clang-14 libclang-rt-14-dev clang-format-14
  libaravis-dev aravis-tools libusb-1.0-0-dev iproute2 util-linux
  liblo-dev liblo-tools libopenmpi-dev openmpi-bin
  libcivetweb-dev chromium)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "mocap: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# Node.js and npm run the Khronos glTF validator (tools/gltf-validator); a machine that already
# has them (another distribution of Node.js) keeps its own.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "mocap: installing nodejs npm"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends nodejs npm
fi
root="$(cd "$(dirname "$0")/.." && pwd)"
if [[ ! -d "$root/tools/gltf-validator/node_modules/gltf-validator" ]]; then
  echo "mocap: installing the glTF validator (npm)"
  npm ci --prefix "$root/tools/gltf-validator" --no-audit --no-fund
fi
# three.js for the viewer's page (copied beside the programs by the build) and playwright-core,
# which drives Debian's chromium in the viewer's browser tests.
if [[ ! -f "$root/tools/web/node_modules/three/build/three.module.js" || ! -d "$root/tools/web/node_modules/playwright-core" ]]; then
  echo "mocap: installing three.js and playwright-core (npm)"
  npm ci --prefix "$root/tools/web" --no-audit --no-fund
fi
