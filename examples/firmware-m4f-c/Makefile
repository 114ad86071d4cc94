# The C firmware: examples/c/scenario.c (the firmware example's closed loop, calling the core
# through its C ABI) on a Cortex-M4F, linked with the Rust staticlib built for
# thumbv7em-none-eabihf, newlib with semihosting (rdimon) for printf and exit.
#
#   cargo build -p hybrid-core-c --target thumbv7em-none-eabihf --release
#   make -C examples/firmware-m4f-c
#   qemu-system-arm -machine netduinoplus2 -nographic -semihosting-config enable=on,target=native \
#     -kernel examples/firmware-m4f-c/build/firmware-m4f-c.elf
#
# LIB (the staticlib) and BUILD (the output folder) can be set on the command line.
ROOT := ../..
LIB ?= $(ROOT)/target/thumbv7em-none-eabihf/release/libhybrid_core_c.a
BUILD ?= build
CC := arm-none-eabi-gcc
ARCH := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
CFLAGS := $(ARCH) -std=c11 -ffp-contract=off -fno-math-errno -O2 -g -Wall -Wextra -Werror \
	-ffunction-sections -fdata-sections -I $(ROOT)/crates/hybrid-core-c/include
LDFLAGS := $(ARCH) -T link.ld -nostartfiles --specs=rdimon.specs -Wl,--gc-sections \
	-Wl,-Map=$(BUILD)/firmware-m4f-c.map

$(BUILD)/firmware-m4f-c.elf: $(ROOT)/examples/c/scenario.c startup.c hooks.h link.ld $(LIB) | $(BUILD)
	$(CC) $(CFLAGS) -DSCENARIO_FIRMWARE -include hooks.h -c $(ROOT)/examples/c/scenario.c -o $(BUILD)/scenario.o
	$(CC) $(CFLAGS) -c startup.c -o $(BUILD)/startup.o
	$(CC) $(LDFLAGS) $(BUILD)/scenario.o $(BUILD)/startup.o $(LIB) -lm -o $@

$(BUILD):
	mkdir -p $(BUILD)

clean:
	rm -rf $(BUILD)

.PHONY: clean
