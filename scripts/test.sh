#!/usr/bin/env bash
# Installs, builds and runs every test: the format check and the whole CTest suite (unit, gl,
# golden, stability, protocol, fault, grading, package, python) on Mesa llvmpipe with every
# backend required. (The ASan + UBSan build, -DSHADEPIPE_SANITIZE=ON, is not run here yet:
# its shared-library link fails, see the reliability issue's notes.)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/check-format.sh

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build
export SHADEPIPE_REQUIRE_GL=1
ctest --test-dir build --output-on-failure -j2
