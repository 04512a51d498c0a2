#!/bin/sh
# DEM scaling (issue 12 item 4, README "Performance"): cost per particle-step and memory of the
# shear-stage step loop on 1 and 2 threads against the number of particles. The scenes are
# compacted states of the pipeline (generate + compact, dense, fc 0.3, Gr 3); the largest are
# mirror tilings of the 10k one (bench_dem --tile K: K^3 copies, 81k at K 2 ... 1.27M at K 5).
# A tiling is not in equilibrium: a particle that touched a wall (force k_n delta / 2) now
# touches its image with twice the overlap in series stiffness k_n / 2, twice the force; the
# unbalanced ratio starts at 0.4 (0.0004 untiled) and fines near the planes lose contacts, so
# compare costs at the contacts per particle printed after the timing.
#   pipeline/bench/scaling.sh BUILD_DIR STATE_2K STATE_10K [STATE_70K]
# prints one line per scene and thread count; short runs (200 steps after a 100-step warm-up)
set -eu
B=$1
S2=$2
S10=$3
S70=${4:-}
D=$(mktemp -d)
run() { # label state tile
  "$B/bench/bench_dem" --state "$2" --tile "$3" --dir "$D" --threads 1 2 --repeats 3 --steps 200 \
    --warmup 100 2>&1 | sed -n "s/^/$1: /p" | grep -E "scene|threads [12]:|memory"
}
run 2k "$S2" 1
run 10k "$S10" 1
[ -n "$S70" ] && run 70k "$S70" 1
run 81k-tiled "$S10" 2
run 274k-tiled "$S10" 3
run 1.27M-tiled "$S10" 5
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
rm -rf "$D"
