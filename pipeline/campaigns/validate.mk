# Campaign "validate": the intact samples of the study at the size it found representative
# (L/D_max about 7, METHODS 4; `make rev` measures the C_v of this size: dense fc 0.2
# replicates scatter there with C_v of e 1.7 % and of (q/p)_max 2.2 % (five seeds), and the means
# still move from L/D_max 5 to 7: e -0.046, (q/p)_max +8.6 %, README "Sample size (REV)"; one
# seed per fine content, so a difference between two fine contents below a few % of (q/p)_max
# is within one sample's scatter), fine contents 0 to
# 40 % in steps of 5 %, the loosest (phi_c = 35 deg) and densest (phi_c = 0) compactions, each
# sheared drained to 15 % at 0.5 /s (the fastest rate within 2 % of the slowest at the study's
# size: README "Strain rate at study size"). No erosion: this is the reference the eroded
# campaigns are measured against. The report has e, e_c, e_f, coordination by category and
# (q/p)_max and residual against fc; pipeline/validate/validate_table.py writes the tables
# committed under pipeline/validate/.
#
# Hours to days of CPU (55k-120k particles a sample): on this machine run it in pieces, one
# fine content at a time (FCS=0.05), resumable (compact and shear checkpoint and --resume):
#   make -f Makefile.runs CAMPAIGN=validate BIN=$PWD/build/bin FCS=0.05
# and whole on a cluster:
#   make -f Makefile.runs CAMPAIGN=validate BIN=$PWD/build/bin LAUNCH="srun -n1 -c8" THREADS=8 -j 18
FCS ?= 0 0.05 0.1 0.15 0.2 0.25 0.3 0.35 0.4
MUS ?= 0.05
DENSITIES ?= loose dense
METHODS :=
SEED ?= 1
GENERATE_OPTS ?= --l-over-dmax 7
COMPACT_OPTS ?= --checkpoint-every 50000 --resume
SHEAR_OPTS ?= --strain-rate 0.5 --final-strain 0.15 --record-every 2e-3 --snapshot-at 0.02 0.05 0.1 \
  --checkpoint-every 50000 --resume
ANALYZE_OPTS ?= --no-particles
PORENET_CRITERIA ?= new
JOBS ?= 2
THREADS ?= 1
