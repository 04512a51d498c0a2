#!/bin/sh
# make peer-check (README "Drained shear"): erodem and YADE side by side on the same generated clouds
# (fc 0.3, 40 coarse, seeds 1-3):
#   1. compaction: both codes compact each cloud dense (phi_c 0) and loose (phi_c 35 deg) with
#      the same protocol (pipeline/peer/peer_compact.py, yade_compact.py);
#   2. drained shear: both codes shear erodem's dense packings (peer_shear.py, yade_shear.py).
# Tables: runs/peer/peer_compact.md, runs/peer/peer_shear.md. Skipped (exit 77) without yade.
#   pipeline/peer/peer_check.sh BUILD_DIR [seeds]
set -e
B=$1/bin
SEEDS=${2:-"1 2 3"}
command -v yade >/dev/null 2>&1 || { echo "peer-check: yade is not installed (apt-get install yade): skipped"; exit 77; }
D=runs/peer
mkdir -p $D
clouds=""
dense=""
for s in $SEEDS; do
  [ -f $D/g$s.h5 ] || $B/generate -o $D/g$s.h5 --fc 0.3 --coarse 40 --seed $s >/dev/null
  clouds="$clouds $D/g$s.h5"
  dense="$dense $D/compact/g${s}_phi0/erodem.h5"
done
/usr/bin/python3 pipeline/peer/peer_compact.py --bin $B --out $D/compact --phi 0 35 $clouds | tee $D/peer_compact.md
/usr/bin/python3 pipeline/peer/peer_shear.py --bin $B --out $D $dense | tee $D/peer_shear.md
/usr/bin/python3 pipeline/peer/peer_flow.py --bin $B --out $D/flow | tee $D/peer_flow.md
