# Campaign "study": the study's matrix at its sample size, for a cluster:
#   make -f Makefile.runs CAMPAIGN=study BIN=$PWD/build/bin LAUNCH="srun -n1 -c8" THREADS=8 -j 64
# (see README "Campaigns" for an sbatch script and the cost estimate). Samples of
# L/D_max = 10 (85k-290k particles). Size: at L/D_max 7 five dense fc 0.2 replicates scatter
# with C_v of e and (q/p)_max of 1.7 % and 2.2 % ("Sample size (REV)"), and the mean still
# moves from 5 to 7; 10 is not measured (the study's relation, METHODS 4, puts C_v below 2 %
# there). Shear to 15 % axial strain (METHODS 3.3) at 0.5 /s: the fastest rate whose (q/p)_max
# is within 2 % of the slowest measured at the study's size (0.1 /s; README "Strain rate at
# study size"), like the validate preset, so the eroded samples compare with its references.
# METHODS' default 0.01 /s costs 50x the shear steps (0.5 /s is 1.6 % above 0.1 /s in (q/p)_max);
# eps_v at 15 % is 5 % more dilatant at 0.5 /s than at 0.1 /s: for a dilatancy to better than
# that, SHEAR_OPTS="--strain-rate 0.1 ...". Erosion in steps of 1 % (METHODS 5). compact and
# shear checkpoint (<target>.checkpoint) and --resume, so a stage cut by a time limit continues.
FCS ?= 0 0.1 0.2 0.25 0.3 0.35
MUS ?= 0.02 0.04 0.06 0.08 0.1
DENSITIES ?= loose dense dr0.5
METHODS ?= level1 random forcechain moment level3
SEED ?= 1
GENERATE_OPTS ?= --l-over-dmax 10
COMPACT_OPTS ?= --checkpoint-every 200000 --resume
EXTRACT_OPTS ?= --delta-mu-e 0.01
SHEAR_OPTS ?= --strain-rate 0.5 --final-strain 0.15 --record-every 1e-3 --snapshot-at 0.02 0.05 0.1 \
  --checkpoint-every 50000 --resume
PORENET_CRITERIA ?= new shire l1
# A target e_c (DENSITIES += ec<e_c>) must lie between e_c(dense) and e_c(loose) at every fc of
# the matrix; read them from a first run's report (the Gr = 3 demo: 1.23 to 1.26 at fc 0.2, 1.23 to 1.34 at fc 0.3) before adding one.
JOBS ?= 64
THREADS ?= 8
