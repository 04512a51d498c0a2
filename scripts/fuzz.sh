#!/bin/sh
# make fuzz: libFuzzer (clang, ASan + UBSan) on the state, pore-network and analysis readers,
# seeded with small valid files of each kind made by the tools of a normal build.
#   scripts/fuzz.sh BUILD_DIR FUZZ_BUILD_DIR SECONDS
set -e
B=$1; FB=$2; T=${3:-300}
command -v clang++ >/dev/null || { echo "make fuzz: clang++ is not installed (apt install clang libomp-dev)"; exit 77; }
cmake -S . -B "$FB" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DERODEM_FUZZ=ON \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$FB" --target fuzz_readers -j 2
C="$FB/fuzz-corpus"; mkdir -p "$C" "$FB/fuzz-findings"
if [ ! -f "$C/compacted.h5" ]; then
  $B/bin/generate -o "$C/sample.h5" --fc 0.2 --coarse 2 --seed 1 >/dev/null
  $B/bin/compact "$C/sample.h5" -o "$C/compacted.h5" --phi 30 --max-steps 200000 --unbalanced-tol 0.05 >/dev/null 2>&1 || cp "$C/sample.h5" "$C/compacted.h5"
  $B/bin/build-porenet -i "$C/compacted.h5" -o "$C/porenet.h5" >/dev/null 2>&1 || true
  $B/bin/analyze-micro "$C/compacted.h5" -o "$C/analysis.h5" --summary "$C/analysis.json" >/dev/null 2>&1 || true
  rm -f "$C/analysis.json"
fi
# -timeout above the probe's own limit (20 s + 1 s per 16 MB, lib/io/h5.cpp probe_unstamped):
# a file the HDF5 library loops on is refused by the probe (exit 3 "damaged file"), not a hang
LSAN_OPTIONS=suppressions=$(pwd)/scripts/lsan.supp "$FB/fuzz/fuzz_readers" -max_total_time="$T" -seed=1 -timeout=60 -rss_limit_mb=4096 \
  -artifact_prefix="$FB/fuzz-findings/" "$C"
