# Out-of-tree build of the hybrid attitude controller into the Crazyflie firmware, in the
# style of the firmware's examples/app_out_of_tree_controller. From this directory:
#
#   cargo build -p hybrid-core-c --target thumbv7em-none-eabihf --release   # the core
#   make CRAZYFLIE_BASE=/path/to/crazyflie-firmware cf2_defconfig
#   make CRAZYFLIE_BASE=/path/to/crazyflie-firmware -j2                     # build/cf2.bin
#   make CRAZYFLIE_BASE=/path/to/crazyflie-firmware cload                   # flash by radio
#
# (scripts/crazyflie.sh FIRMWARE_DIR does all of it and runs the Python tests.) The
# firmware's tools/make/oot.mk fixes the output directory to ./build; the objects of src/
# are written next to their sources (both git-ignored here).

ifeq ($(CRAZYFLIE_BASE),)
$(error Set CRAZYFLIE_BASE to a crazyflie-firmware checkout: make CRAZYFLIE_BASE=/path/to/crazyflie-firmware ...)
endif

# This directory (so that `make -C examples/c/crazyflie` works too; oot.mk's default is $(PWD)).
OOT := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST)))))
REPO := $(abspath $(OOT)/../../..)

# Enables CONFIG_CONTROLLER_OOT (merged into build/.config by oot.mk).
OOT_CONFIG := $(OOT)/app-config

# The core's staticlib for the Cortex-M4F (hard float: the firmware's ABI) and its header.
HYBRID_LIB ?= $(REPO)/target/thumbv7em-none-eabihf/release/libhybrid_core_c.a
HYBRID_INCLUDE ?= $(REPO)/crates/hybrid-core-c/include
export HYBRID_LIB

EXTRA_CFLAGS += -I$(HYBRID_INCLUDE) -I$(OOT)/src

.DEFAULT_GOAL := all
all: hybrid-lib-check

.PHONY: hybrid-lib-check
hybrid-lib-check:
	@test -f $(HYBRID_LIB) || { echo "missing $(HYBRID_LIB): run cargo build -p hybrid-core-c --target thumbv7em-none-eabihf --release"; exit 1; }

include $(CRAZYFLIE_BASE)/tools/make/oot.mk
