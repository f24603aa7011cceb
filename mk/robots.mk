# Robots described by a file alone (issue 7): every params/<name>.toml with a
# [robot] table except those with their own module (biped_full.toml, wip.toml) goes
# through derive/mechanics into generated/<p>/<name>/<name>.{h,c}; the host
# libraries build/<p>/lib<name>.so are what the tests load.
ROBOT_FILES := $(filter-out params/biped_full.toml params/wip.toml,$(shell grep -l '^\[robot\]' params/*.toml 2>/dev/null))
ROBOT_NAMES := $(basename $(notdir $(ROBOT_FILES)))
ROBOTS_GEN := $(foreach p,$(PRECISIONS),$(foreach r,$(ROBOT_NAMES),generated/$(p)/$(r)/$(r).h generated/$(p)/$(r)/$(r).c))

ifneq ($(ROBOT_NAMES),)
$(ROBOTS_GEN) &: $(GEN_SHARED_SRC) $(wildcard derive/mechanics/*.py) $(wildcard templates/mechanics/*.jinja) \
                 $(ROBOT_FILES) | $(VENV_STAMP)
	@$(PY) -m derive.generate --module robots
endif

define ROBOT_BUILD
$(BUILD)/$(1)/lib$(2).so: generated/$(1)/$(2)/$(2).c generated/$(1)/$(2)/$(2).h $(COMMON_GEN)
	@mkdir -p $$(@D)
	$$(CC) $(CFLAGS_HOST) -shared -Igenerated/$(1) generated/$(1)/$(2)/$(2).c -lm -o $$@
endef
$(foreach p,$(PRECISIONS),$(foreach r,$(ROBOT_NAMES),$(eval $(call ROBOT_BUILD,$(p),$(r)))))

ROBOT_LIBS := $(foreach p,$(PRECISIONS),$(foreach r,$(ROBOT_NAMES),$(BUILD)/$(p)/lib$(r).so))
.PHONY: robots
robots: $(ROBOT_LIBS)

EXTRA_ALL += $(ROBOT_LIBS)
EXTRA_TEST_DEPS += $(ROBOT_LIBS)
