# Campaign "test": the smallest matrix that exercises every kind of rule (generate, three
# compactions including a relative density, an erosion branch, a level-1 branch, shear,
# analysis). Used by tests/py/test_campaign*.py; seconds, not minutes.
FCS ?= 0.2
MUS ?= 0.05
DENSITIES ?= loose dense dr0.5
METHODS ?= level1 random
SEED ?= 1
GENERATE_OPTS ?= --coarse 20
COMPACT_OPTS ?=
RELDENS_OPTS ?= --tol 0.02 --max-evaluations 3
SHEAR_OPTS ?= --strain-rate 2 --final-strain 0.01 --record-every 1e-3
PORENET_CRITERIA ?=
JOBS ?= 2
THREADS ?= 1
