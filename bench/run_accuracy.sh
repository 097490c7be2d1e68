#!/usr/bin/env bash
# Builds shadepipe_accuracy_study, runs the accuracy budget's validation study and plots it.
#
#   bench/run_accuracy.sh OUT_DIR [shadepipe_accuracy_study options...]
#
# Writes OUT_DIR/accuracy_cells.csv (every grid cell), accuracy.csv (every scene and
# budget), accuracy.log (progress), accuracy_summary.txt and accuracy.png (predicted against
# measured error). BUILD_DIR (default build-bench) is the CMake build directory it
# configures and builds in. The study runs under `nice -n 5`.
set -euo pipefail

if [[ $# -lt 1 || $1 == -h || $1 == --help ]]; then
  sed -n '2,9s/^# \{0,1\}//p' "$0"
  exit 2
fi
out=$1
shift

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${BUILD_DIR:-$root/build-bench}
mkdir -p "$out"

if [[ ! -f $build/build.ninja ]]; then
  cmake -G Ninja -S "$root" -B "$build"
fi
ninja -C "$build" shadepipe_accuracy_study

nice -n 5 "$build/bench/shadepipe_accuracy_study" --cells "$out/accuracy_cells.csv" \
  --csv "$out/accuracy.csv" "$@" 2>"$out/accuracy.log" | tee "$out/accuracy_summary.txt"

py=/usr/bin/python3
[[ -x $py ]] || py=python3
"$py" "$root/bench/plot_accuracy.py" "$out/accuracy_cells.csv" "$out/accuracy.csv" \
  "$out/accuracy.png"
