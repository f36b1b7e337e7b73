#!/usr/bin/env bash
# Run ON THE DEVICE MACHINE (NVIDIA GPU) with .gpu/ carried (see prepare.sh). Runs the paper sweep
# (config/bench/paper.json: 768^2, 32 layers, 50 steps, shading 0/4/16/64, shadow, AO; overhead up to
# 1512^2 x 96 layers) through Vulkan on the NVIDIA driver, within a time limit, and leaves the
# results in $OUT (or out/gpu), then, when the shared data was carried, a shortened fidelity sweep
# (config/bench/fidelity.json), the default path's speed sweep (config/bench/speed.json: hybrid
# against layers), the skull surface over the head CT with and without the mesh, and deferred shading
# against the casts in step. Budget: under 9 minutes.
set -uo pipefail
cd "$(dirname "$0")/../.."
out="${OUT:-out/gpu}"
mkdir -p "$out"
for f in .gpu/deb/*.deb; do dpkg -x "$f" /; done
ldconfig
export LD_LIBRARY_PATH="$PWD/.gpu/lib:${LD_LIBRARY_PATH:-}"
if [ -f /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json ]; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
fi
nvidia-smi --query-gpu=name,driver_version,clocks.max.sm --format=csv > "$out/gpu.txt" 2>&1 || true
# The sweep; a short render in the default mode (hybrid) first proves the device works and names it,
# a fused one that fused mode works with the device's subgroups.
timeout 60 .gpu/bin/stereocast-render --hmd paper --width 768 --height 768 --out "$out/render" 2>&1 | tee "$out/render.log"
timeout 30 .gpu/bin/stereocast-render --mode fused --subpixel --hmd paper --width 768 --height 768 \
  --out "$out/fused" 2>&1 | tee "$out/fused.log"
# The rows, the required subgroup size and the span the device got (fused_workgroup, fused_span).
cp "$out/fused/summary.json" "$out/fused_summary.json" 2>/dev/null
timeout 240 .gpu/bin/stereocast-profile paper --out "$out/paper" 2>&1 | tail -40 | tee "$out/profile.log"
rc=${PIPESTATUS[0]}
# The fidelity sweep (issue 11): Vive profile at 540x600 and 1080x1200, every shared CT and MRI with
# the shared data carried as .gpu/shared/data (prepare.sh), 8 of the 50 steps so it fits the budget.
if [ -d .gpu/shared/data ]; then
  case "$out" in /*) abs="$out" ;; *) abs="$PWD/$out" ;; esac
  (cd .gpu/run && timeout 120 ../bin/stereocast-profile fidelity --frames 8 --out "$abs/fidelity" 2>&1 | tail -60) \
    | tee "$out/fidelity.log"
  cp "$out/fidelity/summary.json" "$out/fidelity_summary.json" 2>/dev/null
  (cd .gpu/run && timeout 90 ../bin/stereocast-profile speed --out "$abs/speed" 2>&1 | tail -20) \
    | tee "$out/speed.log"
  cp "$out/speed/summary.json" "$out/speed_summary.json" 2>/dev/null
  # Surfaces (issue 13): the skull over the head CT at the Vive size, with and without the mesh;
  # on a GPU t_mesh_ms is the surface pass on the GPU's own clock.
  ct=.gpu/shared/data/ct_head_invesalius_0051/ct0051_head_256x256x108_int16.nhdr
  for variant in mesh none; do
    extra=""; [ "$variant" = mesh ] && extra="--mesh .gpu/shared/data/meshes/ct0051_skull.glb"
    timeout 60 .gpu/bin/stereocast-render "$ct" --tf ct-soft-tissue-hu $extra --frames 5 --repeat 3 \
      --quiet --out "$out/skull_$variant" 2>&1 | tee "$out/skull_$variant.log"
    cp "$out/skull_$variant/summary.json" "$out/skull_${variant}_summary.json" 2>/dev/null
  done
  # Deferred shading against the casts in step (docs/notes-2.md §33), alternating, same image: does
  # a GPU's SIMD gain from it as llvmpipe's does?
  for run in 1 2; do
    for variant in deferred instep; do
      flag=0; [ "$variant" = instep ] && flag=1
      STEREOCAST_SHADE_IN_STEP=$flag timeout 30 .gpu/bin/stereocast-render "$ct" --tf ct-bone-hu \
        --hmd paper --width 512 --height 512 --shading random --shading-samples 16 --angle 30 --repeat 3 \
        --quiet --out "$out/shade_${variant}_$run" 2>&1 | tee "$out/shade_${variant}_$run.log"
      cp "$out/shade_${variant}_$run/summary.json" "$out/shade_${variant}_${run}_summary.json" 2>/dev/null
    done
  done
fi
# Only files two levels down come back: flatten the sweep's outputs.
for f in summary.json summary.csv overhead.csv; do cp "$out/paper/$f" "$out/paper_$f" 2>/dev/null; done
exit "$rc"
