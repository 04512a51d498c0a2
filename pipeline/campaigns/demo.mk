# Campaign "demo": what `make demo` runs. A reduced matrix of tiny samples that finishes,
# build included, in well under 15 minutes on 2 cores. Tiny samples are far below the REV
# (METHODS 4, C_v): the demo shows the pipeline, not the physics.
# Deviations from the METHODS 1.3 defaults, for tiny samples only: gap ratio 2 (fewer fines
# per coarse particle) and k_n/D = 2.5 GPa (kappa = 25000): with k_n/D = 250 MPa the compact
# tool stops on its overlap check (> 5 % of a fine's radius) at the start of the servo
# phase for every gap-graded sample of a few hundred particles tried (see README).
FCS ?= 0.2 0.3
MUS ?= 0.05
DENSITIES ?= loose dense dr0.5
METHODS ?= level1 random forcechain moment level3
SEED ?= 1
GENERATE_OPTS ?= --coarse 20 --gap-ratio 2 --kn-over-d 2.5e9
COMPACT_OPTS ?=
RELDENS_OPTS ?= --tol 0.01 --max-evaluations 6
SHEAR_OPTS ?= --strain-rate 5 --final-strain 0.05 --record-every 1e-3
PORENET_CRITERIA ?= new shire l1
JOBS ?= 2
THREADS ?= 1
