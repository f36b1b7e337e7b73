#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) in build-fuzz/ and runs each for SECONDS
# (default 60), seeded from ../shared/data where present. Fork mode keeps a target going past an
# out-of-memory input or a timeout (each is saved as oom-*/timeout-* and counted), so a campaign
# runs its whole time; a crash still stops it. Not part of ./test.sh.
# With FUZZ_RUNS=N a target runs until N executions instead (the campaign; SECONDS then only caps
# it); FUZZ_MAX_LEN and FUZZ_JOBS set -max_len and the parallel jobs. The full log of each target
# goes to build-fuzz/logs/<target>.log.
# Usage: scripts/fuzz.sh [SECONDS] [target ...]   (targets: nrrd nifti dicom metaimage vtk slc raw tf hmd gltf)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"; shift || true
targets=("$@"); [ ${#targets[@]} -gt 0 ] || targets=(nrrd nifti dicom metaimage vtk slc raw tf hmd gltf)
scripts/deps.sh build
for p in clang libfuzzer-14-dev libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing="${missing:-} $p"
done
if [ -n "${missing:-}" ]; then DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing; fi
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTEREOCAST_FUZZ=ON >/dev/null
cmake --build build-fuzz --target fuzz
data=../shared/data
seed() { # target -> seed files
  case "$1" in
    nrrd) ls $data/*/*.nrrd $data/*/*.nhdr 2>/dev/null ;;
    nifti) ls $data/*/*.nii.gz 2>/dev/null ;;
    dicom) ls $data/dicom_single/*.dcm $data/ct_chest_pancreas_dicom/series/1-00[1-3].dcm 2>/dev/null ;;
    metaimage) ls $data/*/*.mhd 2>/dev/null ;;
    vtk) ls $data/*/*.vtk 2>/dev/null ;;
    slc) ls $data/*/*.slc 2>/dev/null ;;
    raw) ls $data/sim_classic/Bucky.raw 2>/dev/null ;;
    tf) ls config/tf/*.json ;;
    hmd) ls config/hmd/*.json ;;
    gltf) ls tests/data/gltf/*.gl* 2>/dev/null ;; # small seeds; the shared skull is 2.4 MB
  esac
}
mkdir -p build-fuzz/findings build-fuzz/logs
runs=""; [ -n "${FUZZ_RUNS:-}" ] && runs="-runs=$FUZZ_RUNS"
max_len="${FUZZ_MAX_LEN:-1048576}" # FUZZ_MAX_LEN: smaller inputs, more executions (DICOM slices are 0.5 MB)
jobs="${FUZZ_JOBS:-1}"              # FUZZ_JOBS: parallel fork-mode jobs (one per core to spare)
for t in "${targets[@]}"; do
  corpus=build-fuzz/corpus/$t; mkdir -p "$corpus"
  for f in $(seed "$t"); do cp -n "$f" "$corpus/" 2>/dev/null || true; done
  echo "== fuzz_$t: ${seconds}s ${runs}"
  # GDCM asserts (aborts) on some malformed files; the product isolates it in a child process, so
  # for this target a crash is saved (crash-*) and replayed through stereocast-render, not a stop.
  extra=""; [ "$t" = dicom ] && extra="-ignore_crashes=1"
  (cd build-fuzz/findings && ASAN_OPTIONS=detect_leaks=0 ../bin/fuzz_$t -max_total_time="$seconds" -rss_limit_mb=2048 \
      -max_len="$max_len" -timeout=10 -fork="$jobs" -ignore_ooms=1 -ignore_timeouts=1 $extra -print_final_stats=1 $runs \
      "../corpus/$t" > "../logs/$t.log" 2>&1; grep -E "^#[0-9]+: cov" "../logs/$t.log" | tail -1
      grep -E "ERROR|SUMMARY|INFO: fuzzed for|Test unit written" "../logs/$t.log" | sort | uniq -c | tail -8 || true)
done
