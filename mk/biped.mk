# BIPED compensation core (issue 3): generation, C builds, scenario run, report.
BIPED_GEN := $(foreach p,$(PRECISIONS),$(addprefix generated/$(p)/biped/,\
               biped_params.h biped_scenario.h biped_kernels.h biped_kernels.c))

$(BIPED_GEN) &: $(GEN_SHARED_SRC) $(wildcard derive/biped/*.py) $(wildcard derive/mechanics/*.py) $(wildcard templates/biped/*.jinja) params/biped.toml params/biped_full.toml | $(VENV_STAMP)
	@$(PY) -m derive.generate --module biped

BIPED_RUNTIME := runtime_c/biped/biped_comp.c
BIPED_HEADERS := $(wildcard runtime_c/biped/*.h runtime_c/common/*.h)
biped_inc = -Igenerated/$(1) -Igenerated/$(1)/biped -Iruntime_c/biped -Iruntime_c/common

define BIPED_BUILD
$(BUILD)/$(1)/libbiped.so: generated/$(1)/biped/biped_kernels.c $(BIPED_RUNTIME) $(BIPED_HEADERS) $(BIPED_GEN) $(COMMON_GEN)
	@mkdir -p $$(@D)
	$$(CC) $(CFLAGS_HOST) -shared $(call biped_inc,$(1)) generated/$(1)/biped/biped_kernels.c $(BIPED_RUNTIME) -lm -o $$@
$(BUILD)/$(1)/sim_biped: generated/$(1)/biped/biped_kernels.c $(BIPED_RUNTIME) runtime_c/biped/sim_biped.c $(CLI_SRC) $(BIPED_HEADERS) $(BIPED_GEN) $(COMMON_GEN)
	@mkdir -p $$(@D)
	$$(CC) $(CFLAGS_HOST) $(call biped_inc,$(1)) generated/$(1)/biped/biped_kernels.c $(BIPED_RUNTIME) runtime_c/biped/sim_biped.c $(CLI_SRC) -lm -o $$@
$(BUILD)/runs/$(1)/biped_scenario.csv: $(BUILD)/$(1)/sim_biped
	@mkdir -p $$(@D)
	@$(BUILD)/$(1)/sim_biped --out $$@
# the look-ahead loop's paths (FF: this cycle's force bias, LQR; FB: internal model), for make firmware-run
$(BUILD)/runs/$(1)/biped_scenario_lookahead.csv: $(BUILD)/$(1)/sim_biped
	@mkdir -p $$(@D)
	@$(BUILD)/$(1)/sim_biped --lookahead --out $$@
endef
$(foreach p,$(PRECISIONS),$(eval $(call BIPED_BUILD,$(p))))

BIPED_LIBS := $(foreach p,$(PRECISIONS),$(BUILD)/$(p)/libbiped.so)
BIPED_RUNS := $(foreach p,$(PRECISIONS),$(BUILD)/runs/$(p)/biped_scenario.csv)
BIPED_REPORT := $(BUILD)/report/biped_summary.md

$(BIPED_REPORT): $(BIPED_RUNS) $(BIPED_LIBS) $(wildcard verify/report/biped.py verify/reference/biped.py verify/reference/planar.py verify/clib/biped.py) params/biped.toml params/biped_full.toml | $(VENV_STAMP)
	@$(PY) -m verify.report.biped --runs $(BUILD)/runs --out $(BUILD)/report || { rm -f $@; exit 1; }

.PHONY: biped biped-report
biped: $(BIPED_LIBS) $(BIPED_RUNS)
biped-report: $(BIPED_REPORT)

EXTRA_ALL += $(BIPED_REPORT)
EXTRA_TEST_DEPS += $(BIPED_LIBS)
