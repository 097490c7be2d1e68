#!/usr/bin/env bash
# Builds shadepipe_tradeoff, runs the speed/accuracy study and plots it.
#
#   bench/run_tradeoff.sh OUT_DIR [shadepipe_tradeoff options...]
#
# Writes OUT_DIR/tradeoff.csv, tradeoff.md (the Markdown table, also printed), tradeoff.log
# (the per-cell progress) and tradeoff.png (error against time, Pareto front marked).
# BUILD_DIR (default build-bench) is the CMake build directory it configures and builds in.
# matplotlib comes from Debian's python3-matplotlib, installed with apt-get when missing.
set -euo pipefail

if [[ $# -lt 1 || $1 == -h || $1 == --help ]]; then
  sed -n '2,9s/^# \{0,1\}//p' "$0"
  exit 2
fi
out=$1
shift

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${BUILD_DIR:-$root/build-bench}
mkdir -p "$out"

if [[ ! -f $build/build.ninja ]]; then
  cmake -G Ninja -S "$root" -B "$build"
fi
ninja -C "$build" shadepipe_tradeoff

# Debian's interpreter, the one python3-matplotlib installs for (a python3 earlier on PATH,
# such as a pyenv shim, would not see it).
py=/usr/bin/python3
[[ -x $py ]] || py=python3
if ! "$py" -c 'import matplotlib' 2>/dev/null; then
  echo "run_tradeoff.sh: installing python3-matplotlib" >&2
  if [[ $(id -u) -eq 0 ]]; then sudo=; else sudo=sudo; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq python3-matplotlib >/dev/null
fi

start=$(date +%s)
"$build/bench/shadepipe_tradeoff" --csv "$out/tradeoff.csv" --markdown "$out/tradeoff.md" "$@" \
  2> >(tee "$out/tradeoff.log" >&2)
"$py" "$root/bench/plot_tradeoff.py" "$out/tradeoff.csv" "$out/tradeoff.png"
echo "run_tradeoff.sh: $out/tradeoff.{csv,md,png} in $(($(date +%s) - start)) s" >&2
