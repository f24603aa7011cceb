# Rounding envelope of the double emulated-MCU stand-up comparison (verify/firmware/ulp_envelope.py):
# the host plant replayed from a run's torques, plain and with every sin/cos one ulp high.
ULP_REPLAY_SRC := generated/double/wip/wip_dynamics.c runtime_c/wip/wip_plant.c verify/firmware/ulp_replay.c
ULP_REPLAY_DEPS := $(ULP_REPLAY_SRC) $(WIP_HEADERS) $(WIP_GEN) $(COMMON_GEN)
$(BUILD)/double/ulp_replay: $(ULP_REPLAY_DEPS)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_HOST) $(call wip_inc,double) $(ULP_REPLAY_SRC) -lm -o $@
$(BUILD)/double/ulp_replay_libm_up: $(ULP_REPLAY_DEPS) verify/firmware/libm_up.h
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_HOST) $(call wip_inc,double) -include verify/firmware/libm_up.h $(ULP_REPLAY_SRC) -lm -o $@
