# BIPED running (issue 8): gait files, the running loop on the full model, report.
#   build/gait/<run>.csv                 derive/biped/gait.py (params/biped_gait.toml)
#   build/<p>/sim_biped_run              runtime_c/biped/sim_biped_run.c + biped_full.c + the core
#   build/runs/<p>/<run>_loop.csv        the two-stage loop with the one-sample look-ahead (K_M of the gait);
#   build/runs/double/<run>_loop_paper*.csv  the paper's loop; double also K_M sweeps of both
#   build/runs/double/<run>_loop_ffpaper.csv the look-ahead loop with the paper's stabilization in both stages
#                                        (--ff-stab paper --fb-K-int 0: the last session's loop)
#   build/report/biped_running_summary.md, biped_running_*.png   verify/report/biped_running.py
GAIT_RUNS := run6 run9 run6_centroidal run9_centroidal run6_pseudo run9_pseudo
GAIT_FILES := $(foreach r,$(GAIT_RUNS),$(BUILD)/gait/$(r).csv)
BIPED_RUN_SRC := runtime_c/biped/biped_comp.c runtime_c/biped/sim_biped_run.c $(CLI_SRC)
biped_run_gen = generated/$(1)/biped/biped_kernels.c generated/$(1)/biped_full/biped_full.c generated/$(1)/biped_full/biped_full_model.c
BIPED_KM_SWEEP := 100 50

$(GAIT_FILES) &: params/biped_gait.toml params/biped.toml params/biped_full.toml $(wildcard derive/biped/gait*.py) derive/biped/full_model.py derive/params.py derive/mechanics/description.py derive/mechanics/planar.py | $(VENV_STAMP)
	@$(PY) -m derive.biped.gait --out $(BUILD)/gait

define BIPED_RUN_BUILD
$(BUILD)/$(1)/sim_biped_run: $(call biped_run_gen,$(1)) $(BIPED_RUN_SRC) $(BIPED_HEADERS) $(BIPED_GEN) $(BIPED_FULL_GEN) $(COMMON_GEN)
	@mkdir -p $$(@D)
	$$(CC) $(CFLAGS_HOST) $(call biped_inc,$(1)) -Igenerated/$(1)/biped_full $(call biped_run_gen,$(1)) $(BIPED_RUN_SRC) -lm -o $$@
$(BUILD)/runs/$(1)/%_loop.csv: $(BUILD)/gait/%.csv $(BUILD)/$(1)/sim_biped_run
	@mkdir -p $$(@D)
	@$(BUILD)/$(1)/sim_biped_run --gait $$< --out $$@ --lookahead 1
endef
$(foreach p,$(PRECISIONS),$(eval $(call BIPED_RUN_BUILD,$(p))))
# the paper's loop (Sec. 4.5 as printed) for comparison, and both K_M sweeps (the ripple study)
$(BUILD)/runs/double/%_loop_paper.csv: $(BUILD)/gait/%.csv $(BUILD)/double/sim_biped_run
	@mkdir -p $(@D)
	@$(BUILD)/double/sim_biped_run --gait $< --out $@ --lookahead 0
$(BUILD)/runs/double/%_loop_ffpaper.csv: $(BUILD)/gait/%.csv $(BUILD)/double/sim_biped_run
	@mkdir -p $(@D)
	@$(BUILD)/double/sim_biped_run --gait $< --out $@ --lookahead 1 --ff-stab paper --fb-K-int 0
$(BUILD)/runs/double/%_loop_KM.done: $(BUILD)/gait/%.csv $(BUILD)/double/sim_biped_run
	@mkdir -p $(@D)
	@for km in $(BIPED_KM_SWEEP); do $(BUILD)/double/sim_biped_run --gait $< --K_M $$km --lookahead 1 --out $(BUILD)/runs/double/$*_loop_KM$$km.csv || exit 1; \
	  $(BUILD)/double/sim_biped_run --gait $< --K_M $$km --lookahead 0 --out $(BUILD)/runs/double/$*_loop_paper_KM$$km.csv || exit 1; done
	@touch $@

BIPED_RUN_LOOPS := $(foreach p,$(PRECISIONS),$(foreach r,$(GAIT_RUNS),$(BUILD)/runs/$(p)/$(r)_loop.csv)) \
                   $(foreach r,$(GAIT_RUNS),$(BUILD)/runs/double/$(r)_loop_paper.csv $(BUILD)/runs/double/$(r)_loop_ffpaper.csv \
                     $(BUILD)/runs/double/$(r)_loop_KM.done)
BIPED_RUN_REPORT := $(BUILD)/report/biped_running_summary.md

$(BIPED_RUN_REPORT): $(BIPED_RUN_LOOPS) $(GAIT_FILES) $(wildcard verify/report/biped_running.py verify/reference/biped_running.py verify/reference/biped.py) | $(VENV_STAMP)
	@$(PY) -m verify.report.biped_running --gait $(BUILD)/gait --runs $(BUILD)/runs --out $(BUILD)/report --km "$(BIPED_KM_SWEEP)" || { rm -f $@; exit 1; }
	@sed -n '/^## Summary/,/^## Per run/p' $@ | sed '$$d'

.PHONY: biped-running gait
gait: $(GAIT_FILES)
biped-running: $(BIPED_RUN_REPORT)

EXTRA_ALL += $(BIPED_RUN_REPORT)
EXTRA_TEST_DEPS += $(GAIT_FILES) $(foreach p,$(PRECISIONS),$(BUILD)/$(p)/sim_biped_run)
