#!/usr/bin/env bash
# The style .clang-format states, enforced: C++ sources and the shared GLSL/C++ headers formatted by
# Debian's clang-format (14), and GLSL kept within the same 110 columns (clang-format has no GLSL
# mode, so the shaders are wrapped by hand). Exit 1 with the offending files listed.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format >/dev/null || { echo "check_format: clang-format is not installed (scripts/deps.sh test)"; exit 1; }
mapfile -t cxx < <(git ls-files '*.cpp' '*.hpp' 'shaders/*.h')
status=0
if ! clang-format --dry-run --Werror "${cxx[@]}" 2>/tmp/stereocast-format.log; then
  grep -o '^[^:]*:[0-9]*' /tmp/stereocast-format.log | sort -u | head -40
  echo "check_format: run  clang-format -i \$(git ls-files '*.cpp' '*.hpp' 'shaders/*.h')"
  status=1
fi
mapfile -t glsl < <(git ls-files '*.comp' '*.vert' '*.frag' '*.glsl')
if awk 'length > 110 { print FILENAME ":" FNR ": " length " columns"; bad = 1 } END { exit bad }' "${glsl[@]}"; then :; else
  status=1
fi
[[ $status == 0 ]] && echo "check_format: ${#cxx[@]} C++ files and ${#glsl[@]} GLSL files keep the style"
exit $status
