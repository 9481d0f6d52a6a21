#!/usr/bin/env bash
# `make targets`: builds every target and runs the emulated checks.
#
#   toolchain/targets.sh [all|footprint] BUILD JOBS
#
#   BUILD            host build (host-sim, x86_64): the reference runs
#   BUILD-a64sim     aarch64 Linux: host-sim and the `bracelet` program (libgpiod, libusb and the
#                    libmatio runtime from Debian arm64 multiarch); host-sim replays the bundled
#                    traces under qemu-aarch64 and must match the x86 run
#   BUILD-mcu-m4f    Cortex-M4F image (float), run on qemu-system-arm -M mps2-an386
#   BUILD-mcu-m3     Cortex-M3 image (fixed point, no FPU), run on -M mps2-an385
#
# The MCU images replay the bundled SPI trace embedded in them; their output records (semihosting)
# are compared with host-sim replay of the same trace, their exit code is the check's. Tolerances
# (angle between the quaternions of a row, degrees) are set below with the reason for each.
# `footprint`: flash, RAM, worst static stack depth and heap check of the two MCU images.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-all}
B=${2:-build}
JOBS=${3:-2}
TRACE_SPI=tests/data/imu_node_synthetic_4s_spi.trace
TRACE_I2C=tests/data/imu_node_synthetic_4s_i2c.trace
OUT=$B-targets-out
# Same code, same IEEE arithmetic; the libm of the initial orientation (atan2, sin, cos) differs
# between glibc x86_64, glibc aarch64 and newlib by an ulp or so.
TOL_SAME_ARITH=1e-3
# Fixed point against float: Q11.20 rounding over 4 s of the synthetic rotation.
TOL_FIXED_VS_FLOAT=0.05
QEMU_TIMEOUT=120

log() { echo "targets: $*"; }
fail() { echo "targets: FAIL: $*" >&2; exit 1; }

configure_mcu() {  # dir toolchain
  cmake -S . -B "$1" -DCMAKE_TOOLCHAIN_FILE="$2" -DBRACELET_WERROR=ON -DBRACELET_STACK_USAGE=ON \
    -DCMAKE_BUILD_TYPE=Release >/dev/null
}

footprint() {
  python3 toolchain/footprint.py \
    "$B-mcu-m4f/bin/bracelet-mcu-mps2-an386-float.elf" "$B-mcu-m4f" \
    "$B-mcu-m3/bin/bracelet-mcu-mps2-an385-fixed.elf" "$B-mcu-m3"
}

if [[ $mode == footprint ]]; then
  for d in m4f m3; do
    [[ -f $B-mcu-$d/CMakeCache.txt ]] || fail "no $B-mcu-$d: run make targets first"
    cmake --build "$B-mcu-$d" -j"$JOBS" --target bracelet_mcu >/dev/null
  done
  footprint
  exit
fi

[[ -f $TRACE_SPI && -f $TRACE_I2C ]] || fail "bundled traces missing ($TRACE_SPI, $TRACE_I2C)"
mkdir -p "$OUT"

# --- builds ---------------------------------------------------------------------------------
log "host build ($B): host-sim"
cmake -S . -B "$B" -DCMAKE_BUILD_TYPE=Release -DBRACELET_WERROR=ON >/dev/null
cmake --build "$B" -j"$JOBS" --target host-sim >/dev/null

A64=$B-a64sim
log "aarch64 build ($A64): host-sim, bracelet"
mkdir -p "$A64/pkgconfig"
A64_PC=$(cd "$A64/pkgconfig" && pwd)
# libmatio-dev:arm64 cannot be installed beside libmatio-dev:amd64 (libhdf5-dev conflicts); the
# arm64 runtime library (libmatio11:arm64) and the host's architecture-independent headers suffice:
# a matio.pc without paths, and the library given to pkg_check_modules' cache entry directly.
cat >"$A64/pkgconfig/matio.pc" <<EOF
Name: matio
Description: libmatio11:arm64 runtime, headers of the host's libmatio-dev
Version: 1.5.23
Libs: -lmatio
Cflags:
EOF
PKG_CONFIG_LIBDIR="$A64_PC:/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig" \
  cmake -S . -B "$A64" -DCMAKE_TOOLCHAIN_FILE=toolchain/aarch64-linux-gnu.cmake \
  -DBRACELET_WERROR=ON -DBRACELET_BUILD_HOST_SIM=ON -DCMAKE_BUILD_TYPE=Release \
  -Dpkgcfg_lib_MATIO_matio=/usr/lib/aarch64-linux-gnu/libmatio.so.11 >/dev/null
a64_targets=(host-sim)
if grep -q '^LIBGPIOD_FOUND:INTERNAL=1' "$A64/CMakeCache.txt"; then a64_targets+=(bracelet); fi
cmake --build "$A64" -j"$JOBS" --target "${a64_targets[@]}" >/dev/null

log "Cortex-M4F build ($B-mcu-m4f), Cortex-M3 build ($B-mcu-m3)"
configure_mcu "$B-mcu-m4f" toolchain/arm-none-eabi-cortex-m4f.cmake
configure_mcu "$B-mcu-m3" toolchain/arm-none-eabi-cortex-m3.cmake
cmake --build "$B-mcu-m4f" -j"$JOBS" --target bracelet_mcu >/dev/null
cmake --build "$B-mcu-m3" -j"$JOBS" --target bracelet_mcu >/dev/null

# --- runs -----------------------------------------------------------------------------------
HS=$B/bin/host-sim
QA=(qemu-aarch64-static -L /usr/aarch64-linux-gnu)
cmp_csv() { python3 toolchain/compare_quat_csv.py "$@" || fail "$*"; }
counters() { grep -E '^ticks [0-9]+, samples' "$1" || fail "no counter line in $1"; }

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
log "aarch64 host-sim (qemu-aarch64): counters equal to x86 for 2 traces x 3 scalars"
if [[ -x $A64/bin/bracelet ]]; then
  "${QA[@]}" "$A64/bin/bracelet" --help >/dev/null || fail "aarch64 bracelet --help"
  log "aarch64 bracelet program built and starts under qemu-aarch64"
fi

run_mcu() {  # machine image out.csv log
  local rc=0
  timeout "$QEMU_TIMEOUT" qemu-system-arm -M "$1" -nographic -monitor none -serial none \
    -icount shift=0 \
    -semihosting-config "enable=on,target=native,arg=bracelet-mcu,arg=$3" \
    -kernel "$2" >"$4" 2>&1 || rc=$?
  sed 's/^/    /' "$4"
  [[ $rc -eq 0 ]] || fail "$1 $(basename "$2") exited with $rc (see $4)"
}

log "Cortex-M4F float image on qemu-system-arm -M mps2-an386 (SPI trace embedded)"
run_mcu mps2-an386 "$B-mcu-m4f/bin/bracelet-mcu-mps2-an386-float.elf" "$OUT/m4f.csv" "$OUT/m4f.txt"
diff <(counters "$OUT/x86_spi_float.txt") <(counters "$OUT/m4f.txt") >/dev/null ||
  fail "M4F counters differ from the host run"
cmp_csv "$OUT/x86_spi_float.csv" "$OUT/m4f.csv" --tol-deg "$TOL_SAME_ARITH" \
  --label "M4F float vs host-sim replay float"

log "Cortex-M3 fixed-point image on qemu-system-arm -M mps2-an385 (same trace)"
run_mcu mps2-an385 "$B-mcu-m3/bin/bracelet-mcu-mps2-an385-fixed.elf" "$OUT/m3.csv" "$OUT/m3.txt"
diff <(counters "$OUT/x86_spi_fixed.txt") <(counters "$OUT/m3.txt") >/dev/null ||
  fail "M3 counters differ from the host run"
cmp_csv "$OUT/x86_spi_fixed.csv" "$OUT/m3.csv" --tol-deg "$TOL_SAME_ARITH" \
  --label "M3 fixed vs host-sim replay fixed"
cmp_csv "$OUT/x86_spi_float.csv" "$OUT/m3.csv" --tol-deg "$TOL_FIXED_VS_FLOAT" \
  --label "M3 fixed vs host-sim replay float"

log "footprint"
footprint
log "all checks passed (outputs in $OUT)"
