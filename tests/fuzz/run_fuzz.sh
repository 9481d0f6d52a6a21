#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (whatever compiler the main build uses) in their own build
# directory, from the parsers' sources only, and runs each for a bounded time on a scratch copy of
# its committed corpus (tests/fuzz/README.md).
#   tests/fuzz/run_fuzz.sh [SECONDS per target (default 30)] [BUILD_DIR (default build-fuzz)]
#                          [TARGET ...]   (default: all)
# Prints executions per target and the crashes found; a crash leaves its input in
# BUILD_DIR/crashes/<target>/ and makes the script exit 1. New interesting inputs stay in
# BUILD_DIR/corpus/<target>; add one to tests/fuzz/corpus/<target> only if it covers something new
# (a crash input: under the name of the verdict the fixed parser gives, ok_* or bad_*).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
secs="${1:-30}"
out="${2:-$root/build-fuzz}"
shift $(($# > 2 ? 2 : $#))
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(trace csv json mat rcv_uwb recording config tag_recording twr_frame)
jobs="${JOBS:-2}"

cxx=$(command -v clang++-14 || command -v clang++ || true)
cc=$(command -v clang-14 || command -v clang || true)
if [[ -z $cxx || -z $cc ]]; then
  echo "run_fuzz: no clang; install it with toolchain/setup.sh --fuzz" >&2
  exit 1
fi
san="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
cmake -S "$root" -B "$out" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_C_COMPILER="$cc" -DBRACELET_FUZZ=ON -DBRACELET_BUILD_BENCH=OFF \
  "-DCMAKE_CXX_FLAGS=$san" "-DCMAKE_C_FLAGS=$san" "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined" \
  >/dev/null
cmake --build "$out" -j"$jobs" --target fuzz_all >/dev/null

# The temporary files of the file-reading entries go under the build directory (parser_fuzz.hpp).
export TMPDIR="$out/tmp"
mkdir -p "$TMPDIR"
failed=0
printf '%-10s %12s %8s %s\n' target executions crashes "seeds (committed)"
for t in "${targets[@]}"; do
  corpus="$out/corpus/$t"
  crashes="$out/crashes/$t"
  rm -rf "$crashes"
  mkdir -p "$corpus" "$crashes"
  cp -n "$here/corpus/$t"/* "$corpus/" 2>/dev/null || true
  log="$out/fuzz_$t.log"
  rc=0
  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0 \
    "$out/bin/fuzz_$t" -max_total_time="$secs" -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$crashes/" "$corpus" >"$log" 2>&1 || rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' ||
    echo 0)
  found=$(find "$crashes" -type f | wc -l)
  printf '%-10s %12s %8s %s\n' "$t" "${execs:-0}" "$found" "$(ls "$here/corpus/$t" | wc -l)"
  if [[ $rc -ne 0 || $found -ne 0 ]]; then
    failed=1
    echo "run_fuzz: $t: exit $rc, see $log and $crashes/" >&2
    grep -m3 -E 'ERROR|SUMMARY|deadly signal|Timeout|out-of-memory' "$log" >&2 || true
  fi
done
exit $failed
