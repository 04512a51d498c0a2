#!/usr/bin/python3
"""Time of the flow on a large pore network (README "Flow on the pore network": 180k spheres).

A compacted state is tiled by mirror images across its walls (a sphere touching a wall touches
its image, so the tiling is a valid packing with the sample's own pore geometry) until it
holds at least --target spheres, cropped along y to --target, imported (generate --from-text),
and its pore network built once; flow-porenet then runs --repeat times (one axis, and the
three axes) and the medians are printed with the network's size.

Then the accuracy knob: k along x and the solve's time against the CG's --tolerance, the error
against the tightest tolerance (1e-14).

Usage: flow_large.py --bin BIN_DIR --state STATE --out DIR [--target 180000] [--repeat 3]
                     [--tolerances 1e-6 1e-8 1e-10 1e-12 1e-14] [--threads 1 2]"""
import argparse
import os
import statistics
import subprocess
import sys
import time

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tiling import mirror_tiles  # noqa: E402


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
    ap.add_argument("--tolerances", type=float, nargs="*", default=[1e-6, 1e-8, 1e-10, 1e-12, 1e-14])
    ap.add_argument("--threads", type=int, nargs="*", default=[1, 2])
    ap.add_argument("--reuse", action="store_true", help="keep DIR/net.h5 if it is there")
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    P, R, _, _, fine_mm = mirror_tiles(a.state, a.target)
    order = np.argsort(P[:, 1], kind="stable")[: a.target]  # crop along y
    P, R = P[order], R[order]
    b = a.bin
    st, net = os.path.join(a.out, "state.h5"), os.path.join(a.out, "net.h5")
    t_net = float("nan")
    if not (a.reuse and os.path.exists(net)):
        txt = os.path.join(a.out, "spheres.txt")
        np.savetxt(txt, np.column_stack([P, R]), fmt="%.9e")
        sh(os.path.join(b, "generate"), "--from-text", txt, "--fine-below-mm", "%.6g" % fine_mm,
           "-o", st)
        t0 = time.time()
        sh(os.path.join(b, "build-porenet"), "-i", st, "-o", net)
        t_net = time.time() - t0
    with h5py.File(net, "r") as f:
        n_pores = f["pores/inscribed_radius"].shape[0]
        n_con = f["constrictions/radius"].shape[0]
    def run(*extra):
        out = sh(os.path.join(b, "flow-porenet"), net, "-o", os.path.join(a.out, "flow.h5"),
                 *extra)
        tim = [l for l in out.splitlines() if l.startswith("timings")][0]
        read = float(tim.split("read ")[1].split(",")[0])
        solve = float(tim.split("solve ")[1].split(";")[0])
        total = float(tim.split(" in ")[-1].split(" s")[0])
        with h5py.File(os.path.join(a.out, "flow.h5"), "r") as f:
            k = float(f["axis1"].attrs["permeability"])
        return read, solve, total, k, out.strip()

    print("| spheres | pores | constrictions | build-porenet s |")
    print("|---|---|---|---|")
    print("| %d | %d | %d | %.1f |" % (len(R), n_pores, n_con, t_net))
    print()
    print("| flow-porenet | threads | read s | solve s | whole tool s (median of %d) |" % a.repeat)
    print("|---|---|---|---|---|")
    last = ""
    for axes in (["1"], ["1", "2", "3"]):
        for th in a.threads:
            r = [run("--axis", *axes, "--threads", str(th)) for _ in range(a.repeat)]
            med = lambda j: statistics.median(x[j] for x in r)
            print("| --axis %s | %d | %.2f | %.2f | %.2f |" % (" ".join(axes), th, med(0), med(1),
                                                               med(2)))
            last = r[-1][4]
    print()
    print(last)
    print()
    if a.tolerances:
        res = {t: [run("--axis", "1", "--tolerance", "%g" % t) for _ in range(a.repeat)]
               for t in a.tolerances}
        kref = res[min(a.tolerances)][0][3]
        print("| --tolerance | k along x (m2) | relative error | solve s (median) |")
        print("|---|---|---|---|")
        for t in a.tolerances:
            k = res[t][0][3]
            print("| %g | %.9g | %.1e | %.2f |" % (t, k, abs(k - kref) / kref,
                                                  statistics.median(x[1] for x in res[t])))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
