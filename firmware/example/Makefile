# Minimal firmware project using firmware/invpend.mk (GNU Make, no Python).
#   make [INVPEND_PRECISION=float|double] [OUT=build]
INVPEND_ROOT ?= ../..
INVPEND_PRECISION ?= float
include $(INVPEND_ROOT)/firmware/invpend.mk

CROSS ?= arm-none-eabi-
CC := $(CROSS)gcc
OUT ?= build
ARCH := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
CFLAGS := $(ARCH) -O2 -Wall -Wextra -Wpedantic -Wshadow -Wdouble-promotion -Werror $(INVPEND_CFLAGS)
# Board support of the QEMU board (startup, linker script) from firmware/qemu.
BSP := $(INVPEND_ROOT)/firmware/qemu
LDFLAGS := $(ARCH) --specs=rdimon.specs -nostartfiles -L$(BSP) -T$(BSP)/mps2_an386.ld -Wl,--gc-sections
# board_hil.c simulates the robot, so this example also needs INVPEND_SIM_SRC;
# real firmware links INVPEND_CONTROL_SRC only.
SRC := main.c board_hil.c $(BSP)/startup.c $(INVPEND_CONTROL_SRC) $(INVPEND_SIM_SRC)
OBJ := $(addprefix $(OUT)/,$(notdir $(SRC:.c=.o)))
vpath %.c $(sort $(dir $(SRC)))

$(OUT)/invpend_example.elf: $(OBJ)
	$(CC) $(LDFLAGS) $^ $(INVPEND_LDLIBS) -o $@
$(OUT)/%.o: %.c | $(OUT)
	$(CC) $(CFLAGS) -I. -c $< -o $@
$(OUT):
	mkdir -p $@
