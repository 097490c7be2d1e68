#!/usr/bin/env bash
# CTest driver of the Debian packages (cmake/Packaging.cmake): builds them from the build
# tree with CPack into a scratch folder, checks them with lintian (no errors), unpacks both
# into a scratch root, checks what each holds, and runs `shadepipe info` and one render
# from that root. Exit 77 (skip) only when no GL context exists for the render.
set -euo pipefail
build_dir=$1 scratch=$2
rm -rf "$scratch" && mkdir -p "$scratch/out" "$scratch/root"
cd "$scratch"
cpack --config "$build_dir/CPackConfig.cmake" -G DEB -B "$scratch/out" >cpack.log 2>&1 ||
  { cat cpack.log; exit 1; }
shopt -s nullglob
runtime=(out/shadepipe_*_amd64.deb out/shadepipe_*_*.deb)
dev=(out/libshadepipe-dev_*.deb)
[ ${#runtime[@]} -ge 1 ] && [ ${#dev[@]} -eq 1 ] || { echo "expected two packages:"; ls out; exit 1; }

# Errors fail; warnings are printed. (Running as root makes lintian say so on stderr.)
lintian --fail-on error --tag-display-limit 0 "${runtime[0]}" "${dev[0]}" 2>&1 |
  grep -v 'running with root privileges' || true
lintian --fail-on error "${runtime[0]}" "${dev[0]}" >/dev/null 2>&1 ||
  { echo "lintian reports errors (above)"; exit 1; }

depends=$(dpkg-deb -f "${runtime[0]}" Depends)
for need in libc6 libegl1 libpng16-16 libdeflate0 libgl1-mesa-dri; do
  [[ $depends == *"$need"* ]] || { echo "shadepipe's Depends lacks $need: $depends"; exit 1; }
done
[[ $(dpkg-deb -f "${dev[0]}" Depends) == *"shadepipe (="* ]] ||
  { echo "libshadepipe-dev does not depend on its shadepipe"; exit 1; }

dpkg-deb -x "${runtime[0]}" root
dpkg-deb -x "${dev[0]}" root
for f in usr/bin/shadepipe usr/share/man/man1/shadepipe.1.gz usr/share/doc/shadepipe/copyright \
         usr/include/shadepipe/renderer.hpp usr/lib/cmake/shadepipe/shadepipeConfig.cmake \
         usr/lib/libshadepipe_render.so usr/lib/systemd/system/shadepipe.service \
         usr/lib/systemd/system/shadepipe.socket; do
  [ -e "root/$f" ] || { echo "the packages lack /$f"; exit 1; }
done
# The OpenImageIO module, when the build has it: packaged in its private folder, found
# from there by the packaged library (a render to EXR below).
oiio_module=usr/lib/shadepipe/libshadepipe_oiio.so
if [ -e "$build_dir/render/shadepipe/libshadepipe_oiio.so" ] && [ ! -e "root/$oiio_module" ]; then
  echo "the packages lack /$oiio_module"; exit 1
fi
if readelf -d root/usr/bin/shadepipe | grep -Eq 'RPATH|RUNPATH'; then
  echo "the packaged executable sets a library search path"; exit 1
fi

export LD_LIBRARY_PATH="$scratch/root/usr/lib"
set +e
root/usr/bin/shadepipe info >info.json
rc=$?
set -e
if [ $rc -eq 3 ]; then echo "no GL context here: skipping the render from the package"; exit 77; fi
[ $rc -eq 0 ] || { echo "shadepipe info exited $rc"; exit 1; }
/usr/bin/python3 -c 'import json, sys; assert json.load(open(sys.argv[1]))["backend"]' info.json
root/usr/bin/shadepipe render -o default.png 2>render.log
# 512 x 512 in the IHDR chunk, after the 8-byte signature and the chunk's length and type.
[ "$(od -An -tx1 -j16 -N8 default.png | tr -d ' \n')" = "0000020000000200" ] ||
  { echo "the packaged render is not a 512x512 PNG"; cat render.log; exit 1; }
if [ -e "root/$oiio_module" ]; then
  root/usr/bin/shadepipe render -o default.exr 2>render.log ||
    { echo "the packaged render to EXR failed"; cat render.log; exit 1; }
  [ "$(od -An -tx1 -N4 default.exr | tr -d ' \n')" = "762f3101" ] ||
    { echo "the packaged EXR render is not an EXR file"; exit 1; }
fi
echo "packages: ${runtime[0]##*/} ${dev[0]##*/}, lintian clean of errors, info and render run"
