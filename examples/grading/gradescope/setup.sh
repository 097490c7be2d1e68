#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder's image: installs the
# packages shadepipe needs to build and render (Debian / Ubuntu names, the build and
# runtime part of scripts/install-deps.sh) and builds and installs shadepipe from the
# copy of the repository in the autograder zip. Idempotent: run again, it installs and
# rebuilds nothing that is already there.
#
# Environment (defaults are Gradescope's layout):
#   SHADEPIPE_SOURCE  the repository copy (default /autograder/source/shadepipe)
#   SHADEPIPE_BUILD   the build folder (default /autograder/shadepipe-build)
#   SHADEPIPE_PREFIX  where shadepipe is installed (default /usr/local: bin/shadepipe)
set -euo pipefail

source_dir=${SHADEPIPE_SOURCE:-/autograder/source/shadepipe}
build_dir=${SHADEPIPE_BUILD:-/autograder/shadepipe-build}
prefix=${SHADEPIPE_PREFIX:-/usr/local}

packages=(
  build-essential cmake ninja-build pkg-config
  libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libosmesa6-dev
  libglm-dev nlohmann-json3-dev libtinygltf-dev
  libdeflate-dev libpng-dev zlib1g-dev libseccomp-dev libopenimageio-dev
)
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup.sh: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

cmake -S "$source_dir" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DSHADEPIPE_BUILD_TESTS=OFF -DSHADEPIPE_BUILD_BENCH=OFF -DCMAKE_INSTALL_PREFIX="$prefix" \
  >/dev/null
# The executable, and the compressed man page and changelog that the install rules copy.
cmake --build "$build_dir" --target shadepipe shadepipe_package_files
cmake --install "$build_dir" >/dev/null
test -x "$prefix/bin/shadepipe"
echo "setup.sh: $prefix/bin/shadepipe installed" >&2
