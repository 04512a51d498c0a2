#!/usr/bin/env python3
"""Error against run time of build-porenet's maximal-ball solver (issue 12).

For each --optimizer (constrained: the exact sequential LP; slsqp: NLopt SLSQP, the solver
before) and each --tol, builds the network of one state on one thread and prints the
stage times, the d50 of pores (number and volume) and of constrictions, and their
differences from the reference (constrained at the smallest tol), plus the share of the
reference's pores whose tetrahedra are the same set.

  porenet_solver.py --bin BIN --state STATE --out DIR [--tols 1e-4 1e-6 1e-8 1e-10]
"""
import argparse
import os
import subprocess
import sys

import h5py
import numpy as np


def d50(f, k):
    c = f["distributions/%s/cumulative" % k][:]
    d = f["distributions/%s/diameter" % k][:]
    return float(np.interp(0.5, c, d))


def pore_sets(f):
    p = f["tetrahedra/pore"][:]
    order = np.argsort(p, kind="stable")
    cuts = np.flatnonzero(np.diff(p[order])) + 1
    return {tuple(g) for g in np.split(order, cuts)}


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--state", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--tols", type=float, nargs="*", default=[1e-4, 1e-6, 1e-8, 1e-10])
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    runs = []
    for opt in ["constrained", "slsqp"]:
        for tol in a.tols:
            net = os.path.join(a.out, "net_%s_%g.h5" % (opt, tol))
            subprocess.run([os.path.join(a.bin, "build-porenet"), "-i", a.state, "-o", net,
                            "--threads", "1", "--optimizer", opt, "--tol", "%g" % tol],
                           check=True, capture_output=True)
            runs.append((opt, tol, net))
    ref = [r for r in runs if r[0] == "constrained"][-1]
    with h5py.File(ref[2], "r") as f:
        rd = {k: d50(f, k) for k in ["psd_number", "psd_volume", "csd_number"]}
        rsets = pore_sets(f)
    print("load average: %.2f %.2f %.2f" % os.getloadavg())
    print("reference: constrained, tol %g (%s)" % (ref[1], a.state))
    print("| optimizer | tol | pores | solver failures | inscribed s | merging s | constrictions s |"
          " tool s | PSD d50 (number) | PSD d50 (volume) | CSD d50 | pores as the reference |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for opt, tol, net in runs:
        with h5py.File(net, "r") as f:
            t = f["timings"].attrs
            s = f["summary"].attrs
            wall = float(f["provenance"].attrs["wall_time_s"])
            dd = {k: d50(f, k) for k in rd}
            same = len(pore_sets(f) & rsets) / len(rsets)
            cells = ["%+.3f %%" % (100 * (dd[k] / rd[k] - 1)) for k in ["psd_number", "psd_volume",
                                                                      "csd_number"]]
            print("| %s | %g | %d | %d | %.2f | %.2f | %.2f | %.2f | %s | %.2f %% |" % (
                opt, tol, int(s["n_pores"]), int(s["solver_failures"]), float(t["inscribed"]),
                float(t["merging"]), float(t["constrictions"]), wall, " | ".join(cells), 100 * same))


if __name__ == "__main__":
    main(sys.argv[1:])
