#!/usr/bin/env bash
# Run HERE (the Debian 12 development machine) before lending a GPU machine: builds stereocast and
# gathers what the device machine lacks (its image has CMake and ninja but no Vulkan SDK, glslang or
# OpenEXR): the binaries, the shared libraries they link that are not in a base system, and the Vulkan
# loader/EGL packages the device README names. Everything lands in .gpu/ (git-ignored), which the
# device call carries. Then, on the device:  bash bench/gpu/run.sh   (carry: [".gpu"])
set -euo pipefail
cd "$(dirname "$0")/../.."
./run.sh --help >/dev/null            # installs build dependencies and builds build/bin
rm -rf .gpu && mkdir -p .gpu/bin .gpu/lib .gpu/deb
cp build/bin/stereocast-render build/bin/stereocast-profile .gpu/bin/
# Non-base shared libraries (OpenEXR, Imath, libdeflate, ...); libc, libstdc++ and libm stay the device's.
ldd build/bin/stereocast-profile | awk '/=> \//{print $3}' | grep -vE '/(libc|libm|libpthread|libdl|librt|libgcc_s|libstdc\+\+)\.so' |
  while read -r lib; do cp -L "$lib" .gpu/lib/; done
o='-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 -oDir::State::Lists=/tmp/amd64'
mkdir -p /tmp/amd64/partial
apt-get $o update -qq
(cd .gpu/deb && apt-get $o download libvulkan1 libegl1 libglvnd0 libopengl0 libgl1 libglx0 libgles2 >/dev/null)
# The fidelity sweep's datasets that fit the 64 MiB a device call carries (the chest CT series does
# not), where ../shared/data exists; run.sh runs the sweep from .gpu/run so ../shared/data resolves.
if [ -d ../shared/data ]; then
  mkdir -p .gpu/run .gpu/shared/data
  for d in ct_head_invesalius_0051 ct_head_vtk_headsq mri_brain mri_head_vtk_small microct_walnut engine meshes; do
    cp -r "../shared/data/$d" .gpu/shared/data/
  done
fi
grep -qx '/.gpu/' .git/info/exclude 2>/dev/null || echo '/.gpu/' >> .git/info/exclude
du -sh .gpu
