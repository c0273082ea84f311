# The ptmkit pipeline as file targets, one stage CLI call each (docs/pipeline.md):
#
#   make -f apps/ptm-pipeline.mk CAPTURE=path/capture.json OUT=dir [REGISTER=yes|no|auto]
#        [LIGHTS=auto|manifest|sphere] [PUBLISH=yes [TITLE=... CREDIT=... LICENSE=...]]
#   make -f apps/ptm-pipeline.mk IMAGES=photos/ LP=photos/lights.lp OUT=dir      # from photos
#   make -j2 -f apps/ptm-pipeline.mk CAPTURES="a/capture.json b/capture.json" OUT=batch
#
# capture -> [lights] -> [register] -> fit (.exr and .ptm) -> relit renders and normals. Each
# stage writes its files atomically and one of them last, so that file is its target: a
# second run does nothing, touching a manifest reruns what depends on it, a failing stage stops
# the run (and .DELETE_ON_ERROR removes anything it left). With CAPTURES, each capture gets its
# own folder OUT/<name of the capture's folder> and `make -j` runs them side by side.
# PUBLISH=yes adds OUT/site/, the model.exr as a web site (`ptm publish`, docs/rendering.md).

MAKEFILE_DIR := $(dir $(lastword $(MAKEFILE_LIST)))
PTM ?= $(MAKEFILE_DIR)../build/bin/ptm
OUT ?= $(error give OUT=folder for the results)
REGISTER ?= auto
LIGHTS ?= auto
THREADS ?= 0
# Options passed to every `ptm fit`; the .exr takes the cross-validated basis.
FIT_ARGS ?=
PTM_FORMAT ?= rgb
# Relit renders, NAME:LIGHT with '/' for the commas of the light (ptm render --light).
RENDERS ?= left:az=180/el=35 right:az=0/el=35 top:az=90/el=60 raking:az=45/el=12
# PUBLISH=yes: OUT/site/ (ptm publish of model.exr), with the page's title, credit and licence.
PUBLISH ?= no
# The web site's compact form holds the polynomial kinds only (issue 22's learned kinds are
# not tiled yet): with PUBLISH=yes the native model is chosen among those.
publish_fit_arg = $(if $(filter yes,$(PUBLISH)),--no-learned)
TITLE ?=
CREDIT ?=
LICENSE ?=
# Quiet stages unless VERBOSE=1 (progress goes to stderr either way for long work).
QUIET := $(if $(VERBOSE),,--quiet)

comma := ,
.DELETE_ON_ERROR:
.SUFFIXES:

threads_arg = --threads $(THREADS)
ifeq ($(filter yes no,$(PUBLISH)),)
$(error PUBLISH must be yes or no, not '$(PUBLISH)')
endif

# ---- one capture: $(1) manifest, $(2) output folder ----------------------------------------
define pipeline
$(2)/.register := $$(if $$(filter auto,$(REGISTER)),$$(shell grep -qE '"kind"[[:space:]]*:[[:space:]]*"turntable"' $(1) 2>/dev/null && echo yes || echo no),$(REGISTER))
# LIGHTS=auto: the lights stage runs when some image of the manifest has no light (fewer
# lights of either frame than images); a manifest the capture stage has yet to write has
# lights when it is given an .lp.
$(2)/.lights := $$(if $$(filter auto,$(LIGHTS)),$$(call lights_needed,$(1)),$(LIGHTS))
$$(if $$(filter auto,$(LIGHTS)),$$(info pipeline: $(1): lights $$(if $$(filter sphere,$$($(2)/.lights)),from the spheres (ptm lights): some image has no light in the manifest,from the manifest: every image has one) (LIGHTS=auto)))

# Each stage's target is the file it writes last (lights.json, registration.json), so an
# interrupted stage is rerun; the next stage reads the manifest written beside it. Lights come
# first, in the camera frame: register's relit step needs a light per image, and turns them
# into the object's frame.
ifeq ($$($(2)/.lights),sphere)
$(2)/lights/lights.json: $(1)
	$$(PTM) lights $(1) -o $(2)/lights $$(threads_arg) $$(QUIET)
$(2)/.after_lights := $(2)/lights/capture.json
$(2)/.after_lights_done := $(2)/lights/lights.json
else ifeq ($$($(2)/.lights),manifest)
$(2)/.after_lights := $(1)
$(2)/.after_lights_done := $(1)
else
$$(error LIGHTS must be auto, manifest or sphere, not '$(LIGHTS)')
endif

ifeq ($$($(2)/.register),yes)
$(2)/register/registration.json: $$($(2)/.after_lights_done)
	$$(PTM) register $$($(2)/.after_lights) -o $(2)/register $$(threads_arg) $$(QUIET)
$(2)/.fit_input := $(2)/register/capture.json
$(2)/.fit_input_done := $(2)/register/registration.json
else ifeq ($$($(2)/.register),no)
$(2)/.fit_input := $$($(2)/.after_lights)
$(2)/.fit_input_done := $$($(2)/.after_lights_done)
else
$$(error REGISTER must be yes, no or auto, not '$(REGISTER)')
endif

$(2)/model.exr: $$($(2)/.fit_input_done)
	@mkdir -p $(2)
	$$(PTM) fit $$($(2)/.fit_input) -o $$@ --report $(2)/fit.json --holdout 4 $$(publish_fit_arg) $$(FIT_ARGS) $$(threads_arg) $$(QUIET)

$(2)/model.ptm: $$($(2)/.fit_input_done)
	@mkdir -p $(2)
	$$(PTM) fit $$($(2)/.fit_input) -o $$@ --format $$(PTM_FORMAT) $$(FIT_ARGS) $$(threads_arg) $$(QUIET)

$(2)/relit/normals.png: $(2)/model.exr
	$$(PTM) render $$< --light 0,0,1 --mode normals -o $$@ $$(threads_arg) $$(QUIET)

$(foreach r,$(RENDERS),$(call render_rule,$(2),$(word 1,$(subst :, ,$(r))),$(word 2,$(subst :, ,$(r)))))

# The site folder is renamed into place whole (its index.html is there only when it is).
$(2)/site/index.html: $(2)/model.exr
	$$(PTM) publish $$< -o $(2)/site --force $$(if $$(TITLE),--title "$$(TITLE)") $$(if $$(CREDIT),--credit "$$(CREDIT)") $$(if $$(LICENSE),--license "$$(LICENSE)") $$(QUIET)

$(2)/done: $(2)/model.exr $(2)/model.ptm $(2)/relit/normals.png \
           $(foreach r,$(RENDERS),$(2)/relit/$(word 1,$(subst :, ,$(r))).png) \
           $(if $(filter yes,$(PUBLISH)),$(2)/site/index.html)
	@echo "pipeline: $(1) -> $(2)/: model.exr, model.ptm, fit.json, relit/*.png$(if $(filter yes,$(PUBLISH)),$(comma) site/) (register/, lights/: overlays/ when run)"
	@touch $$@

all: $(2)/done
endef

# sphere when the manifest $(1) names fewer lights of either frame than images, else manifest.
# The capture stage's own manifest (IMAGES=) is not there yet: it has lights when LP is given.
count_in = $(shell grep -o '"$(2)"' $(1) 2>/dev/null | wc -l)
lights_needed = $(if $(wildcard $(1)),$(if $(filter $(call count_in,$(1),path),$(call count_in,$(1),light_in_camera) $(call count_in,$(1),light_in_object)),manifest,sphere),$(if $(LP),manifest,sphere))

# $(1) folder, $(2) name, $(3) light with '/' for commas. Expanded inside `pipeline`, so one
# level of $$ fewer than its recipes there.
define render_rule
$(1)/relit/$(2).png: $(1)/model.exr
	$$(PTM) render $$< --light $(subst /,$(comma),$(3)) -o $$@ $$(threads_arg) $$(QUIET)

endef

.PHONY: all clean
all:

ifdef IMAGES
# The capture stage: a manifest for photographs (and an .lp file) on disk.
CAPTURE := $(OUT)/capture.json
$(OUT)/capture.json: $(if $(LP),$(LP)) $(wildcard $(IMAGES))
	@mkdir -p $(OUT)
	$(PTM) capture $(IMAGES) $(if $(LP),--lp $(LP)) $(if $(filter yes,$(TURNTABLE)),--turntable) -o $@ $(QUIET)
endif

ifdef CAPTURES
$(foreach c,$(CAPTURES),$(eval $(call pipeline,$(c),$(OUT)/$(notdir $(patsubst %/,%,$(dir $(c)))))))
else ifdef CAPTURE
$(eval $(call pipeline,$(CAPTURE),$(OUT)))
else
$(error give CAPTURE=capture.json (or IMAGES=photos/ [LP=lights.lp], or CAPTURES="...") and OUT=folder)
endif

clean:
	rm -rf $(OUT)
