#!/usr/bin/env bash
# One command for a fresh Debian 12 machine: install what is missing, build, run the whole suite
# on lavapipe with the Khronos validation layer (synchronization validation on).
set -euo pipefail
cd "$(dirname "$0")"
scripts/deps.sh test
cmake --preset release -DSTEREOCAST_TESTS=ON >/dev/null
cmake --build --preset release
# Tests run offscreen on Mesa's lavapipe so results do not depend on the machine's GPU.
export STEREOCAST_DEVICE="${STEREOCAST_DEVICE:-llvmpipe}"
export LP_NUM_THREADS="${LP_NUM_THREADS:-2}"
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"
