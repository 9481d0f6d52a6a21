#!/usr/bin/env bash
# Installs every Debian package the project needs. Idempotent: when all of them are present it only
# says so and changes nothing; otherwise it runs `apt-get update` and installs the missing ones.
#
#   toolchain/setup.sh            host build, tests, host-sim (default)
#   toolchain/setup.sh --targets  also the cross compilers and QEMU (aarch64, arm-none-eabi)
#   toolchain/setup.sh --browser  also Chromium, for the viewer's browser test (tests/view)
#   toolchain/setup.sh --fuzz     also clang and libFuzzer (tests/fuzz/run_fuzz.sh)
# (options combine: --targets --fuzz --browser)
#
# Needs root (or sudo) only when something is missing.
set -euo pipefail

host_pkgs=(
  build-essential cmake make pkg-config
  libeigen3-dev          # Eigen 3.4, the kernels' matrix types
  libgtest-dev libgmock-dev googletest   # GoogleTest / GoogleMock
  libbenchmark-dev       # Google Benchmark
  libmatio-dev           # MATLAB 5 reader for the BROAD trials
  libgpiod-dev           # GPIO on the Linux SBC (1.6 API on Debian 12)
  libusb-1.0-0-dev       # USB-to-SPI/I2C bridges
  zlib1g-dev             # gzip traces and CSVs (hal/text/text_file.hpp)
  liblzma-dev            # xz: the bundled node traces
  pybind11-dev python3-dev python3-numpy   # the Python module (python/) and its tests
)
target_pkgs=(
  g++-aarch64-linux-gnu
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
  qemu-user-static qemu-system-arm
  python3                # toolchain/trace_pack.py, footprint.py, compare_quat_csv.py
  # arm64 multiarch for the aarch64 build of the `bracelet` program and host-sim (make targets).
  # libmatio-dev:arm64 conflicts with libmatio-dev (libhdf5-dev); the runtime library suffices.
  libgpiod-dev:arm64 libusb-1.0-0-dev:arm64 libmatio11:arm64 zlib1g-dev:arm64 liblzma-dev:arm64
)

browser_pkgs=(chromium)   # headless, for tests/view (no chromium-driver: the CLI suffices)

fuzz_pkgs=(
  clang-14 libclang-rt-14-dev   # clang with libFuzzer and the sanitizer runtimes
)

pkgs=("${host_pkgs[@]}")
for opt in "$@"; do
  case "$opt" in
    --targets) pkgs+=("${target_pkgs[@]}") ;;
    --browser) pkgs+=("${browser_pkgs[@]}") ;;
    --fuzz) pkgs+=("${fuzz_pkgs[@]}") ;;
    *)
      echo "setup: unknown option '$opt' (--targets, --browser, --fuzz)" >&2
      exit 2
      ;;
  esac
done

missing=()
for p in "${pkgs[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "setup: all ${#pkgs[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
sudo=""
if [[ $(id -u) -ne 0 ]]; then
  if command -v sudo >/dev/null; then sudo="sudo"; else
    echo "setup: not root and no sudo; install these packages: ${missing[*]}" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
if [[ " ${missing[*]}" == *":arm64"* ]] && ! dpkg --print-foreign-architectures | grep -qx arm64; then
  $sudo dpkg --add-architecture arm64
fi
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
