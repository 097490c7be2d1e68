#!/usr/bin/env bash
# Renders every request of examples/ and bench/scenes/ with a shadepipe binary and prints the
# SHA-256 of each PNG, one line per request and backend, so that two builds can be compared
# byte for byte (a refactoring must not change a single pixel):
#
#   bash scripts/image-hashes.sh build/server/shadepipe > after.txt
#   diff bench/results/image-hashes.txt after.txt      # no output: the same bytes
#
# Each request is rendered on every backend of BACKENDS (default "egl-surfaceless osmesa"),
# once with the defaults and once with each renderer path forced (inlined lighting always;
# uniforms and every triangle drawn). The hashes hold for one Mesa build:
# bench/results/image-hashes.txt was made on Debian 12's Mesa 22.3.6 (llvmpipe), before the
# reorganisation of issue 14, and every refactoring since is checked against it. It was made
# again when the fast PNG level became the default (issue 17), and when it began to write
# large images in two segments, each time once every one of these images had been checked to
# decode to the same pixels as before (`shadepipe compare`: identical). It was made again
# when the lighting took plain lengths and whole powers by squaring (issue 17's fifth pass),
# once `shadepipe compare` had found 40 of the 72 images identical and the other 32 within
# one level, in at most 55 pixels (0.005 %). And again when the uniform path took the same
# operations as the compiled-in one (whole powers by squaring, the lights' sum `precise`):
# 58 of the 72 identical, 14 within one level in at most 54 channel values (0.0013 %).
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build/server/shadepipe}"
backends=(${BACKENDS:-egl-surfaceless osmesa})
[ -x "$bin" ] || { echo "image-hashes: no executable at $bin (build first)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
variants=("" "--inline-lighting always" "--inline-lighting never --cull-hidden never")
for backend in "${backends[@]}"; do
  for variant in "${variants[@]}"; do
    for request in examples/*.json bench/scenes/*.json; do
      # shellcheck disable=SC2086 # a variant is several words
      "$bin" render --quiet --backend "$backend" $variant "$request" -o "$tmp/out.png"
      printf '%s  %s %s%s\n' "$(sha256sum < "$tmp/out.png" | cut -d' ' -f1)" "$backend" \
        "$request" "${variant:+ $variant}"
    done
  done
done
