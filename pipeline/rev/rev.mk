# make rev (README "Sample size (REV)"): replicate samples (seeds) of dense gap-graded
# mixtures at several sizes L/D_max, each generated, compacted (phi_c = 0), analysed and
# sheared; rev-stats gives per size the means and C_v of porosity, N_C^CC and (q/p)_max,
# fits C_v against L/D_max and prints the smallest L/D_max with C_v below REV_CV %.
# Resumable: every stage is a file (rerun only what is missing or stale), compactions and
# shears checkpoint; run it in pieces (REV_LDS="2.5 3.5" first) and it continues.
#
#   make -f pipeline/rev/rev.mk BIN=build/bin [-j N] [REV_LDS=...] [REV_FCS=...] [REV_SEEDS=...]
#   make -f pipeline/rev/rev.mk BIN=build/bin table    # the table of what is finished
#
# Layout: $(REV_OUT)/fc<fc>/ld<L>/s<seed>/{sample,dense,dense.analysis,dense.shear}.h5, each
# with its .log; $(REV_OUT)/rev.csv (rev-stats) and $(REV_OUT)/rev.md (pipeline/rev/rev_table.py).
BIN ?= build/bin
REV_OUT ?= runs/rev
REV_FCS ?= 0.2 0.3
REV_LDS ?= 2.5 3.5 5 7
REV_SEEDS ?= 1 2 3 4 5
REV_CV ?= 2
# rev-stats CSVs of sets made before (e.g. pipeline/rev/sets.csv, the committed ones): the
# table's refit spans them too (a set this run has is taken from the run)
REV_SETS_CSV ?=
REV_GENERATE_OPTS ?=
REV_COMPACT_OPTS ?= --phi 0 --checkpoint-every 50000 --resume
# 0.5 /s: within 2 % of the slowest rate at the study's size (README "Strain rate at study
# size"); to 15 % (METHODS 3.3): the small samples are looser (wall effect) and peak late. The
# table needs only the peak: a set of large dense samples (not loose ones: their q/p dips and
# climbs again) may add --stop-past-peak 0.03 (the
# run stops 3 % past the largest q/p so far once q/p is 5 % below it: the same rows and peak,
# unless a higher one came later, about a third of the steps; no residual): REV_SHEAR_OPTS="--strain-rate 0.5 --final-strain
# 0.15 --record-every 1e-3 --checkpoint-every 50000 --resume --stop-past-peak 0.03"
REV_SHEAR_OPTS ?= --strain-rate 0.5 --final-strain 0.15 --record-every 1e-3 --checkpoint-every 50000 --resume
LAUNCH ?=
THREADS ?= 1
PY ?= /usr/bin/python3 -B

.SECONDARY:
.DELETE_ON_ERROR:
.SUFFIXES:
MAKEFLAGS += -r
.PHONY: all stages table

# a stamp per stage holds its options: a changed option reruns that stage and what follows it
STAMPS := $(REV_OUT)/.params
$(shell mkdir -p $(STAMPS))
neq = $(or $(subst x$(strip $(1)),,x$(strip $(2))),$(subst x$(strip $(2)),,x$(strip $(1))))
stamp = $(if $(call neq,$(file <$(STAMPS)/$(1)),options: $(2)),$(file >$(STAMPS)/$(1),options: $(strip $(2))))
$(call stamp,generate,$(REV_GENERATE_OPTS))
$(call stamp,compact,$(REV_COMPACT_OPTS))
$(call stamp,shear,$(REV_SHEAR_OPTS))

DIRS := $(foreach f,$(REV_FCS),$(foreach l,$(REV_LDS),$(foreach s,$(REV_SEEDS),$(REV_OUT)/fc$(f)/ld$(l)/s$(s))))

# replicate by replicate (analysis, then shear), so that a run cut short leaves whole replicates;
# `make rev` runs the stages with -k (a replicate that stops does not stop the others: the
# table lists it) and then the table
all: stages
	$(MAKE) -f pipeline/rev/rev.mk table
stages: $(foreach d,$(DIRS),$(d)/dense.analysis.h5 $(d)/dense.shear.h5)

# fd 3: the stage's log (pipeline/logopen.mk: a resumed stage appends to it)
include pipeline/logopen.mk

# the directory names carry fc, L/D_max and the seed
fc_of = $(patsubst fc%,%,$(word 1,$(subst /, ,$(patsubst $(REV_OUT)/%,%,$(1)))))
ld_of = $(patsubst ld%,%,$(word 2,$(subst /, ,$(patsubst $(REV_OUT)/%,%,$(1)))))
seed_of = $(patsubst s%,%,$(word 3,$(subst /, ,$(patsubst $(REV_OUT)/%,%,$(1)))))

%/sample.h5: $(STAMPS)/generate
	@mkdir -p $(@D)
	$(LAUNCH) $(BIN)/generate -o $@ --fc $(call fc_of,$*) --l-over-dmax $(call ld_of,$*) \
	  --seed $(call seed_of,$*) $(REV_GENERATE_OPTS) > $@.log 2>&1
%/dense.h5: %/sample.h5 $(STAMPS)/compact
	$(logopen); $(LAUNCH) $(BIN)/compact $< -o $@ --threads $(THREADS) $(REV_COMPACT_OPTS) >&3 2>&1
%/dense.analysis.h5: %/dense.h5
	$(LAUNCH) $(BIN)/analyze-micro $< -o $@ --no-particles > $@.log 2>&1
%/dense.shear.h5: %/dense.h5 $(STAMPS)/shear
	$(logopen); $(LAUNCH) $(BIN)/shear -i $< -o $@ --threads $(THREADS) $(REV_SHEAR_OPTS) >&3 2>&1

# the table of the sets whose replicates are all finished (at least 2 of them)
table:
	$(PY) pipeline/rev/rev_table.py --bin $(BIN) --out $(REV_OUT) --cv $(REV_CV) \
	  --fcs $(REV_FCS) --lds $(REV_LDS) --seeds $(REV_SEEDS) \
	  $(if $(REV_SETS_CSV),--sets-csv $(REV_SETS_CSV))
