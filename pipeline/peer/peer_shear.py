#!/usr/bin/python3
"""Drained triaxial shear of the same compacted packing in erodem and YADE (`make peer-check`,
METHODS Appendix A): prints (q/p)_max, its strain, eps_v at the end and the largest lateral
stress error of both codes. YADE gets positions and radii only (no contact history) and
re-stabilises at the confining stress first; the same fixed dt as erodem's shear.

Usage: peer_shear.py --bin build/bin --out DIR compacted.h5 [...]
       [--strain-rate 2] [--final-strain 0.08] [--threads 1]
Exits 77 when `yade` is absent.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def summary_of_series(e1, s1, s2, s3, ev, target):
    p = (s1 + s2 + s3) / 3
    qp = (s1 - 0.5 * (s2 + s3)) / p
    i = int(np.argmax(qp))
    lat = max(np.max(np.abs(s2 - target)), np.max(np.abs(s3 - target))) / target
    return qp[i], e1[i], ev[-1], lat


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--strain-rate", type=float, default=2.0)
    ap.add_argument("--final-strain", type=float, default=0.08)
    ap.add_argument("--record-every", type=float, default=1e-3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("inputs", nargs="+")
    a = ap.parse_args()
    if shutil.which("yade") is None:
        print("yade is not installed: skipped")
        return 77
    os.makedirs(a.out, exist_ok=True)
    print("| input | code | (q/p)_max | eps_1 at peak | eps_v at end | max lateral error |")
    print("|---|---|---|---|---|---|")
    for inp in a.inputs:
        # the folder and the file name: peer_check.sh passes compact/g<seed>_phi0/erodem.h5
        tag = "_".join(os.path.splitext(os.path.normpath(inp))[0].split(os.sep)[-2:])
        d = os.path.join(a.out, tag)
        os.makedirs(d, exist_ok=True)
        sh = os.path.join(d, "erodem.shear.h5")
        subprocess.run([os.path.join(a.bin, "shear"), "-i", inp, "-o", sh, "--strain-rate",
                        str(a.strain_rate), "--final-strain", str(a.final_strain), "--record-every",
                        str(a.record_every), "--threads", str(a.threads), "--force"], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with h5py.File(sh, "r") as f:
            o = f["observables"]
            g = lambda n: o[n]["value"][()]
            target = f["summary"].attrs["confining"]
            dt = float(f["summary"].attrs["dt"])
            er = summary_of_series(g("eps_1"), g("s1"), g("s2"), g("s3"), g("eps_v"), target)
        with h5py.File(inp, "r") as f:
            x = f["particles/all/position"][()]
            r = f["particles/all/radius"][()]
            m = dict(f["material"].attrs)
            lo, hi = f["walls/lo"][()], f["walls/hi"][()]
        np.savetxt(os.path.join(d, "packing.txt"), np.column_stack([x, r]), fmt="%.10g")
        scene = {"young": m["kn_over_d"], "poisson": m["kt_over_kn"], "friction_deg": 35.0,
                 "density": m["density"], "damping": m["damping"], "lo": lo.tolist(),
                 "hi": hi.tolist(), "dt": dt, "stress": target, "strain_rate": a.strain_rate,
                 "final_strain": a.final_strain, "record_every": a.record_every}
        json.dump(scene, open(os.path.join(d, "scene.json"), "w"))
        with open(os.path.join(d, "yade.log"), "w") as log:
            subprocess.run(["yade", "-n", "-x", "-j1", os.path.join(HERE, "yade_shear.py"), d],
                           check=True, stdout=log, stderr=log)
        y = np.loadtxt(os.path.join(d, "yade_series.txt"))
        yr = summary_of_series(y[:, 0], y[:, 1], y[:, 2], y[:, 3], y[:, 4], target)
        for code, v in (("erodem", er), ("YADE", yr)):
            print(f"| {tag} | {code} | {v[0]:.4f} | {v[1]:.4f} | {v[2]:+.4f} | {v[3]:.4f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
