#!/usr/bin/env bash
# Renders a fixed set of small configurations (every mode, layer init, shading variant, skipping,
# sub-pixel, spans) and prints one SHA-256 per output image. Run it before and after a change that
# must not alter images (a refactor) and diff the two listings:
#   scripts/image_digests.sh build/bin > before.txt; ...; scripts/image_digests.sh build/bin > after.txt
set -euo pipefail
bin="${1:-build/bin}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
export LP_NUM_THREADS="${LP_NUM_THREADS:-2}" STEREOCAST_DEVICE="${STEREOCAST_DEVICE:-llvmpipe}"
configs=(
  "phantom --mode two-pass"
  "phantom --mode layers"
  "phantom --mode layers --layer-init clear"
  "phantom --mode layers --layer-init full-write --angle 40"
  "phantom --mode fused"
  "phantom --mode fused --subpixel --angle 20"
  "phantom --mode fused --no-stereo-ert --fused-span 24"
  "phantom --mode fused --path-correction --shading phong"
  "marschner-lobb --mode layers --shading shadow --angle 10"
  "box --mode layers --shading ao --skip-empty"
  "box --mode fused --shading random --shading-samples 16 --skip-empty"
  "sphere --mode layers --shading random --shading-samples 0"
  "phantom --mode layers --hmd vive --frames 3"
  "marschner-lobb --mode fused --hmd vive --shading phong --angle 70"
  "phantom --mode hybrid --angle 30"
  "phantom --mode hybrid --hmd vive --skip-empty --angle 50"
  "marschner-lobb --mode hybrid --shading phong --angle 15"
  "box --mode hybrid --shading shadow --recast-tolerance 0.02"
)
i=0
for c in "${configs[@]}"; do
  out="$work/$i"
  # shellcheck disable=SC2086
  "$bin/stereocast-render" $c --width 96 --height 80 --reference --quiet --out "$out"
  for f in left.exr right.exr right_reference.exr; do
    printf '%s  %-70s %s\n' "$(sha256sum "$out/$f" | cut -c1-16)" "$c" "$f"
  done
  i=$((i + 1))
done
