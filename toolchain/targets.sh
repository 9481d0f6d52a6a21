#!/usr/bin/env bash
# `make targets`: builds every target and runs the emulated checks.
#
#   toolchain/targets.sh [all|footprint] BUILD JOBS
#
#   BUILD            host build (host-sim, x86_64): the reference runs
#   BUILD-a64sim     aarch64 Linux: host-sim and the `bracelet` program (libgpiod, libusb, zlib,
#                    liblzma and the libmatio runtime from Debian arm64 multiarch); host-sim replays
#                    the bundled traces under qemu-aarch64 and must match the x86 run
#   BUILD-mcu-m4f    Cortex-M4F image (ArmNode<float>), run on qemu-system-arm -M mps2-an386
#   BUILD-mcu-m3     Cortex-M3 image (no FPU; ArmNode<fx::fixed_t>, M3_SCALAR), run on -M mps2-an385
#
# The bundled arm node traces: host-sim/data/motion{1,2,3} when there, else made here with
# `host-sim bundle-motions` (deterministic: the same traces). The MCU images embed the first
# MCU_TICKS ticks of motion 1 (cut by trace_pack.py at build time); host-sim run-bundle replays the
# same cut trace, and each MCU method's records are compared with it (tests/targets/
# compare_records.py). Tolerances are set below with the reason for each. `footprint`: flash, RAM,
# worst static stack depth and heap check of the two MCU images.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-all}
B=${2:-build}
JOBS=${3:-2}
OUT=$B-targets-out
MCU_TICKS=${MCU_TICKS:-500}
M3_SCALAR=${M3_SCALAR:-fixed}
METHODS=(imu_euler imu_rk4 uwb imu_uwb imu_uwb_literal imu_uwb_corrected best)
# The Cortex-M3 image runs every method; M3_REPORT_ONLY are run and their difference printed, not
# checked: imu_uwb_literal and imu_uwb, the paper's IMU/UWB KF as written and as run, start from
# its rank-1 covariance (imu_uwb.hpp FIX full-rank-p0) that Q11.20 rounding pushes off the double
# trajectory (the literal one 13 cm on motion 1 after 3 s; its own error against the reference is
# 55-90 cm either way).
M3_METHODS=(imu_euler imu_rk4 uwb imu_uwb imu_uwb_literal imu_uwb_corrected best)
M3_REPORT_ONLY=" imu_uwb imu_uwb_literal "
# IMU-only loop, same code and IEEE arithmetic; the libm of the initial orientation (atan2, sin,
# cos) differs between glibc x86_64, glibc aarch64 and newlib by an ulp or so [deg].
TOL_SAME_ARITH=1e-3
# Arm node, aarch64 vs x86 host-sim (double, same code): RMSE of each summary row [cm]. The two
# libms and FMA contraction (aarch64 gcc contracts a*b+c) differ in the last bits; summary.json
# has 4 decimals.
TOL_A64_RMSE_CM=0.001
# M4F float vs host-sim double, unit positions of each record [cm]: float32 rounding over the
# 300 filter ticks (a record's float32 position has 1.2e-5 cm steps at 1.5 m; the host csv 1e-3 cm).
TOL_FLOAT_CM=0.01
# M3 fixed point vs host-sim double, unit positions of each record [cm]: Q11.20 has a 9.5e-7
# resolution, the filters' per-tick process variances below it round to zero (kernels/arm_fusion.hpp
# "Fixed point"); measured on motion 1's first 500 ticks: imu_euler/imu_rk4 0.61, uwb 0.005,
# imu_uwb_corrected 1.13, best 2.18. 3 cm: below the UWB ranging noise the methods filter.
TOL_FIXED_CM=3.0
QEMU_TIMEOUT=300

log() { echo "targets: $*"; }
fail() { echo "targets: FAIL: $*" >&2; exit 1; }

bundle_dir() {
  if [[ -f host-sim/data/motion1/node.trace.xz ]]; then echo host-sim/data; else echo "$OUT/bundle"; fi
}
BUNDLE=$(bundle_dir)

configure_mcu() {  # dir toolchain
  cmake -S . -B "$1" -DCMAKE_TOOLCHAIN_FILE="$2" -DBRACELET_WERROR=ON -DBRACELET_STACK_USAGE=ON \
    -DCMAKE_BUILD_TYPE=Release -DBRACELET_MCU_ARM_DIR="$(cd "$BUNDLE/motion1" && pwd)" \
    -DBRACELET_MCU_TICKS="$MCU_TICKS" -DBRACELET_MCU_M3_SCALAR="$M3_SCALAR" >/dev/null
}

footprint() {
  python3 toolchain/footprint.py \
    "$B-mcu-m4f/bin/bracelet-mcu-mps2-an386-float.elf" "$B-mcu-m4f" \
    "$B-mcu-m3/bin/bracelet-mcu-mps2-an385-$M3_SCALAR.elf" "$B-mcu-m3"
}

if [[ $mode == footprint ]]; then
  for d in m4f m3; do
    [[ -f $B-mcu-$d/CMakeCache.txt ]] || fail "no $B-mcu-$d: run make targets first"
    cmake --build "$B-mcu-$d" -j"$JOBS" --target bracelet_mcu >/dev/null
  done
  footprint
  exit
fi

TRACE_SPI=tests/data/imu_node_synthetic_4s_spi.trace
TRACE_I2C=tests/data/imu_node_synthetic_4s_i2c.trace
[[ -f $TRACE_SPI && -f $TRACE_I2C ]] || fail "bundled traces missing ($TRACE_SPI, $TRACE_I2C)"
mkdir -p "$OUT"
T_START=$SECONDS

# --- builds ---------------------------------------------------------------------------------
log "host build ($B): host-sim"
cmake -S . -B "$B" -DCMAKE_BUILD_TYPE=Release -DBRACELET_WERROR=ON >/dev/null
cmake --build "$B" -j"$JOBS" --target host-sim >/dev/null
HS=$B/bin/host-sim

if [[ $BUNDLE == host-sim/data ]]; then
  log "bundled arm node traces: $BUNDLE"
elif [[ ! -f $BUNDLE/motion3/node.trace.xz ]]; then
  log "no host-sim/data/motion1: making the bundle with host-sim bundle-motions ($BUNDLE)"
  "$HS" bundle-motions --out "$BUNDLE" >"$OUT/bundle.txt" 2>&1 ||
    fail "bundle-motions (see $OUT/bundle.txt)"
fi

A64=$B-a64sim
log "aarch64 build ($A64): host-sim, bracelet"
mkdir -p "$A64/pkgconfig"
A64_PC=$(cd "$A64/pkgconfig" && pwd)
# libmatio-dev:arm64 cannot be installed beside libmatio-dev:amd64 (libhdf5-dev conflicts); the
# arm64 runtime library (libmatio11:arm64) and the host's architecture-independent headers suffice:
# a matio.pc without paths, and the library given to pkg_check_modules' cache entry directly.
cat >"$A64/pkgconfig/matio.pc" <<PC
Name: matio
Description: libmatio11:arm64 runtime, headers of the host's libmatio-dev
Version: 1.5.23
Libs: -lmatio
Cflags:
PC
PKG_CONFIG_LIBDIR="$A64_PC:/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig" \
  cmake -S . -B "$A64" -DCMAKE_TOOLCHAIN_FILE=toolchain/aarch64-linux-gnu.cmake \
  -DBRACELET_WERROR=ON -DBRACELET_BUILD_HOST_SIM=ON -DCMAKE_BUILD_TYPE=Release \
  -Dpkgcfg_lib_MATIO_matio=/usr/lib/aarch64-linux-gnu/libmatio.so.11 >/dev/null
a64_targets=(host-sim)
if grep -q '^LIBGPIOD_FOUND:INTERNAL=1' "$A64/CMakeCache.txt"; then a64_targets+=(bracelet); fi
cmake --build "$A64" -j"$JOBS" --target "${a64_targets[@]}" >/dev/null

log "Cortex-M4F build ($B-mcu-m4f), Cortex-M3 build ($B-mcu-m3, $M3_SCALAR)"
configure_mcu "$B-mcu-m4f" toolchain/arm-none-eabi-cortex-m4f.cmake
configure_mcu "$B-mcu-m3" toolchain/arm-none-eabi-cortex-m3.cmake
cmake --build "$B-mcu-m4f" -j"$JOBS" --target bracelet_mcu >/dev/null
cmake --build "$B-mcu-m3" -j"$JOBS" --target bracelet_mcu >/dev/null
log "builds: $((SECONDS - T_START)) s"

# --- runs -----------------------------------------------------------------------------------
QA=(qemu-aarch64-static -L /usr/aarch64-linux-gnu)
cmp_csv() { python3 toolchain/compare_quat_csv.py "$@" || fail "$*"; }
counters() { grep -E '^ticks [0-9]+, samples' "$1" || fail "no counter line in $1"; }
CMP=tests/targets/compare_records.py

# The IMU-only loop (ImuNode) on its two bundled traces, three scalars.
for t in spi i2c; do
  tr=tests/data/imu_node_synthetic_4s_$t.trace
  for s in float fixed double; do
    "$HS" replay "$tr" --out "$OUT/x86_${t}_$s.csv" --scalar "$s" >"$OUT/x86_${t}_$s.txt"
    "${QA[@]}" "$A64/bin/host-sim" replay "$tr" --out "$OUT/a64_${t}_$s.csv" --scalar "$s" \
      >"$OUT/a64_${t}_$s.txt" || fail "aarch64 host-sim replay $tr --scalar $s"
    diff <(counters "$OUT/x86_${t}_$s.txt") <(counters "$OUT/a64_${t}_$s.txt") >/dev/null ||
      fail "aarch64 counters differ from x86 ($t, $s)"
    cmp_csv "$OUT/x86_${t}_$s.csv" "$OUT/a64_${t}_$s.csv" --tol-deg "$TOL_SAME_ARITH" \
      --label "aarch64 host-sim vs x86, $t trace, $s"
  done
done
log "aarch64 host-sim (qemu-aarch64), IMU-only loop: counters equal to x86 for 2 traces x 3 scalars"

# The arm node loop: run-bundle of every bundled trace with every method, x86 and aarch64.
t0=$SECONDS
"$HS" run-bundle "$BUNDLE" --out "$OUT/x86-bundle" --no-plots >"$OUT/x86-bundle.txt" 2>&1 ||
  fail "x86 host-sim run-bundle $BUNDLE (see $OUT/x86-bundle.txt)"
t1=$SECONDS
"${QA[@]}" "$A64/bin/host-sim" run-bundle "$BUNDLE" --out "$OUT/a64-bundle" --no-plots \
  >"$OUT/a64-bundle.txt" 2>&1 || fail "aarch64 host-sim run-bundle $BUNDLE (see $OUT/a64-bundle.txt)"
log "run-bundle $BUNDLE: x86 $((t1 - t0)) s, aarch64 under qemu-aarch64 $((SECONDS - t1)) s"
python3 "$CMP" --summary "$OUT/x86-bundle/summary.json" "$OUT/a64-bundle/summary.json" \
  --tol-cm "$TOL_A64_RMSE_CM" --label "aarch64 host-sim run-bundle vs x86, summary.json" ||
  fail "aarch64 summary differs from x86"
if [[ -x $A64/bin/bracelet ]]; then
  "${QA[@]}" "$A64/bin/bracelet" --help >/dev/null || fail "aarch64 bracelet --help"
  log "aarch64 bracelet program built and starts under qemu-aarch64"
fi

# The host reference of the MCU images: run-bundle on the trace they embed.
CUT=$OUT/cut/motion1
EMB=$B-mcu-m4f/firmware/mcu/arm_trace_cut.trace
mkdir -p "$CUT"
cp "$BUNDLE/motion1/anchors.csv" "$BUNDLE/motion1/arm.json" "$CUT/"
if [[ -f $BUNDLE/motion1/reference.csv.xz ]]; then cp "$BUNDLE/motion1/reference.csv.xz" "$CUT/"; fi
xz -c -1 "$EMB" >"$CUT/node.trace.xz"
cmp -s "$EMB" "$B-mcu-m3/firmware/mcu/arm_trace_cut.trace" ||
  fail "the two MCU images embed different traces"
"$HS" run-bundle "$OUT/cut" --out "$OUT/cut-host" --no-plots >"$OUT/cut-host.txt" 2>&1 ||
  fail "host-sim run-bundle of the cut trace (see $OUT/cut-host.txt)"

run_mcu() {  # machine image out.bin method log
  local rc=0
  timeout "$QEMU_TIMEOUT" qemu-system-arm -M "$1" -nographic -monitor none -serial none \
    -icount shift=0 \
    -semihosting-config "enable=on,target=native,arg=bracelet-mcu,arg=$3,arg=$4" \
    -kernel "$2" >"$5" 2>&1 || rc=$?
  grep -E '^mcu: (cost|share|stack)|^node:' "$5" | sed 's/^/    /' || true
  if [[ $rc -ne 0 ]]; then
    sed 's/^/    /' "$5"
    fail "$1 $(basename "$2") $4 exited with $rc (see $5)"
  fi
}

log "Cortex-M4F float image on qemu-system-arm -M mps2-an386: $MCU_TICKS ticks of motion 1"
for m in "${METHODS[@]}"; do
  run_mcu mps2-an386 "$B-mcu-m4f/bin/bracelet-mcu-mps2-an386-float.elf" "$OUT/m4f_$m.bin" "$m" \
    "$OUT/m4f_$m.txt"
  python3 "$CMP" "$OUT/m4f_$m.bin" "$OUT/cut-host/motion1/$m.csv" --tol-cm "$TOL_FLOAT_CM" \
    --label "M4F float $m vs host-sim double" || fail "M4F $m records differ from the host run"
done

log "Cortex-M3 $M3_SCALAR image on qemu-system-arm -M mps2-an385: the same trace"
tol_m3=$TOL_FIXED_CM
if [[ $M3_SCALAR != fixed ]]; then tol_m3=$TOL_FLOAT_CM; fi
for m in "${M3_METHODS[@]}"; do
  run_mcu mps2-an385 "$B-mcu-m3/bin/bracelet-mcu-mps2-an385-$M3_SCALAR.elf" "$OUT/m3_$m.bin" \
    "$m" "$OUT/m3_$m.txt"
  if [[ $M3_SCALAR == fixed && $M3_REPORT_ONLY == *" $m "* ]]; then
    python3 "$CMP" "$OUT/m3_$m.bin" "$OUT/cut-host/motion1/$m.csv" --tol-cm "$tol_m3" \
      --label "M3 $M3_SCALAR $m vs host-sim double (reported, not checked)" || true
  else
    python3 "$CMP" "$OUT/m3_$m.bin" "$OUT/cut-host/motion1/$m.csv" --tol-cm "$tol_m3" \
      --label "M3 $M3_SCALAR $m vs host-sim double" || fail "M3 $m records differ from the host run"
  fi
done

log "footprint"
footprint
log "all checks passed in $((SECONDS - T_START)) s (outputs in $OUT)"
