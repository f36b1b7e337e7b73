#!/usr/bin/env bash
# One command for a fresh Debian 12 machine: install what is missing, build, run the default job.
# Extra arguments go to stereocast-render (./run.sh --help lists them).
set -euo pipefail
cd "$(dirname "$0")"
scripts/deps.sh build
cmake --preset release >/dev/null
cmake --build --preset release
exec build/bin/stereocast-render "$@"
