# The robot's limits and the optimal stand-ups (issue 10 part 2): `make` prints the table
# of (22), (27), the exact stop and the CasADi/IPOPT optimal stand-ups, each checked.
LIMITS_REPORT := $(BUILD)/report/limits.md
$(LIMITS_REPORT): $(BUILD)/double/sim_wip params/wip.toml $(wildcard derive/wip/*.py) verify/report/wip_limits.py \
                  verify/reference/wip.py verify/reference/wip_limits.py | $(VENV_STAMP)
	@$(PY) -m verify.report.wip_limits --out $(BUILD)/report
EXTRA_ALL += $(LIMITS_REPORT)
