#!/usr/bin/env bash
# Installs, builds, and renders the built-in default scene to ./shadepipe.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
./build/server/shadepipe render -o shadepipe.png
echo "The default scene is in $(pwd)/shadepipe.png"
