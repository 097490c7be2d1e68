#!/usr/bin/env bash
# Installs, builds and runs every test (also what CI runs):
#  1. the format check and the whole CTest suite (unit, gl, golden, stability, protocol,
#     fault, grading, reliability, scaleout, accuracy, package, python) in build/ (gcc) on
#     Mesa llvmpipe with every backend required; test code at -O1 (tests/CMakeLists.txt);
#  2. build-asan/ (clang, ASan + UBSan with -fno-sanitize-recover, asserts on): the unit,
#     protocol (grading included, but for its platform bundles and browser report: label
#     grading only; scaleout and accuracy are left to step 1) and stability tiers, the replay of the fuzzers' seeds and regression
#     inputs (label fuzz), then every libFuzzer target for $SHADEPIPE_FUZZ_SECONDS seconds
#     each (default 20), all six at once, so the fuzzing costs about 25 s of wall time and
#     the whole script about 22 minutes on 2 cores from a clean clone, nothing cached
#     (scripts/fuzz.sh, fuzz/README.md; CI's bound is 25).
#     Leak checking is on for the unit tier and the fuzzers, and off where a GL driver is
#     loaded (protocol, stability): Mesa's drivers leak a few allocations per context, from
#     a module that is unloaded before LeakSanitizer can name it, so no suppression can
#     match them. The seed generator runs without leak checking (fuzz/CMakeLists.txt: the
#     tracer dies among OpenImageIO's libraries). No other sanitizer report is suppressed.
# SHADEPIPE_SKIP_SANITIZE=1 stops after step 1.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/check-format.sh

# -g1 (line tables and function names, no variable info): backtraces stay readable, and
# the build takes about a third less time than at -g.
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" \
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" >/dev/null
cmake --build build
export SHADEPIPE_REQUIRE_GL=1
ctest --test-dir build --output-on-failure -j2

[ "${SHADEPIPE_SKIP_SANITIZE:-0}" = 1 ] && exit 0

# RelWithDebInfo at -O1 with line tables only and without NDEBUG: quicker to build than the
# defaults, fast enough under ASan, and the asserts stay live.
CC=clang CXX=clang++ cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
  -DSHADEPIPE_SANITIZE=ON -DSHADEPIPE_FUZZ=ON -DSHADEPIPE_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan --target shadepipe shadepipe_json_unit_tests shadepipe_render_unit_tests \
  shadepipe_server_unit_tests shadepipe_stability_tests \
  fuzz_make_seeds fuzz_framing fuzz_request fuzz_gltf fuzz_png fuzz_compare fuzz_images
export UBSAN_OPTIONS=print_stacktrace=1
ASAN_OPTIONS=detect_leaks=1 ctest --test-dir build-asan --output-on-failure -j2 -L 'unit|fuzz'
ASAN_OPTIONS=detect_leaks=0 ctest --test-dir build-asan --output-on-failure -j2 \
  -L 'protocol|stability'
SHADEPIPE_FUZZ_JOBS="${SHADEPIPE_FUZZ_JOBS:-6}" bash scripts/fuzz.sh "${SHADEPIPE_FUZZ_SECONDS:-20}"
