#!/usr/bin/env bash
# The PNG bytes of every request of examples/ and bench/scenes/ are exactly those recorded in
# bench/results/image-hashes.txt (scripts/image-hashes.sh, on egl-surfaceless and osmesa, with
# each renderer path forced): refactorings must not change a pixel. The record holds for the
# Mesa build it was made with (Debian 12's 22.3.6); with another Mesa the test skips (77).
#   image_bytes.sh SHADEPIPE_BIN SOURCE_DIR
set -euo pipefail
bin="$1"
source_dir="$2"
mesa=$("$bin" info --backend egl-surfaceless | grep -o '"gl_version": "[^"]*"' || true)
case "$mesa" in
  *"Mesa 22.3.6"*) ;;
  *)
    echo "SKIP: the recorded hashes are for Mesa 22.3.6; this context reports: ${mesa:-none}"
    exit 77
    ;;
esac
actual=$(bash "$source_dir/scripts/image-hashes.sh" "$bin")
if ! diff <(cat "$source_dir/bench/results/image-hashes.txt") <(echo "$actual"); then
  echo "image_bytes: the PNG bytes above differ from bench/results/image-hashes.txt" >&2
  exit 1
fi
echo "image_bytes: $(echo "$actual" | wc -l) renders, every PNG byte-identical to the record"
