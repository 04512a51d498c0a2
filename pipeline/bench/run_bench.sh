#!/usr/bin/env bash
# DEM benchmark (issue 3): erodem's cost per particle-step on 1 and 2 threads, the
# same scene in YADE (when installed) and the ratio. Usage: run_bench.sh BUILD_DIR
# (`make bench` passes build). Env: BENCH_PARTICLES (10000), BENCH_STEPS (400),
# BENCH_REPEATS (5).
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
dir="$build/bench/dem"
mkdir -p "$dir"
"$build/bench/bench_dem" --dir "$dir" --particles "${BENCH_PARTICLES:-10000}" \
  --steps "${BENCH_STEPS:-400}" --repeats "${BENCH_REPEATS:-5}" --threads 1 2
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
if ! command -v yade >/dev/null 2>&1; then
  echo "YADE not installed (Debian package yade): no comparison"
  exit 0
fi
for j in 1 2; do
  line=$(yade -n -x -j$j "$here/yade_scene.py" "$dir" 2>/dev/null | grep '^YADE' | tail -2)
  echo "$line" | sed "s/^/YADE -j$j: /"
  y=$(echo "$line" | awk '/YADE_US_PER_PARTICLE_STEP/ {print $2}')
  yc=$(echo "$line" | awk '/YADE_US_PER_PARTICLE_STEP/ {print $NF}')
  o=$(awk -v t=$j '$1 == t {print $2}' "$dir/erodem.txt")
  oc=$(awk -v t=$j '$1 == t {print $3}' "$dir/erodem.txt")
  awk -v y="$y" -v o="$o" -v yc="$yc" -v oc="$oc" -v j=$j 'BEGIN {
    printf "ratio YADE/erodem on %d thread(s): %.2fx wall time, %.2fx CPU time\n", j, y / o, yc / oc}'
done
