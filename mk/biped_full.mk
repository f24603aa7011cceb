# The seven-link biped full model (issue 7): params/biped_full.toml through the
# generic planar path (derive/mechanics) plus the biped loop's functions
# (derive/biped/full_model.py): generation and the host libraries the tests load.
MECH_GEN_SRC := $(wildcard derive/mechanics/*.py) $(wildcard templates/mechanics/*.jinja)
BIPED_FULL_GEN := $(foreach p,$(PRECISIONS),$(addprefix generated/$(p)/biped_full/,\
                    biped_full.h biped_full.c biped_full_constants.h biped_full_model.h biped_full_model.c))

$(BIPED_FULL_GEN) &: $(GEN_SHARED_SRC) $(MECH_GEN_SRC) derive/biped/full_model.py derive/biped/emit_full.py \
                     $(wildcard templates/biped_full/*.jinja) params/biped_full.toml | $(VENV_STAMP)
	@$(PY) -m derive.generate --module biped_full

define BIPED_FULL_BUILD
$(BUILD)/$(1)/libbiped_full.so: $(BIPED_FULL_GEN) $(COMMON_GEN)
	@mkdir -p $$(@D)
	$$(CC) $(CFLAGS_HOST) -shared -Igenerated/$(1) -Igenerated/$(1)/biped_full \
	  generated/$(1)/biped_full/biped_full.c generated/$(1)/biped_full/biped_full_model.c -lm -o $$@
endef
$(foreach p,$(PRECISIONS),$(eval $(call BIPED_FULL_BUILD,$(p))))

BIPED_FULL_LIBS := $(foreach p,$(PRECISIONS),$(BUILD)/$(p)/libbiped_full.so)
.PHONY: biped-full
biped-full: $(BIPED_FULL_LIBS)

EXTRA_ALL += $(BIPED_FULL_LIBS)
EXTRA_TEST_DEPS += $(BIPED_FULL_LIBS)
