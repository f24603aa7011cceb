# WIP Monte Carlo (issue 10 part 4): `make montecarlo N=...` (default 300 runs per
# controller, both cores); `make` runs the default and adds it to the report.
N ?= 300
MC_JOBS ?= 2
MC_SRC := runtime_c/wip/mc_wip.c $(CLI_SRC)
$(BUILD)/double/mc_wip: $(call wip_gen_c,double) $(call wip_gen_params_c,double) $(WIP_RUNTIME) $(WIP_MODEL_SRC) $(MC_SRC) $(WIP_HEADERS) $(WIP_GEN) $(COMMON_GEN)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_HOST) $(call wip_inc,double) $(call wip_gen_c,double) $(call wip_gen_params_c,double) $(WIP_RUNTIME) $(WIP_MODEL_SRC) $(MC_SRC) -lm -o $@

MC_REPORT := $(BUILD)/report/montecarlo.md
$(MC_REPORT): $(BUILD)/double/mc_wip verify/report/wip_montecarlo.py | $(VENV_STAMP)
	@$(PY) -m verify.report.wip_montecarlo --exe $(BUILD)/double/mc_wip --runs $(N) --jobs $(MC_JOBS) --out $(BUILD)/report

.PHONY: montecarlo
montecarlo: $(BUILD)/double/mc_wip | $(VENV_STAMP)
	@$(PY) -m verify.report.wip_montecarlo --exe $(BUILD)/double/mc_wip --runs $(N) --jobs $(MC_JOBS) --out $(BUILD)/report

EXTRA_ALL += $(MC_REPORT)
EXTRA_TEST_DEPS += $(BUILD)/double/mc_wip

# Exact stand-up residuals and balancing figures (issue 10 parts 1, 3).
EXACT_REPORT := $(BUILD)/report/exact_stop.md
$(EXACT_REPORT): $(WIP_BINS) verify/report/wip_exact.py verify/reference/wip.py | $(VENV_STAMP)
	@$(PY) -m verify.report.wip_exact --out $(BUILD)/report
EXTRA_ALL += $(EXACT_REPORT)
