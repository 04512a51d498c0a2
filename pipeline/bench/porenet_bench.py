#!/usr/bin/python3
"""Time of build-porenet on real compacted states (README "Pore network performance").

A compacted state is tiled by its mirror images across its walls (as flow_large.py does: a
sphere touching a wall touches its image, so the tiling is a valid packing with the sample's
own pore geometry) until it holds the largest target, then cropped to each target size (10k,
25k, 50k, 180k by default): the spheres nearest the tiled box's centre in the box's own
shape (max over axes of |x - centre| / half-edge), so a crop below the state's size is a
block of the state itself, imported (generate --from-text) and cached in --out. build-porenet runs --repeat
times per size and thread count; the medians of its step timings are printed with the load
average, and the merge time against N with its log-log slope (N log N has slope ~1.1).

Usage: porenet_bench.py --bin BIN_DIR --state STATE --out DIR [--sizes 10000 25000 50000
                        180000] [--repeat 3] [--threads 1 2]"""
import argparse
import math
import os
import statistics
import subprocess
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tiling import mirror_tiles  # noqa: E402


def sh(*cmd):
    r = subprocess.run([str(c) for c in cmd], check=True, capture_output=True, text=True)
    return r.stdout


def make_states(a):
    P, R, lo, hi, fine_mm = mirror_tiles(a.state, max(a.sizes))
    # crop to a box of the tiled box's shape around its centre (the faces are cut)
    c, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    order = np.argsort(np.max(np.abs(P - c) / half, axis=1), kind="stable")
    out = {}
    for n in a.sizes:
        st = os.path.join(a.out, "state_%d.h5" % n)
        if not os.path.exists(st):
            txt = os.path.join(a.out, "spheres_%d.txt" % n)
            np.savetxt(txt, np.column_stack([P[order[:n]], R[order[:n]]]), fmt="%.9e")
            sh(os.path.join(a.bin, "generate"), "--from-text", txt, "--fine-below-mm",
               "%.6g" % fine_mm, "-o", st)
            os.remove(txt)
        out[n] = st
    return out


def run(a, st, threads):
    net = os.path.join(a.out, "net.h5")
    sh(os.path.join(a.bin, "build-porenet"), "-i", st, "-o", net, "--threads", threads)
    with h5py.File(net, "r") as f:
        t = {k: float(v) for k, v in f["timings"].attrs.items()}
        s = f["summary"].attrs
        t["n_pores"], t["n_constr"] = int(s["n_pores"]), int(s["n_constrictions"])
        t["n_tets"] = int(s["n_tets"])
        t["wall"] = float(f["provenance"].attrs["wall_time_s"])
    return t


def main(argv):
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--state", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--sizes", type=int, nargs="*", default=[10000, 25000, 50000, 180000])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, nargs="*", default=[1, 2])
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    states = make_states(a)
    steps = ["triangulation", "inscribed", "merging", "pores", "constrictions", "total", "wall"]
    print("load average before: %.2f %.2f %.2f" % os.getloadavg())
    print("| spheres | tets | pores | constrictions | threads | " + " | ".join(steps) + " |")
    print("|---" * (5 + len(steps)) + "|")
    merge1 = {}
    for n in a.sizes:
        for th in a.threads:
            r = [run(a, states[n], str(th)) for _ in range(a.repeat)]
            med = {k: statistics.median(x[k] for x in r) for k in steps}
            if th == a.threads[0]:
                merge1[n] = med["merging"]
            print("| %d | %d | %d | %d | %d | " % (n, r[0]["n_tets"], r[0]["n_pores"],
                                                   r[0]["n_constr"],
                                                   th) +
                  " | ".join("%.2f" % med[k] for k in steps) + " |", flush=True)
    print("load average after: %.2f %.2f %.2f" % os.getloadavg())
    ns = sorted(merge1)
    print("merging (s, %d thread, median of %d) against N:" % (a.threads[0], a.repeat))
    for i, n in enumerate(ns):
        slope = ""
        if i > 0 and merge1[ns[i - 1]] > 0 and merge1[n] > 0:
            slope = "  log-log slope from %d: %.2f" % (
                ns[i - 1], math.log(merge1[n] / merge1[ns[i - 1]]) / math.log(n / ns[i - 1]))
        print("  N %7d  %.3f s  %.2f us per sphere%s" % (n, merge1[n], 1e6 * merge1[n] / n, slope))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
