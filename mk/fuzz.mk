# Contract fuzzing of every public C function (issue 9): verify/fuzz/.
#
#   build/<precision>/fuzz            seeded driver under ASan + UBSan (-fno-sanitize-recover=all)
#   build/<precision>/fuzz_plain      the same without sanitizers (for valgrind memcheck)
#   build/<precision>/fuzz_libfuzzer  libFuzzer build (clang with compiler-rt: libclang-rt-14-dev)
#   make fuzz SECONDS=60              each precision: the seeded driver for SECONDS, the BIPED loop
#                                     for FUZZ_LONG_CYCLES cycles, then libFuzzer for SECONDS if available
# A bounded run is part of make test (verify/tests/test_fuzz.py).
FUZZ_SRC := $(addprefix verify/fuzz/,fuzz_src.c fuzz_wip.c fuzz_wip_sim.c fuzz_biped.c fuzz_planar.c fuzz_biped_full_model.c \
              fuzz_cli.c)
# The robots of the generic planar multibody path, fuzzed by one table (verify/fuzz/fuzz_planar.c
# FZ_PLANAR_ROBOTS): a third robot is its name here and one row there (test_fuzz fails until its
# functions are called: it scans every public header).
FUZZ_PLANAR_ROBOTS := biped_full dpcart
FUZZ_HDR := verify/fuzz/fuzz.h
# float-cast-overflow: gcc's -fsanitize=undefined leaves out the float -> integer conversions out of range (C99
# 6.3.1.4 undefined behaviour; clang's includes them)
SANITIZE := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer
FUZZ_CFLAGS := $(CSTD) $(WARN) -O1 -g
fuzz_inc = -Iverify/fuzz -Igenerated/$(1) -Igenerated/$(1)/wip -Igenerated/$(1)/biped \
           $(foreach r,$(FUZZ_PLANAR_ROBOTS),-Igenerated/$(1)/$(r)) -Iruntime_c/wip -Iruntime_c/biped -Iruntime_c/common
fuzz_lib_src = $(call wip_gen_c,$(1)) $(call wip_gen_params_c,$(1)) runtime_c/wip/wip_controller.c runtime_c/wip/wip_stop.c \
               runtime_c/wip/wip_plant.c runtime_c/wip/wip_plant_model.c runtime_c/wip/wip_standup.c \
               generated/$(1)/biped/biped_kernels.c runtime_c/biped/biped_comp.c \
               $(foreach r,$(FUZZ_PLANAR_ROBOTS),generated/$(1)/$(r)/$(r).c) generated/$(1)/biped_full/biped_full_model.c \
               $(CLI_SRC)
fuzz_planar_h = $(foreach r,$(FUZZ_PLANAR_ROBOTS),generated/$(1)/$(r)/$(r).h)
FUZZ_CC_LIBFUZZER ?= clang
SECONDS ?= 60
FUZZ_LONG_CYCLES ?= 1000000
FUZZ_SEED ?= 1

define FUZZ_BUILD
$(BUILD)/$(1)/fuzz: $(FUZZ_SRC) verify/fuzz/fuzz_main.c $(FUZZ_HDR) $(call fuzz_lib_src,$(1)) $(WIP_HEADERS) $(BIPED_HEADERS) $(WIP_GEN) $(BIPED_GEN) $(BIPED_FULL_GEN) $(call fuzz_planar_h,$(1)) $(COMMON_GEN)
	@mkdir -p $$(@D)
	$$(CC) $(FUZZ_CFLAGS) $(SANITIZE) $(call fuzz_inc,$(1)) $(FUZZ_SRC) verify/fuzz/fuzz_main.c $(call fuzz_lib_src,$(1)) -lm -o $$@
$(BUILD)/$(1)/fuzz_plain: $(FUZZ_SRC) verify/fuzz/fuzz_main.c $(FUZZ_HDR) $(call fuzz_lib_src,$(1)) $(WIP_HEADERS) $(BIPED_HEADERS) $(WIP_GEN) $(BIPED_GEN) $(BIPED_FULL_GEN) $(call fuzz_planar_h,$(1)) $(COMMON_GEN)
	@mkdir -p $$(@D)
	$$(CC) $(FUZZ_CFLAGS) $(call fuzz_inc,$(1)) $(FUZZ_SRC) verify/fuzz/fuzz_main.c $(call fuzz_lib_src,$(1)) -lm -o $$@
$(BUILD)/$(1)/fuzz_libfuzzer: $(FUZZ_SRC) verify/fuzz/fuzz_libfuzzer.c $(FUZZ_HDR) $(call fuzz_lib_src,$(1)) $(WIP_HEADERS) $(BIPED_HEADERS) $(WIP_GEN) $(BIPED_GEN) $(BIPED_FULL_GEN) $(call fuzz_planar_h,$(1)) $(COMMON_GEN)
	@mkdir -p $$(@D)
	$(FUZZ_CC_LIBFUZZER) $(FUZZ_CFLAGS) -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all $(call fuzz_inc,$(1)) \
	  $(FUZZ_SRC) verify/fuzz/fuzz_libfuzzer.c $(call fuzz_lib_src,$(1)) -lm -o $$@
endef
$(foreach p,$(PRECISIONS),$(eval $(call FUZZ_BUILD,$(p))))

FUZZ_BINS := $(foreach p,$(PRECISIONS),$(BUILD)/$(p)/fuzz $(BUILD)/$(p)/fuzz_plain)
EXTRA_TEST_DEPS += $(FUZZ_BINS)

# libFuzzer needs clang's compiler-rt (Debian: libclang-rt-14-dev, installed by .ci/run).
HAVE_LIBFUZZER := $(shell printf 'int LLVMFuzzerTestOneInput(const unsigned char*d,unsigned long n){(void)d;(void)n;return 0;}' \
  | $(FUZZ_CC_LIBFUZZER) -x c -fsanitize=fuzzer - -o /dev/null 2>/dev/null && echo yes)

.PHONY: fuzz
fuzz: $(FUZZ_BINS) $(if $(HAVE_LIBFUZZER),$(foreach p,$(PRECISIONS),$(BUILD)/$(p)/fuzz_libfuzzer))
	@set -e; for p in $(PRECISIONS); do \
	  $(BUILD)/$$p/fuzz --seed $(FUZZ_SEED) --seconds $(SECONDS) --long-cycles $(FUZZ_LONG_CYCLES); \
	  if [ -x $(BUILD)/$$p/fuzz_libfuzzer ] && [ -n "$(HAVE_LIBFUZZER)" ]; then \
	    mkdir -p $(BUILD)/fuzz-corpus/$$p; \
	    $(BUILD)/$$p/fuzz_libfuzzer -max_total_time=$(SECONDS) -max_len=512 -print_final_stats=1 \
	      $(BUILD)/fuzz-corpus/$$p 2>&1 | grep -E '^(#|stat::number_of_executed_units|stat::peak_rss|==|SUMMARY|FUZZ)' | tail -5; \
	  else echo "fuzz: libFuzzer not available (clang without compiler-rt: apt-get install libclang-rt-14-dev)"; fi; \
	done
