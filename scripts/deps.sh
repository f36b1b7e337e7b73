#!/usr/bin/env bash
# Installs the Debian 12 packages stereocast needs, and only those that are missing.
# Usage: scripts/deps.sh [build|test]   (test adds what the suite needs beyond the build)
set -euo pipefail
want=(cmake ninja-build g++ pkg-config
      libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers glslang-tools
      libglm-dev libglfw3-dev libopenexr-dev nlohmann-json3-dev libstb-dev
      libcli11-dev zlib1g-dev libteem-dev libnifti2-dev libznz-dev libgdcm-dev libtinygltf-dev libimgui-dev)
if [[ "${1:-build}" == test ]]; then
  want+=(libgtest-dev xvfb xauth xdotool clang-format python3)
fi
missing=()
for p in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "stereocast: installing missing packages: ${missing[*]}"
  sudo=""
  [[ $(id -u) -ne 0 ]] && sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
