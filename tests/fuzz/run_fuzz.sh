#!/usr/bin/env bash
# Builds the libFuzzer target of the DS-TWR frame parser with clang (whatever compiler the main build
# uses) and runs it on a scratch copy of the committed corpus.
#   tests/fuzz/run_fuzz.sh [SECONDS (default 60)] [BUILD_DIR (default /tmp/bracelet-fuzz)]
# New interesting inputs stay in BUILD_DIR/corpus; add one to tests/fuzz/corpus/twr_frame only if it
# covers something new (keep the committed corpus small).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
secs="${1:-60}"
out="${2:-/tmp/bracelet-fuzz}"
mkdir -p "$out/corpus"
cp -n "$here"/corpus/twr_frame/* "$out/corpus/" 2>/dev/null || true
clang++ -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
  -I"$root/drivers/dw1000/include" -I"$root/hal/include" \
  "$here/fuzz_twr_frame.cpp" "$root"/drivers/dw1000/*.cpp -o "$out/fuzz_twr_frame"
"$out/fuzz_twr_frame" -max_total_time="$secs" -max_len=200 -print_final_stats=1 "$out/corpus"
