#!/usr/bin/env bash
# The main job (`make run`): host-sim on the data this machine has, results printed and written to
# BUILD/run/. Usage: run.sh BUILD_DIR SHARED_DATA_DIR
set -euo pipefail
build=${1:-build}
shared=${2:-../shared/data}
hs="$build/bin/host-sim"
out="$build/run"
mkdir -p "$out"

echo "== Orientation: the paper's Madgwick filter (Euler, RK4) with BROAD's error measure =="
if compgen -G "$shared/broad/*.mat" >/dev/null; then
  "$hs" eval-broad "$shared/broad" --scalars double,float,fixed --json "$out/eval-broad.json"
  echo
  echo "-- beta grid (double) --"
  "$hs" eval-broad "$shared/broad" --beta-grid 0.04,0.06,0.08,0.10,0.12 \
    --json "$out/eval-broad-grid.json"
else
  echo "($shared/broad not found: running on a synthetic recording generated here)"
  "$hs" synth-orient --out "$out/synthetic"
  "$hs" eval-broad "$out/synthetic" --scalars double,float,fixed --json "$out/eval-broad.json"
fi
echo
echo "results: $out/"
