#!/usr/bin/env bash
# Fails when a tracked C++ file is not formatted with the root .clang-format.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.cpp' '*.hpp')
[ ${#files[@]} -eq 0 ] && exit 0
if ! clang-format --dry-run --Werror "${files[@]}" 2>/tmp/shadepipe-format.log; then
  grep -m 20 'warning\|error' /tmp/shadepipe-format.log || true
  echo "check-format: run clang-format -i on the files above" >&2
  exit 1
fi
echo "check-format: ${#files[@]} files formatted"
