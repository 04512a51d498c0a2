#!/bin/sh
# make peer-check: erodem and YADE shear the same compacted packings (issue 11 item 7; the
# shear part only: both codes start from erodem's compaction). Skipped (exit 77) without yade.
#   pipeline/peer/peer_check.sh BUILD_DIR [seeds]
set -e
B=$1/bin
SEEDS=${2:-"1 2 3"}
command -v yade >/dev/null 2>&1 || { echo "peer-check: yade is not installed (apt-get install yade): skipped"; exit 77; }
D=runs/peer
mkdir -p $D
files=""
for s in $SEEDS; do
  [ -f $D/c$s.h5 ] || { $B/generate -o $D/g$s.h5 --fc 0.3 --coarse 40 --seed $s >/dev/null
                        $B/compact $D/g$s.h5 -o $D/c$s.h5 --phi 0 --threads 2 >$D/c$s.log 2>&1; }
  files="$files $D/c$s.h5"
done
/usr/bin/python3 pipeline/peer/peer_shear.py --bin $B --out $D $files | tee $D/peer_shear.md
