# muitare: the one build entry. A thin front over CMake + Ninja (see docs/architecture.md, "Build").
#   make            all host binaries and libraries (build/)
#   make test       set-up, build, run every test under ctest
#   make SAN=1 test the same with ASan+UBSan (build-san/)
#   make setup      install the Debian packages the project needs (idempotent)
#   make bench [ONLY=prefix]   print BENCH <name> <value> <unit> lines
#   make run        the default simulation run (full-size garage, 3 agents, mui-tare)
#   make mcu        Cortex-M4 build of the firmware, run under QEMU on golden vectors
#   make fuzz [FUZZ_SECONDS=n] run the libFuzzer targets for a bounded time
#   make hil        hardware-in-loop: server, agents and simulator as processes on a CAN bus
#   make hil-vm     the same with the agents inside the QEMU VM on real vcan0, joined by muitare-canbridge
#   make budget [BUDGET_ARGS=...]       timing budgets (budgets.yaml): measured vs budget, one table
#   make experiments [EXPERIMENTS_ARGS=...]  the paper's comparison matrix -> docs/results.md tables
#   make clean
SHELL := /bin/bash
SAN ?= 0
BUILD_TYPE ?= Release
ifeq ($(SAN),1)
BUILD ?= build-san
CMAKE_EXTRA := -DMUITARE_SAN=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
else
BUILD ?= build
CMAKE_EXTRA := -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)
endif
JOBS ?= $(shell nproc)
ONLY ?=
FUZZ_SECONDS ?= 20
CTEST_ARGS ?=
BUDGET_ARGS ?=
EXPERIMENTS_ARGS ?=

.PHONY: all setup configure test bench run fuzz clean hil hil-vm mcu budget vcan-vm experiments

all: configure
	cmake --build $(BUILD) -j $(JOBS)

setup:
	@tools/setup

configure:
	@if [ ! -f $(BUILD)/build.ninja ]; then cmake -S . -B $(BUILD) -G Ninja $(CMAKE_EXTRA) > /dev/null; fi

test: setup all
	@tools/run-tests $(BUILD) $(CTEST_ARGS)

bench: all
	@tools/run-bench $(BUILD) "$(ONLY)"

fuzz: setup
	@tools/run-fuzz $(FUZZ_SECONDS)

run: setup all
	@$(BUILD)/bin/muitare-sim run garage --strategy mui-tare --agents 3 --seed 1 --time-cap 900 --out runs

mcu: setup
	@firmware/mcu/run build-mcu

vcan-vm: setup all
	@tools/vcan-vm/run $(BUILD)

hil: setup all
	@tools/hil/run $(BUILD)

hil-vm: setup all
	@tools/vcan-vm/hil $(BUILD)

budget: all
	@tools/budget/run $(BUILD) $(BUDGET_ARGS)

experiments: setup all
	@tools/experiments/run $(BUILD) $(EXPERIMENTS_ARGS)

clean:
	rm -rf build build-san build-fuzz build-mcu
