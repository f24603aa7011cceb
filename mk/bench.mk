# `make bench` (issue 11): the peer generators come as the optional `bench`
# extra of pyproject.toml, installed here only (make and make test do not need it).
BENCH_STAMP := $(VENV)/.bench-extra-stamp
$(BENCH_STAMP): pyproject.toml | $(VENV_STAMP)
	@$(PY) -m pip install -q --disable-pip-version-check -e '.[bench]'
	@touch $@
EXTRA_BENCH_DEPS += $(BENCH_STAMP) $(foreach p,$(PRECISIONS),$(BUILD)/$(p)/sim_wip $(BUILD)/$(p)/sim_biped)
