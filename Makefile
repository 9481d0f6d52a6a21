# The two commands a new user starts with, and a few more. Each target installs what it needs
# (toolchain/setup.sh, idempotent), configures and builds, then runs.
#
#   make run      the main job: host-sim on the bundled/real data, prints the results
#   make test     build + unit/integration tests, then the same suite under ASan + UBSan
#   make bench    Google Benchmark programs (ns per kernel update; the node loop per simulated s)
#   make cross    the kernels (and firmware libraries) built for aarch64-linux-gnu and arm-none-eabi
#   make targets  every target built and checked under QEMU (aarch64 host-sim, MCU images); footprint
#   make footprint  flash, RAM, stack depth and heap check of the MCU images (after make targets)
#   make format   clang-format every source file in place
#   make deb      the Debian package of the node program (BUILD/deb/, packaging/README.md)

BUILD      ?= build
BUILD_SAN  ?= build-san
JOBS       ?= $(shell nproc)
MAKEFLAGS  += --no-print-directory
CMAKE_ARGS ?=
SHARED     ?= ../shared/data

.PHONY: all setup setup-targets configure build run test test-fast test-san bench cross cross-mcu format clean \
        targets footprint deb

all: build

setup:
	@bash toolchain/setup.sh

setup-targets:
	@bash toolchain/setup.sh --targets

configure: setup
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DBRACELET_WERROR=ON $(CMAKE_ARGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j$(JOBS)

run: build
	@bash host-sim/scripts/run.sh $(BUILD) $(SHARED)

test-fast: build
	@cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

# The sanitizer build at -O1 with line tables only (-g1): ASan and UBSan reports keep file:line,
# and the build takes about half the time of -O2 -g (the largest part of CI's time).
SAN_FLAGS  ?= -O1 -g1 -DNDEBUG

test-san: setup
	@cmake -S . -B $(BUILD_SAN) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBRACELET_SANITIZE=ON \
	  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$(SAN_FLAGS)" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=$(SAN_FLAGS)" \
	  -DBRACELET_BUILD_BENCH=OFF -DBRACELET_WERROR=ON $(CMAKE_ARGS) >/dev/null
	@cmake --build $(BUILD_SAN) -j$(JOBS)
	@cd $(BUILD_SAN) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j$(JOBS)

test: test-fast test-san

bench: build
	@$(BUILD)/bin/bench-kernels --benchmark_min_time=0.2
	@$(BUILD)/bin/bench-node --benchmark_min_time=0.5

cross: setup-targets cross-mcu
	@cmake -S . -B $(BUILD)-aarch64 -DCMAKE_TOOLCHAIN_FILE=toolchain/aarch64-linux-gnu.cmake \
	  -DBRACELET_WERROR=ON >/dev/null
	@cmake --build $(BUILD)-aarch64 -j$(JOBS)
	@echo "cross: kernels built for aarch64-linux-gnu ($(BUILD)-aarch64) and Cortex-M4F ($(BUILD)-cm4f)"

# The firmware libraries for Cortex-M4F only (CI: make targets builds every aarch64 library already).
cross-mcu: setup-targets
	@cmake -S . -B $(BUILD)-cm4f -DCMAKE_TOOLCHAIN_FILE=toolchain/arm-none-eabi-cortex-m4f.cmake \
	  -DBRACELET_WERROR=ON >/dev/null
	@cmake --build $(BUILD)-cm4f -j$(JOBS)

targets: setup-targets
	@bash toolchain/targets.sh all $(BUILD) $(JOBS)

footprint:
	@bash toolchain/targets.sh footprint $(BUILD) $(JOBS)

deb: build
	@cd $(BUILD) && cpack -G DEB >/dev/null
	@ls $(BUILD)/deb/*.deb

format:
	@git ls-files '*.cpp' '*.hpp' '*.h' '*.c' | xargs clang-format -i

clean:
	rm -rf $(BUILD) $(BUILD_SAN) $(BUILD)-aarch64 $(BUILD)-cm4f
