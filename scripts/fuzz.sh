#!/usr/bin/env bash
# Runs every libFuzzer target (fuzz/) for SECONDS each (default: $SHADEPIPE_FUZZ_SECONDS, else
# 60), two at a time, and fails when any of them finds a crash, a leak, a timeout or an
# out-of-memory. Builds build-asan first when needed (clang, ASan + UBSan, -DSHADEPIPE_FUZZ=ON;
# $SHADEPIPE_ASAN_DIR overrides the directory).
#
#   bash scripts/fuzz.sh            # 60 s per target ($SHADEPIPE_FUZZ_JOBS at a time, default 2)
#   bash scripts/fuzz.sh 3600       # an hour per target
#   SHADEPIPE_FUZZ_TARGETS="gltf request" bash scripts/fuzz.sh 600
#
# Seeds come from fuzz_make_seeds (the examples, the tests' regression vectors, glTF assets
# and framed transcripts), written afresh into build-asan/fuzz-corpus/seeds/; what a run
# learns goes to build-asan/fuzz-corpus/<target>/ and is kept for the next run. Crash inputs
# land in build-asan/fuzz-artifacts/ (replay one: build-asan/fuzz/fuzz_<target> FILE), each
# run's log in build-asan/fuzz-logs/<target>.log.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${1:-${SHADEPIPE_FUZZ_SECONDS:-60}}"
targets=(${SHADEPIPE_FUZZ_TARGETS:-framing request gltf png compare images})
build="${SHADEPIPE_ASAN_DIR:-build-asan}"
jobs="${SHADEPIPE_FUZZ_JOBS:-2}"

# Longest input per target: a framed stream or a request with a blob, a glTF asset, a PNG
# (the encoder's inputs are small; the decoder's are files), two small images, an EXR, TIFF,
# JPEG or PNG file.
declare -A max_len=([framing]=4096 [request]=65536 [gltf]=65536 [png]=16384 [compare]=16384
  [images]=65536)

if [ ! -f "$build/CMakeCache.txt" ]; then
  CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
    "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
    -DSHADEPIPE_SANITIZE=ON -DSHADEPIPE_FUZZ=ON -DSHADEPIPE_BUILD_BENCH=OFF >/dev/null
fi
build_targets=(fuzz_make_seeds)
for t in "${targets[@]}"; do build_targets+=("fuzz_$t"); done
cmake --build "$build" -j"$jobs" --target "${build_targets[@]}"

corpus="$build/fuzz-corpus"
artifacts="$build/fuzz-artifacts"
logs="$build/fuzz-logs"
rm -rf "$corpus/seeds"
mkdir -p "$artifacts" "$logs"
# Without leak checking: fuzz/CMakeLists.txt says why (the fuzzers below keep it).
ASAN_OPTIONS=detect_leaks=0 "$build/fuzz/fuzz_make_seeds" "$corpus/seeds" "$PWD" >/dev/null

# Leak checking stays on (the targets touch no GL); UBSan findings abort (the build also has
# -fno-sanitize-recover), with a stack trace.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

run_one() {
  local t="$1"
  mkdir -p "$corpus/$t"
  "$build/fuzz/fuzz_$t" "$corpus/$t" "$corpus/seeds/$t" \
    -max_total_time="$seconds" -max_len="${max_len[$t]}" -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$artifacts/$t-" -print_final_stats=1 >"$logs/$t.log" 2>&1
}

declare -A pid_of=()
failed=()
wait_one() {
  local pid t status=0
  wait -n -p pid || status=$?
  for t in "${!pid_of[@]}"; do
    if [ "${pid_of[$t]}" = "$pid" ]; then
      [ "$status" -eq 0 ] || failed+=("$t")
      report "$t"
      unset "pid_of[$t]"
    fi
  done
}
report() {
  local t="$1" stats
  stats=$(grep -E '^#[0-9]+.*(pulse|DONE|NEW|REDUCE|INITED)' "$logs/$t.log" | tail -1 |
    grep -oE 'cov: [0-9]+ ft: [0-9]+ corp: [0-9]+/[0-9a-zA-Z]+' || true)
  local execs rate
  execs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$logs/$t.log" | grep -oE '[0-9]+$' || true)
  rate=$(grep -oE 'stat::average_exec_per_sec: *[0-9]+' "$logs/$t.log" | grep -oE '[0-9]+$' || true)
  printf 'fuzz %-8s %s runs, %s exec/s, %s\n' "$t" "${execs:-?}" "${rate:-?}" "${stats:-?}"
}

echo "fuzz: ${#targets[@]} targets, ${seconds} s each, ${jobs} at a time"
for t in "${targets[@]}"; do
  while [ "${#pid_of[@]}" -ge "$jobs" ]; do wait_one; done
  run_one "$t" &
  pid_of[$t]=$!
done
while [ "${#pid_of[@]}" -gt 0 ]; do wait_one; done

if [ "${#failed[@]}" -gt 0 ]; then
  for t in "${failed[@]}"; do
    echo "fuzz: $t FAILED (log: $logs/$t.log):" >&2
    grep -E 'ERROR|SUMMARY|invariant|artifact' "$logs/$t.log" | head -8 >&2 || true
  done
  exit 1
fi
echo "fuzz: no crashes"
