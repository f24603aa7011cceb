# The whole state machine on the emulated MCUs (issue 10): seat, exact stand-up,
# 5 s of balancing (firmware/qemu/machine_bench_main.c, float), instructions per
# step of each state and of the init's Newton solve.  Part of `make firmware-run`.
ifneq ($(FW),)
define FW_MACHINE_RULES
$(FW)/machine/$(1)_float.txt: $(FW)/$(1)/float/machine_bench.elf $(FW)/insn_count.so
	@mkdir -p $$(@D)
	@b=$$$$($(FW_NM) $$< | awk '$$$$3=="fw_marker_begin"{print "0x"$$$$1}'); \
	 e=$$$$($(FW_NM) $$< | awk '$$$$3=="fw_marker_end"{print "0x"$$$$1}'); \
	 timeout $(FW_TIMEOUT) $(QEMU_ARM) -M $(FW_BOARD_$(1)) $(QEMU_FLAGS) \
	   -plugin $(FW)/insn_count.so,begin=$$$$b,end=$$$$e,out=$$@.counts -kernel $$< > $$@.tmp; rc=$$$$?; \
	  if [ $$$$rc -ne 0 ]; then echo "firmware-machine: $(1) float failed (exit $$$$rc)"; cat $$@.tmp; exit 1; fi; \
	  cat $$@.tmp $$@.counts > $$@ && rm -f $$@.tmp $$@.counts
endef
$(foreach t,$(FW_TARGETS),$(eval $(call FW_MACHINE_RULES,$(t))))
.SECONDARY: $(foreach t,$(FW_TARGETS),$(FW)/$(t)/float/obj/machine_bench_main.o)

$(FW)/machine.md: $(foreach t,$(FW_TARGETS),$(FW)/machine/$(t)_float.txt) verify/firmware/machine_steps.py | $(VENV_STAMP)
	@$(PY) -m verify.firmware.machine_steps --dir $(FW)/machine --out $@

.PHONY: firmware-machine
firmware-machine: $(FW)/machine.md
	@cat $<
firmware-run: firmware-machine
endif
