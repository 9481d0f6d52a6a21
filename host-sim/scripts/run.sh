#!/usr/bin/env bash
# The main job (`make run`): host-sim on the data this machine has, results printed and written to
# BUILD/run/. Usage: run.sh BUILD_DIR SHARED_DATA_DIR
#
# 1. orientation on BROAD, 2. UWB on rcv_uwb (both kernel-level, on the real data in SHARED), 3. the
# paper's experiment: the bundled node traces of motions 1-3 (host-sim/data) replayed through the
# full node loop (firmware/app ArmNode) with every method -> BUILD/run/summary.json, CSVs and SVG
# plots and a 3D view per motion (BUILD/run/motionN/view.html), 4. the tightly coupled `best` on
# held-out simulated seeds (kernel-level), 5. the same on paper-real, 6. the arm as worn (profile
# worn: units turned any way, any facing, a carrying angle) bundled and replayed through the node
# loop, with the reference's start and the node's own, 7. the tag mode's kernels on the real walk
# (isas_walk/walk1) with a 3D view (BUILD/run/walk1/view.html).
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
  echo "-- one anchor biased for the whole sequence (injected; host-sim/uwb/README.md) --"
  "$hs" eval-uwb-rcv "$shared/rcv_uwb" --inject-suite 2>/dev/null | grep -E '^(sequence[0-9]:|all )'
else
  echo "($shared/rcv_uwb not found: skipped)"
fi

echo
echo "== 3. The paper's experiment: bundled node traces of motions 1-3 through the node loop =="
echo "   (two units, virtual MPU-9250 + DW1000 traffic replayed; initial pose from the reference as"
echo "   the paper takes it from motion capture; Tables 1 and 3 of the paper have this shape)"
"$hs" run-bundle host-sim/data --out "$out" --init-from-reference 2>/dev/null
echo
echo "-- 3D views of best against the reference (open build/run/motionN/view.html in a browser) --"
for m in 1 2 3; do
  [[ -f "$out/motion$m/best.csv" ]] || continue
  "$hs" view "$out/motion$m" --method best --recording "host-sim/data/motion$m" \
    --out "$out/motion$m/view.html" --title "motion $m: best against the reference" | sed -n 1p
done

echo
echo "== 4. Arm fusion beyond the paper: best vs imu_rk4 vs uwb (held-out seeds 11-13) [cm] =="
"$hs" eval-fusion --simulate --seeds 11,12,13 --json "$out/eval-fusion.json" 2>/dev/null |
  sed -n '/^mean over/,$p'

echo
echo "== 5. The same on paper-real (mounting error, soft tissue, shoulder girdle and sway), settings for a human subject (held-out seeds 11-13) [cm] =="
"$hs" eval-fusion --simulate --profile paper-real --seeds 11,12,13 --set girdle=1 --set mount=1 \
  --set acc_sigma=0.4 --set elbow_sigma=0.05 --json "$out/eval-fusion-paper-real.json" 2>/dev/null |
  sed -n '/^mean over/,$p'

echo
echo "== 6. As worn: units turned any way on the arm, the subject facing any way, a 10-15 deg carrying"
echo "   angle, pronation (profile worn, held-out seed 21), through the node loop; every method"
echo "   through the calibration pose (the mountings from the still start) [cm] =="
"$hs" bundle-motions --profile worn --seed 21 --out "$out/worn-bundle" >/dev/null
"$hs" run-bundle "$out/worn-bundle" --out "$out/worn" --methods imu_rk4,uwb,imu_uwb,best \
  --init-from-reference --no-plots 2>/dev/null | sed -n '/^Table 3/,$p' | grep -v '^summary'
echo "-- the same from the node's own start (the still start's accelerometer and magnetometer) --"
"$hs" run-bundle "$out/worn-bundle" --out "$out/worn-own-start" --methods imu_rk4,uwb,imu_uwb,best \
  --no-plots 2>/dev/null | sed -n '/^Table 3/,$p' | grep -v '^summary'

echo
echo "== 7. The tag mode on a real walk (isas_walk/walk1: ICM-20948 and 5 UWB anchors, optical"
echo "   reference), the kernels at the recording's time stamps (host-sim/tag/README.md) [m] =="
if [[ -f "$shared/isas_walk/walk1/imu_tag.csv" ]]; then
  "$hs" eval-tag "$shared/isas_walk/walk1" --out "$out/walk1"
  "$hs" view "$out/walk1" --estimate "$out/walk1/best.csv" --recording "$shared/isas_walk/walk1" \
    --out "$out/walk1/view.html" --title "walk1: best against the reference" | sed -n 1p
else
  echo "($shared/isas_walk/walk1 not found: skipped)"
fi

echo
echo "results: $out/"
