# Campaign "small": the whole matrix (every fine content, density, removal method and
# amount) at reduced sample size, on this machine (hours: see README "Campaigns" for the
# estimate). Below the REV: trends, not the study's numbers.
FCS ?= 0 0.1 0.2 0.25 0.3 0.35
MUS ?= 0.02 0.05 0.1
DENSITIES ?= loose dense dr0.5
METHODS ?= level1 random forcechain moment level3
SEED ?= 1
GENERATE_OPTS ?= --coarse 40
COMPACT_OPTS ?=
# 0.5 /s: at the study's size (q/p)_max is 7.0 % higher at 2 /s and 3.2 % at 1 /s
# (README "Strain rate at study size")
SHEAR_OPTS ?= --strain-rate 0.5 --final-strain 0.15 --record-every 2e-3
PORENET_CRITERIA ?= new shire l1
# A target e_c (DENSITIES += ec<e_c>) must lie between e_c(dense) and e_c(loose) at every fc of
# the matrix; read them from a first run's report (the Gr = 3 demo: 1.23 to 1.26 at fc 0.2, 1.23 to 1.34 at fc 0.3) before adding one.
JOBS ?= 2
THREADS ?= 1
