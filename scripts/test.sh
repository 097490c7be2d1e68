#!/usr/bin/env bash
# Installs, builds and runs every test: the format check, the whole CTest suite (unit, gl,
# golden, stability, protocol, fault, package, python) on Mesa llvmpipe with every backend
# required, then the unit, gl, stability and protocol tiers again under ASan + UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/check-format.sh

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build
export SHADEPIPE_REQUIRE_GL=1
ctest --test-dir build --output-on-failure -j2

# Sanitizers. Leak checking is off because Mesa's llvmpipe keeps JIT and driver state alive
# until exit (see SECURITY.md); every other ASan and UBSan check is on and fatal.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DSHADEPIPE_SANITIZE=ON \
  -DSHADEPIPE_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan
ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j2 -L 'unit|gl|stability|protocol'
