#!/bin/sh
# make rate (README "Strain rate at study size"): the study-size dense fc 0.2 sample (1,273 coarse, 69,352
# particles, L/D_max 7.5) compacted (phi_c 0, resumable) and sheared to 15 % at each rate
# (resumable: each shear checkpoints every 20,000 steps). Hours on 2 cores: run it in pieces,
# it continues where it stopped. Table: runs/rate/rate.md.
#   pipeline/rate/rate.sh BUILD_DIR [threads] [coarse]
set -e
B=$1/bin
T=${2:-2}
NC=${3:-1273}
D=runs/rate
mkdir -p $D
[ -f $D/g.h5 ] || $B/generate -o $D/g.h5 --fc 0.2 --coarse $NC --seed 1
[ -f $D/dense.h5 ] || $B/compact $D/g.h5 -o $D/dense.h5 --phi 0 --threads $T --checkpoint-every 20000 --resume
/usr/bin/python3 pipeline/rate/rate_table.py --run --bin $B --input $D/dense.h5 --out $D --threads $T \
  --rates 2 1 0.5 0.25 0.1 | tee $D/rate.md
