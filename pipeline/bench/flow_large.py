#!/usr/bin/python3
"""Time of the flow on a large pore network (issue 16: under 5 s at 180k spheres).

A compacted state is tiled by mirror images across its walls (a sphere touching a wall touches
its image, so the tiling is a valid packing with the sample's own pore geometry) until it
holds at least --target spheres, cropped along y to --target, imported (generate --from-text),
and its pore network built once; flow-porenet then runs --repeat times (one axis, and the
three axes) and the medians are printed with the network's size.

Usage: flow_large.py --bin BIN_DIR --state STATE --out DIR [--target 180000] [--repeat 3]"""
import argparse
import os
import statistics
import subprocess
import sys
import time

import h5py
import numpy as np


def sh(*cmd):
    r = subprocess.run([str(c) for c in cmd], check=True, capture_output=True, text=True)
    return r.stdout


def main(argv):
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--state", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--target", type=int, default=180000)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    with h5py.File(a.state, "r") as f:
        pos, rad = f["particles/all/position"][()], f["particles/all/radius"][()]
        lo, hi = f["walls/lo"][()], f["walls/hi"][()]
    fine_mm = 1e3 * 0.5 * (rad.min() + rad.max())  # the gap of a gap-graded sample
    P, R = pos.copy(), rad.copy()
    axis = 0
    while len(R) < a.target:  # mirror across the upper wall of x, then y, then z, ...
        h = hi[axis]
        Q = P.copy()
        Q[:, axis] = 2 * h - Q[:, axis]
        P, R = np.vstack([P, Q]), np.concatenate([R, R])
        hi = hi.copy()
        hi[axis] = 2 * h - lo[axis]
        axis = (axis + 1) % 3
    order = np.argsort(P[:, 1], kind="stable")[: a.target]  # crop along y
    P, R = P[order], R[order]
    txt = os.path.join(a.out, "spheres.txt")
    np.savetxt(txt, np.column_stack([P, R]), fmt="%.9e")
    b = a.bin
    st, net = os.path.join(a.out, "state.h5"), os.path.join(a.out, "net.h5")
    sh(os.path.join(b, "generate"), "--from-text", txt, "--fine-below-mm", "%.6g" % fine_mm,
       "-o", st)
    t0 = time.time()
    sh(os.path.join(b, "build-porenet"), "-i", st, "-o", net)
    t_net = time.time() - t0
    with h5py.File(net, "r") as f:
        n_pores = f["pores/inscribed_radius"].shape[0]
        n_con = f["constrictions/radius"].shape[0]
    rows = []
    for axes in (["1"], ["1", "2", "3"]):
        ts, out = [], ""
        for _ in range(a.repeat):
            t0 = time.time()
            out = sh(os.path.join(b, "flow-porenet"), net, "-o", os.path.join(a.out, "flow.h5"),
                     "--axis", *axes)
            ts.append(time.time() - t0)
        rows.append((" ".join(axes), statistics.median(ts), min(ts), max(ts), out.strip()))
    print("| spheres | pores | constrictions | build-porenet s |")
    print("|---|---|---|---|")
    print("| %d | %d | %d | %.1f |" % (len(R), n_pores, n_con, t_net))
    print()
    print("| flow-porenet --axis | median s | min s | max s |")
    print("|---|---|---|---|")
    for axes, med, mn, mx, _ in rows:
        print("| %s | %.2f | %.2f | %.2f |" % (axes, med, mn, mx))
    print()
    print(rows[-1][4])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
