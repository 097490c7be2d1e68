#!/usr/bin/env bash
# Reruns the performance benchmark: builds shadepipe and the floor program, then drives
# `shadepipe serve` with S1 and S2 next to the floor (bench/pipe_bench.py). Results go to
# bench/results/ (results.md, results.json, scaling.png); copy the table into BENCHMARKS.md
# with the date and machine it printed. Usage: bash bench/run_bench.sh [--quick]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
if ! dpkg-query -W -f='${Status}' python3-matplotlib 2>/dev/null | grep -q "install ok installed"; then
  apt-get install -y -qq --no-install-recommends python3-matplotlib >/dev/null
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build --target shadepipe shadepipe_floor
scenes=${SHADEPIPE_SCENES:-../shared/scenes}
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
/usr/bin/python3 bench/pipe_bench.py --bin build/server/shadepipe --floor build/bench/shadepipe_floor \
  --scenes "$scenes" --out bench/results "$@"
