# Campaign "demo": what `make demo` runs. A reduced matrix of tiny samples that finishes,
# build included, in well under 15 minutes on 2 cores. Tiny samples are far below the REV
# (METHODS 4, C_v): the demo shows the pipeline, not the physics.
FCS ?= 0.2 0.3
MUS ?= 0.05
DENSITIES ?= loose dense dr0.5
METHODS ?= level1 random forcechain moment level3
SEED ?= 1
GENERATE_OPTS ?= --coarse 10
COMPACT_OPTS ?=
SHEAR_OPTS ?= --strain-rate 1 --final-strain 0.05 --record-every 1e-3
PORENET_CRITERIA ?= new shire l1
JOBS ?= 2
THREADS ?= 1
