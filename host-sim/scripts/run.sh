#!/usr/bin/env bash
# The main job (`make run`): host-sim on the data this machine has, results printed and written to
# BUILD/run/. Usage: run.sh BUILD_DIR SHARED_DATA_DIR
#
# Today this is the kernel-level evaluation of each part (orientation on BROAD, UWB on rcv_uwb, the
# arm methods and the tightly coupled `best` on simulated motions 1-3). Replaying bundled node traces
# through the full node loop (issue 5) replaces the arm part when that loop lands.
set -euo pipefail
build=${1:-build}
shared=${2:-../shared/data}
hs="$build/bin/host-sim"
out="$build/run"
mkdir -p "$out"

echo "== 1. Orientation: the paper's Madgwick (Euler, RK4) and best, BROAD's error measure [deg] =="
if compgen -G "$shared/broad/*.mat" >/dev/null; then
  "$hs" eval-broad "$shared/broad" --scalars double,float,fixed --json "$out/eval-broad.json"
  echo
  echo "-- beta grid of the paper's filter (double) --"
  "$hs" eval-broad "$shared/broad" --filters madgwick-euler,madgwick-rk4 \
    --beta-grid 0.04,0.06,0.08,0.10,0.12 --json "$out/eval-broad-grid.json" 2>/dev/null |
    grep -E '^(group|all_trials)'
else
  echo "($shared/broad not found: running on a synthetic recording generated here)"
  "$hs" synth-orient --out "$out/synthetic"
  "$hs" eval-broad "$out/synthetic" --scalars double,float,fixed --json "$out/eval-broad.json"
fi

echo
echo "== 2. UWB localization on real ranges (rcv_uwb), through the virtual DS-TWR path [m] =="
if [[ -d "$shared/rcv_uwb/sequence1" ]]; then
  "$hs" eval-uwb-rcv "$shared/rcv_uwb"
else
  echo "($shared/rcv_uwb not found: skipped)"
fi

echo
echo "== 3. Arm, simulated paper experiment (profile paper, seed 1), forearm | upper arm RMSE [cm] =="
printf '%-8s %-18s %24s   %24s\n' motion method "forearm x y z" "upper_arm x y z"
for m in 1 2 3; do
  dir="$out/sim/motion$m"
  "$hs" simulate --motion "$m" --profile paper --seed 1 --out "$dir" >/dev/null 2>&1
  for method in imu_euler imu_rk4 uwb imu_uwb imu_uwb_corrected; do
    "$hs" eval-arm "$dir" --method "$method" --init-from-reference 2>/dev/null |
      awk -v m="$m" -v me="$method" '
        $1 == "forearm"   { f = sprintf("%7.2f %7.2f %7.2f", $2, $3, $4) }
        $1 == "upper_arm" { u = sprintf("%7.2f %7.2f %7.2f", $2, $3, $4) }
        END { printf "%-8s %-18s %24s   %24s\n", m, me, f, u }'
  done
done

echo
echo "== 4. Arm fusion beyond the paper: best vs imu_rk4 vs uwb (held-out seeds 11-13) [cm] =="
"$hs" eval-fusion --simulate --seeds 11,12,13 --json "$out/eval-fusion.json" 2>/dev/null |
  sed -n '/^mean over/,$p'

echo
echo "results: $out/"
