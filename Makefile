# invpend-codegen: derive -> emit C -> compile -> simulate -> verify -> report.
#
#   make                 the main job (self-installing): generate if inputs changed,
#                        build, run both paper cases, check against the Python
#                        reference, write build/report/, print the summary
#   make test            the test suite (pytest)
#   make generate        derive and emit only (into generated/)
#   make check-generated regenerate into a temporary folder and diff with generated/
#   make bench           instruction counts (callgrind) of the generated functions
#   make clean           remove build/ (not .venv, not generated/)

SHELL := /bin/bash
PYTHON3 ?= python3
VENV := .venv
PY := $(VENV)/bin/python
VENV_STAMP := $(VENV)/.installed-stamp
BUILD := build
PRECISIONS := double float

CC ?= gcc
CSTD := -std=c99
WARN := -Wall -Wextra -Wpedantic -Wshadow -Wdouble-promotion -Werror
CFLAGS_HOST := $(CSTD) $(WARN) -O2 -fPIC

# What each module's generation reads: the shared emitter, then its own files.
GEN_SHARED_SRC := derive/__init__.py derive/generate.py derive/params.py $(wildcard derive/codegen/*.py) \
                  $(wildcard templates/common/*.jinja)
WIP_GEN_SRC := $(GEN_SHARED_SRC) $(wildcard derive/wip/*.py) $(wildcard derive/mechanics/*.py) $(wildcard templates/wip/*.jinja) params/wip.toml
VERIFY_SRC := $(sort $(wildcard verify/*.py verify/reference/*.py verify/report/*.py verify/clib/*.py))

.PHONY: all test generate check-generated bench clean venv wip-runs report
.DEFAULT_GOAL := all

# --- Python environment --------------------------------------------------------
$(VENV_STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON3) -m venv $(VENV)
	@$(PY) -m pip install -q --disable-pip-version-check -e .
	@touch $@
venv: $(VENV_STAMP)

# --- Generation ---------------------------------------------------------------
COMMON_GEN := $(foreach p,$(PRECISIONS),generated/$(p)/ipc_real.h)
WIP_GEN := $(foreach p,$(PRECISIONS),$(addprefix generated/$(p)/wip/,\
             wip_params.h wip_dynamics.h wip_dynamics.c wip_dynamics_params.h wip_dynamics_params.c \
             wip_trajectory.h wip_trajectory.c wip_exact.h wip_exact.c wip_balance.h wip_limits.h wip_tvlqr.h))

$(COMMON_GEN) &: $(GEN_SHARED_SRC) | $(VENV_STAMP)
	@$(PY) -m derive.generate --module common
$(WIP_GEN) &: $(WIP_GEN_SRC) | $(VENV_STAMP)
	@$(PY) -m derive.generate --module wip

generate: $(VENV_STAMP)
	@$(PY) -m derive.generate

check-generated: $(VENV_STAMP)
	@tmp=$$(mktemp -d) && trap 'rm -rf "$$tmp"' EXIT && \
	  $(PY) -m derive.generate --out "$$tmp" >/dev/null && \
	  if diff -r -q generated "$$tmp" && diff -r generated "$$tmp" >/dev/null; then \
	    echo "check-generated: generated/ is reproduced byte for byte"; \
	  else echo "check-generated: generated/ differs from a fresh generation (run make generate and commit)"; exit 1; fi

# --- WIP C builds (host) ---------------------------------------------------------
WIP_RUNTIME := $(addprefix runtime_c/wip/,wip_controller.c wip_stop.c wip_plant.c wip_standup.c)
# Host simulation only: the plant with run-time parameters and motor lag.
WIP_MODEL_SRC := runtime_c/wip/wip_plant_model.c
WIP_HEADERS := $(wildcard runtime_c/wip/*.h runtime_c/common/*.h)
wip_inc = -Igenerated/$(1) -Igenerated/$(1)/wip -Iruntime_c/wip -Iruntime_c/common
# The programs' command-line parsing (runtime_c/common/cli_parse.h), linked into every program with a main().
CLI_SRC := runtime_c/common/cli_parse.c
wip_gen_c = generated/$(1)/wip/wip_dynamics.c generated/$(1)/wip/wip_trajectory.c generated/$(1)/wip/wip_exact.c
wip_gen_params_c = generated/$(1)/wip/wip_dynamics_params.c

define WIP_BUILD
$(BUILD)/$(1)/sim_wip: $(call wip_gen_c,$(1)) $(call wip_gen_params_c,$(1)) $(WIP_RUNTIME) $(WIP_MODEL_SRC) runtime_c/wip/sim_wip.c $(CLI_SRC) $(WIP_HEADERS) $(WIP_GEN) $(COMMON_GEN)
	@mkdir -p $$(@D)
	$$(CC) $(CFLAGS_HOST) $(call wip_inc,$(1)) $(call wip_gen_c,$(1)) $(call wip_gen_params_c,$(1)) $(WIP_RUNTIME) $(WIP_MODEL_SRC) runtime_c/wip/sim_wip.c $(CLI_SRC) -lm -o $$@
$(BUILD)/$(1)/libwip.so: $(call wip_gen_c,$(1)) $(call wip_gen_params_c,$(1)) $(WIP_RUNTIME) $(WIP_MODEL_SRC) $(WIP_HEADERS) $(WIP_GEN) $(COMMON_GEN)
	@mkdir -p $$(@D)
	$$(CC) $(CFLAGS_HOST) -shared $(call wip_inc,$(1)) $(call wip_gen_c,$(1)) $(call wip_gen_params_c,$(1)) $(WIP_RUNTIME) $(WIP_MODEL_SRC) -lm -o $$@
endef
$(foreach p,$(PRECISIONS),$(eval $(call WIP_BUILD,$(p))))

WIP_BINS := $(foreach p,$(PRECISIONS),$(BUILD)/$(p)/sim_wip $(BUILD)/$(p)/libwip.so)

# --- Simulation runs: the [[case]]s of params/wip.toml (the paper's two), both
# trajectory orders, both precisions; and its [[mismatch]] robots.  The lists
# come from the parameter file through a generated fragment (WIP_CASES,
# case_args_<case>, WIP_MISMATCH, mismatch_case_<m>, mismatch_args_<m>).
WIP_CASES_MK := $(BUILD)/wip_cases.mk
$(WIP_CASES_MK): params/wip.toml derive/wip/params.py derive/params.py derive/mechanics/description.py | $(VENV_STAMP)
	@mkdir -p $(@D)
	@$(PY) -m derive.wip.params params/wip.toml $@
ifeq ($(filter clean,$(MAKECMDGOALS)),)
include $(WIP_CASES_MK)
endif
WIP_RUNS := $(foreach p,$(PRECISIONS),$(foreach c,$(WIP_CASES),$(foreach o,5 6,$(BUILD)/runs/$(p)/$(c)_order$(o).csv)))

define WIP_RUN
$(BUILD)/runs/$(1)/$(2)_order$(3).csv: $(BUILD)/$(1)/sim_wip $(WIP_CASES_MK)
	@mkdir -p $$(@D)
	@$(BUILD)/$(1)/sim_wip $(case_args_$(2)) --order $(3) --out $$@
endef
$(foreach p,$(PRECISIONS),$(foreach c,$(WIP_CASES),$(foreach o,5 6,$(eval $(call WIP_RUN,$(p),$(c),$(o))))))
# Model mismatch (Kimura Sec. 6: parameter identification error, motor time
# constant): order 6, on a robot that is not the model.
WIP_MISMATCH_RUNS := $(foreach m,$(WIP_MISMATCH),$(BUILD)/runs/double/mismatch_$(m).csv)
$(BUILD)/runs/double/mismatch_%.csv: $(BUILD)/double/sim_wip $(WIP_CASES_MK)
	@mkdir -p $(@D)
	@$(BUILD)/double/sim_wip $(case_args_$(mismatch_case_$*)) --order 6 $(mismatch_args_$*) --out $@
WIP_RUNS += $(WIP_MISMATCH_RUNS)
wip-runs: $(WIP_RUNS)

# --- Report: checks against the reference, plots, summary ------------------------
REPORT_STAMP := $(BUILD)/report/summary.md
$(REPORT_STAMP): $(WIP_RUNS) $(WIP_BINS) $(VERIFY_SRC) params/wip.toml | $(VENV_STAMP)
	@$(PY) -m verify.report.wip --runs $(BUILD)/runs --out $(BUILD)/report || { rm -f $@; exit 1; }
	@sed -n '/^## Summary/,$$p' $@
report: $(REPORT_STAMP)

# Modules added by later issues put their rules here (biped, firmware, ...).
-include $(filter-out $(MK_EXCLUDE),$(sort $(wildcard mk/*.mk)))

# Each report prints its summary when it is (re)made; a second `make` with
# nothing changed prints nothing.
REPORT_INDEX := $(BUILD)/report/index.md
$(REPORT_INDEX): $(REPORT_STAMP) $(EXTRA_ALL) verify/report/index.py | $(VENV_STAMP)
	@$(PY) -m verify.report.index $(BUILD)/report

all: $(REPORT_STAMP) $(EXTRA_ALL) $(REPORT_INDEX)
	@:

test: $(WIP_BINS) $(EXTRA_TEST_DEPS) | $(VENV_STAMP)
	@$(PY) -m pytest

bench: $(WIP_BINS) $(EXTRA_BENCH_DEPS) | $(VENV_STAMP)
	@$(PY) -m verify.bench

clean:
	rm -rf $(BUILD)
