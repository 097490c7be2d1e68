#!/usr/bin/env bash
# Installs what is missing, builds the shadepipe executable (only it and the library: the
# tests and benchmarks are built by scripts/test.sh), and renders the built-in default
# scene to ./shadepipe.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build --target shadepipe
./build/server/shadepipe render -o shadepipe.png
echo "The default scene is in $(pwd)/shadepipe.png"
