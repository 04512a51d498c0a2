# Campaign "demo": what `make demo` runs. A reduced matrix of tiny samples that finishes,
# build included, in well under 15 minutes on 2 cores. Tiny samples are far below the REV
# (METHODS 4, C_v): 20 coarse grains is L/D_max 1.9-2.2, below the smallest size `make rev`
# measures (2.5: C_v of (q/p)_max 18-24 %, e 0.22 looser than at L/D_max 7 for dense fc 0.2):
# the demo shows the pipeline, not the physics.
# ec1.25: a target e_c inside [e_c(dense), e_c(loose)] = [1.23, 1.26] (fc 0.2) and [1.23, 1.34]
# (fc 0.3) measured on these samples (Gr = 3, the METHODS 1.1 default).
FCS ?= 0.2 0.3
MUS ?= 0.05
DENSITIES ?= loose dense dr0.5 ec1.25
METHODS ?= level1 random forcechain moment level3 level3flow
SEED ?= 1
GENERATE_OPTS ?= --coarse 20
COMPACT_OPTS ?=
RELDENS_OPTS ?= --tol 0.01 --max-evaluations 6
SHEAR_OPTS ?= --strain-rate 5 --final-strain 0.05 --record-every 1e-3
PORENET_CRITERIA ?= new shire l1
JOBS ?= 2
THREADS ?= 1
