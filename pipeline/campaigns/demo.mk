# Campaign "demo": what `make demo` runs. A reduced matrix of tiny samples that finishes,
# build included, in well under 15 minutes on 2 cores. Tiny samples are far below the REV
# (METHODS 4, C_v): the demo shows the pipeline, not the physics.
# Deviation from the METHODS 1.1 default, for tiny samples only: gap ratio 2. With Gr = 3 the
# compact tool stops at phi_c = 35 deg on its overlap check (> 25 % of a fine's radius, at
# the start of the servo phase) for the 15-coarse gap-graded samples tried (see README).
# ec1.3: a target e_c inside [e_c(dense), e_c(loose)] = [1.23, 1.39] (fc 0.2) and [1.23, 1.43]
# (fc 0.3) measured on these samples.
FCS ?= 0.2 0.3
MUS ?= 0.05
DENSITIES ?= loose dense dr0.5 ec1.3
METHODS ?= level1 random forcechain moment level3
SEED ?= 1
GENERATE_OPTS ?= --coarse 20 --gap-ratio 2
COMPACT_OPTS ?=
RELDENS_OPTS ?= --tol 0.01 --max-evaluations 6
SHEAR_OPTS ?= --strain-rate 5 --final-strain 0.05 --record-every 1e-3
PORENET_CRITERIA ?= new shire l1
JOBS ?= 2
THREADS ?= 1
