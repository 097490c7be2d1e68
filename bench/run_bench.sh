#!/usr/bin/env bash
# Reruns the performance benchmark end to end: installs what is missing (the build
# dependencies, python3-matplotlib for the plot, and python3-moderngl for the moderngl peer:
# two small packages), builds shadepipe and the floor program, then drives `shadepipe serve`
# with S1 and S2 next to the floor (bench/pipe_bench.py). Prints a Markdown report (date,
# machine, command, the targets as ratios, the split, the scaling tables) to paste into
# BENCHMARKS.md, and writes it with results.json and scaling.png into OUT.
#
#   bash bench/run_bench.sh [--quick] [--no-scaling]
#
# Environment: SHADEPIPE_BUILD_DIR (default build), SHADEPIPE_BENCH_OUT (default
# bench/results), SHADEPIPE_SCENES (default bench/scenes, the canonical S1 and S2).
# VTK is not installed for it (python3-vtk9 is large and its offscreen mode needs Xvfb on
# Debian); the report says so.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${SHADEPIPE_BUILD_DIR:-build}
out=${SHADEPIPE_BENCH_OUT:-bench/results}
scenes=${SHADEPIPE_SCENES:-bench/scenes}

bash scripts/install-deps.sh
extra=()
for p in python3-matplotlib python3-moderngl python3-numpy python3-pil; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || extra+=("$p")
done
if [ ${#extra[@]} -gt 0 ]; then
  echo "run_bench: installing ${extra[*]}" >&2
  if [ "$(id -u)" -ne 0 ]; then sudo=sudo; else sudo=; fi
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
    "${extra[@]}" >/dev/null || echo "run_bench: could not install ${extra[*]}; going on" >&2
fi

cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" --target shadepipe shadepipe_floor
/usr/bin/python3 bench/pipe_bench.py --bin "$build/server/shadepipe" \
  --floor "$build/bench/shadepipe_floor" --scenes "$scenes" --out "$out" \
  --command "bash bench/run_bench.sh${*:+ $*}" "$@"
