#!/usr/bin/env bash
# DEM benchmark (issue 12, README "Performance"): the shear-stage step loop (friction 35 deg,
# axis 1 at a strain rate, axes 2 and 3 servo-controlled at 100 kPa, damping 0.3, fixed dt)
# on real packings made by the pipeline itself (`generate` + `compact`), timed in erodem on 1
# and 2 threads and, on the same packing, in LAMMPS (1 and 2 MPI ranks; OpenMP when its
# OPENMP package is there) and YADE (-j1, -j2), with the ratios peer/erodem per worker count
# and the load average. A peer that is not installed is skipped with a line saying so.
#
# Usage: run_bench.sh BUILD_DIR   (`make bench` passes build)
# Env:
#   BENCH_SCENES   scenes, "fc<F>-<dense|loose>-<N>[k]" each (default: fc 0.3 and 0.2, dense
#                  and loose, 10k; "" for none, e.g. with BENCH_STATES). dense: compact --phi 0,
#                  loose: --phi 35; N: the
#                  generate --total budget; Gr = 3 and seed 1. The full set of issue 12
#                  (10k, 50k, 200k): BENCH_SCENES="$(pipeline/bench/run_bench.sh --all-scenes)".
#   BENCH_STATES   extra scenes from states made elsewhere, "name=path/state.h5" each (e.g. a
#                  study-size sample of `make rate`: "fc0.2-dense-69k=runs/rate/dense.h5");
#                  timed like the cached scenes, never remade.
#   BENCH_STEPS (400), BENCH_WARMUP (200), BENCH_REPEATS (5): per timed repeat, medians.
#   BENCH_PEERS    "lammps yade" (default): the peers to run; "" for erodem alone.
#   BENCH_DEM_OPTS more options of bench_dem, e.g. "--morton" for a state compacted before
#                  compact wrote Morton order (the peers' scenes are written from the same
#                  loaded state, so every code gets the same order).
#   BENCH_COMPACT_THREADS (2): compact's threads when a scene is made.
# Scenes are made once and cached in BUILD_DIR/bench/scenes/<scene>/state.h5 (a compaction
# interrupted is resumed from its checkpoint on the next run: --checkpoint-every 20000
# --resume). Making the default four on this 2-core machine takes ~40 min (10k dense 14-18
# min each, loose 4 min); 50k and 200k take hours (README "Performance").
# Results: BUILD_DIR/bench/results.md.
set -euo pipefail
all_scenes="fc0.3-dense-10k fc0.2-dense-10k fc0.3-loose-10k fc0.2-loose-10k
fc0.3-dense-50k fc0.2-dense-50k fc0.3-loose-50k fc0.2-loose-50k
fc0.3-dense-200k fc0.2-dense-200k fc0.3-loose-200k fc0.2-loose-200k"
if [ "${1:-}" = "--all-scenes" ]; then
  echo $all_scenes
  exit 0
fi
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
scenes=${BENCH_SCENES-"fc0.3-dense-10k fc0.2-dense-10k fc0.3-loose-10k fc0.2-loose-10k"}
declare -A given=()
for kv in ${BENCH_STATES:-}; do
  if [[ $kv != *=* || ! -f ${kv#*=} ]]; then
    echo "BENCH_STATES: '$kv' is not name=path to an existing state file" >&2
    exit 2
  fi
  given[${kv%%=*}]=${kv#*=}
  scenes="$scenes ${kv%%=*}"
done
steps=${BENCH_STEPS:-400}
warmup=${BENCH_WARMUP:-200}
repeats=${BENCH_REPEATS:-5}
peers=${BENCH_PEERS-"lammps yade"}
cthreads=${BENCH_COMPACT_THREADS:-2}
py=/usr/bin/python3
bench="$build/bench/bench_dem"
results="$build/bench/results.md"
mkdir -p "$build/bench"
load() { cut -d' ' -f1-3 /proc/loadavg; }

have_peer() { case " $peers " in *" $1 "*) return 0 ;; esac; return 1; }
lammps="not run (BENCH_PEERS)"
if have_peer lammps; then
  lammps="not installed"
  # (the help into a variable first: grep -q closing the pipe would fail lmp under pipefail)
  lmp_help=$(lmp -h 2>/dev/null || true)
  if command -v lmp >/dev/null 2>&1 && [[ $lmp_help == *gran/hooke/history* ]]; then
    lammps=yes
  else
    echo "LAMMPS not installed (Debian package lammps, lmp with GRANULAR): no LAMMPS comparison"
  fi
fi
yade="not run (BENCH_PEERS)"
if have_peer yade; then
  yade="not installed"
  if command -v yade >/dev/null 2>&1; then
    yade=yes
  else
    echo "YADE not installed (Debian package yade): no YADE comparison"
  fi
fi
state_ok=yes
bench_help=$("$bench" --help 2>/dev/null || true)
if [[ $bench_help != *--state* ]]; then
  state_ok=no
  echo "bench_dem has no --state: timing its built-in packing instead of the pipeline's scenes"
  scenes=builtin-10k
fi

# make (or resume) one scene: generate + compact into the cache
make_scene() {
  local name=$1 cache=$2 fc dens n phi
  if [[ ! $name =~ ^fc([0-9.]+)-(dense|loose)-([0-9]+)(k?)$ ]]; then
    echo "scene name '$name' is not fc<F>-<dense|loose>-<N>[k]" >&2
    return 2
  fi
  fc=${BASH_REMATCH[1]}
  dens=${BASH_REMATCH[2]}
  n=${BASH_REMATCH[3]}
  [ -n "${BASH_REMATCH[4]}" ] && n=$((n * 1000))
  phi=0
  [ "$dens" = loose ] && phi=35
  mkdir -p "$cache"
  local t0=$SECONDS
  if [ ! -f "$cache/g.h5" ]; then
    "$build/bin/generate" -o "$cache/g.h5.tmp" --fc "$fc" --total "$n" --seed 1 \
      >"$cache/generate.log" 2>&1 || return 1
    mv "$cache/g.h5.tmp" "$cache/g.h5" || return 1
  fi
  echo "scene $name: compacting (generate --fc $fc --total $n --seed 1; compact --phi $phi" \
    "--threads $cthreads), log $cache/compact.log"
  "$build/bin/compact" "$cache/g.h5" -o "$cache/state.h5" --phi "$phi" --threads "$cthreads" \
    --checkpoint-every 20000 --resume >>"$cache/compact.log" 2>&1 || return 1
  touch "$cache/ok"
  echo "scene $name: made in $((SECONDS - t0)) s"
}

val() { awk -v t="$2" '$1 == t {print $'"$3"'}' "$1" 2>/dev/null; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (a == "" || b == "" || b == 0) print "-"; else printf "%.2fx", a / b }'; }
fmt() { if [ -z "$1" ]; then echo "-"; else printf "%.3f" "$1"; fi; }

echo "DEM benchmark: scenes $scenes; $repeats x $steps steps after $warmup; $(nproc) cores;" \
  "load average $(load) at $(date -u '+%Y-%m-%d %H:%M UTC')"
rows=()
for name in $scenes; do
  dir="$build/bench/dem/$name"
  mkdir -p "$dir"
  rm -f "$dir/erodem.txt" "$dir/lammps.txt" "$dir/yade.txt"
  args=(--dir "$dir" --steps "$steps" --warmup "$warmup" --repeats "$repeats" --threads 1 2)
  # shellcheck disable=SC2206 # words of the option string on purpose
  args+=(${BENCH_DEM_OPTS:-})
  if [ "$state_ok" = yes ]; then
    if [ -n "${given[$name]:-}" ]; then
      args+=(--state "${given[$name]}")
    else
      cache="$build/bench/scenes/$name"
      if [ ! -f "$cache/ok" ] && ! make_scene "$name" "$cache"; then
        echo "scene $name: could not be made (see $cache/*.log), skipped"
        continue
      fi
      args+=(--state "$cache/state.h5")
    fi
  else
    args+=(--particles 10000)
  fi
  l0=$(load)
  echo "== $name (load average $l0)"
  "$bench" "${args[@]}" | tee "$dir/erodem.log"
  scene_line=$(grep -E '^scene: [0-9]+ particles' "$dir/erodem.log" | head -1 || true)
  np=$(echo "$scene_line" | awk '{print $2}')
  cpp=$(echo "$scene_line" | sed -n 's/.*, \([0-9.]*\) contacts per particle.*/\1/p')
  zm=$(echo "$scene_line" | sed -n 's/.*Z_mech \([0-9.]*\).*/\1/p')
  rat=$(echo "$scene_line" | sed -n 's/.*rattlers \([0-9.]*\) %.*/\1/p')
  # contacts per particle at the end of the 1-worker timing, erodem's from its contact count
  ecpp=$(sed -n 's/^erodem threads 1: .*; \([0-9]*\) contacts.*/\1/p' "$dir/erodem.log" |
    awk -v n="$np" 'NF {printf "%.3f", $1 / n}')
  e1=$(val "$dir/erodem.txt" 1 2)
  e2=$(val "$dir/erodem.txt" 2 2)
  if [ "$lammps" = yes ]; then
    "$py" "$here/lammps_scene.py" "$dir" --workers 1 2 | tee "$dir/lammps.log" || true
    for j in 1 2; do
      echo "ratio LAMMPS/erodem on $j worker(s): $(ratio "$(val "$dir/lammps.txt" $j 2)" "$(val "$dir/erodem.txt" $j 2)") wall time"
    done
  fi
  if [ "$yade" = yes ]; then
    : >"$dir/yade.txt"
    for j in 1 2; do
      out=$(yade -n -x -j$j "$here/yade_scene.py" "$dir" 2>/dev/null | grep '^YADE' || true)
      echo "$out" | sed "s/^/YADE -j$j: /"
      y=$(echo "$out" | awk '/YADE_US_PER_PARTICLE_STEP/ {print $2}')
      yc=$(echo "$out" | awk '/YADE_US_PER_PARTICLE_STEP/ {print $NF}')
      yn=$(echo "$out" | sed -n 's/.* \([0-9.]*\) contacts per particle.*/\1/p')
      [ -n "$y" ] && echo "$j $y $yc ${yn:--}" >>"$dir/yade.txt"
      echo "ratio YADE/erodem on $j thread(s): $(ratio "$y" "$(val "$dir/erodem.txt" $j 2)") wall time"
    done
  fi
  l1=$(load)
  echo "load average after $name: $l1"
  rows+=("| **$name** | $np particles, $cpp contacts per particle, Z_mech $zm, rattlers $rat % | load $l0 to $l1 | | | |")
  # one row per code: wall (CPU) on 1 and 2 workers, ratio to erodem (wall) per worker count
  row() { # name file contacts
    local f=$2 w1 w2 c1 c2
    w1=$(val "$f" 1 2) w2=$(val "$f" 2 2) c1=$(val "$f" 1 3) c2=$(val "$f" 2 3)
    if [ -z "$w1$w2" ]; then
      rows+=("| $1 | - | - | - | - | - |")
      return
    fi
    rows+=("| $1 | $3 | $(fmt "$w1") ($(fmt "$c1")) | $(fmt "$w2") ($(fmt "$c2")) | $(ratio "$w1" "$e1") | $(ratio "$w2" "$e2") |")
  }
  row erodem "$dir/erodem.txt" "${ecpp:--}"
  if [ "$lammps" = yes ]; then
    row "LAMMPS (MPI ranks)" "$dir/lammps.txt" "$(val "$dir/lammps.txt" 1 4 | awk 'NF {printf "%.3f", $1}')"
  else
    rows+=("| LAMMPS | $lammps | | | | |")
  fi
  if [ "$yade" = yes ]; then
    row "YADE (-jN)" "$dir/yade.txt" "$(val "$dir/yade.txt" 1 4)"
  else
    rows+=("| YADE | $yade | | | | |")
  fi
done
{
  echo "us per particle-step, wall time (process CPU time in brackets), medians of $repeats x" \
    "$steps steps after $warmup; workers: erodem threads, LAMMPS MPI ranks, YADE -j;" \
    "contacts per particle: in each code after its 1-worker timing (the scene line: the" \
    "compacted state's); $(nproc) cores; $(date -u '+%Y-%m-%d %H:%M UTC'), load average at the" \
    "end $(load)"
  echo
  echo "| code | contacts per particle | 1 worker | 2 workers | / erodem, 1 | / erodem, 2 |"
  echo "|---|---|---|---|---|---|"
  printf '%s\n' "${rows[@]}"
} >"$results"
echo
cat "$results"
