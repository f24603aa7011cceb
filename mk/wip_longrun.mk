# WIP long run (issue 9 items 1-2): the controller stepped LONGRUN_STEPS times
# (default 1e8 = 27.8 h at 1 ms, 100 km of wheel travel at 1 m/s), both
# precisions; part of `make bench`, never of `make test`.
LONGRUN_STEPS ?= 100000000
WIP_LONGRUN_SRC := runtime_c/wip/wip_controller.c runtime_c/wip/wip_stop.c runtime_c/wip/wip_longrun.c $(CLI_SRC)

define WIP_LONGRUN_BUILD
$(BUILD)/$(1)/wip_longrun: $(call wip_gen_c,$(1)) $(WIP_LONGRUN_SRC) $(WIP_HEADERS) $(WIP_GEN) $(COMMON_GEN)
	@mkdir -p $$(@D)
	$$(CC) $(CSTD) $(WARN) -O2 $(call wip_inc,$(1)) $(call wip_gen_c,$(1)) $(WIP_LONGRUN_SRC) -lm -o $$@
endef
$(foreach p,$(PRECISIONS),$(eval $(call WIP_LONGRUN_BUILD,$(p))))

.PHONY: wip-longrun
wip-longrun: $(foreach p,$(PRECISIONS),$(BUILD)/$(p)/wip_longrun)
	@for p in $(PRECISIONS); do $(BUILD)/$$p/wip_longrun $(LONGRUN_STEPS) || exit 1; done

EXTRA_BENCH_DEPS += wip-longrun
