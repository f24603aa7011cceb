# invpend: firmware-integration fragment (GNU Make).  No Python needed.
#
# A firmware project includes this file and adds the sources, include paths
# and flags it defines to its own build:
#
#   INVPEND_ROOT := path/to/invpend-codegen     # default: the folder above this file
#   INVPEND_PRECISION := float                  # float (default) or double
#   include $(INVPEND_ROOT)/firmware/invpend.mk
#   SRC    += $(INVPEND_CONTROL_SRC)
#   CFLAGS += $(INVPEND_CFLAGS)
#
# INVPEND_CONTROL_SRC  the 1 ms controller and the generated functions it calls
#                      (wip_controller.c, wip_stop.c, wip_dynamics.c, wip_trajectory.c, wip_exact.c)
# INVPEND_SIM_SRC      the plant model and the closed-loop stand-up
#                      (wip_plant.c, wip_standup.c): simulation/HIL only
# INVPEND_INC          -I flags: generated/<precision>, generated/<precision>/wip,
#                      runtime_c/wip
# INVPEND_DEFINES      -D flags: none are required (the precision is chosen by
#                      the include path, generated/<precision>/ipc_real.h)
# INVPEND_CFLAGS       INVPEND_INC + INVPEND_DEFINES + -std=c99 -fno-math-errno
#                      (the code never reads errno; lets sqrtf be one vsqrt.f32)
# INVPEND_LDLIBS       -lm (sinf, cosf, floorf from the C library)
#
# The firmware implements runtime_c/wip/wip_hw.h and calls wip_controller_init()
# once and wip_controller_step() every WIP_PERIOD (1 ms).

INVPEND_ROOT ?= $(patsubst %/,%,$(dir $(lastword $(MAKEFILE_LIST))))/..
INVPEND_PRECISION ?= float

ifeq ($(filter $(INVPEND_PRECISION),float double),)
$(error INVPEND_PRECISION must be float or double, not '$(INVPEND_PRECISION)')
endif

invpend_gen = $(INVPEND_ROOT)/generated/$(1)
INVPEND_CONTROL_SRC := $(call invpend_gen,$(INVPEND_PRECISION))/wip/wip_dynamics.c \
                       $(call invpend_gen,$(INVPEND_PRECISION))/wip/wip_trajectory.c \
                       $(call invpend_gen,$(INVPEND_PRECISION))/wip/wip_exact.c \
                       $(INVPEND_ROOT)/runtime_c/wip/wip_controller.c \
                       $(INVPEND_ROOT)/runtime_c/wip/wip_stop.c
INVPEND_SIM_SRC := $(INVPEND_ROOT)/runtime_c/wip/wip_plant.c \
                   $(INVPEND_ROOT)/runtime_c/wip/wip_standup.c
INVPEND_INC := -I$(call invpend_gen,$(INVPEND_PRECISION)) \
               -I$(call invpend_gen,$(INVPEND_PRECISION))/wip \
               -I$(INVPEND_ROOT)/runtime_c/wip
INVPEND_DEFINES :=
INVPEND_CFLAGS := -std=c99 -fno-math-errno $(INVPEND_INC) $(INVPEND_DEFINES)
INVPEND_LDLIBS := -lm
