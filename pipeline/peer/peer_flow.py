#!/usr/bin/python3
"""Permeability of the same packings in erodem (build-porenet + flow-porenet) and in YADE's
FlowEngine (pipeline/peer/yade_flow.py), with Kozeny-Carman: coarse spheres (fc 0) generated
once and compacted at several phi_c, the flow along x, one row per porosity
(data-schema/flow.md "Against YADE").

Usage: peer_flow.py --bin BIN_DIR --out DIR [--coarse 150] [--seed 1] [--phi 0 15 35]
                    [--law series]
Prints a Markdown table; writes DIR/peer_flow.json. Needs yade on PATH (exit 77 otherwise)."""
import argparse
import json
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def sh(*cmd):
    subprocess.run([str(c) for c in cmd], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)


def k_erodem(b, state, d, law):
    net, flow = os.path.join(d, "net.h5"), os.path.join(d, "flow.h5")
    sh(os.path.join(b, "build-porenet"), "-i", state, "-o", net)
    sh(os.path.join(b, "flow-porenet"), net, "-o", flow, "--axis", "1", "--law", law)
    with h5py.File(flow, "r") as f:
        return float(f["axis1"].attrs["permeability"])


def k_yade(b, state, d):
    sh(os.path.join(b, "erodem-export"), state, "--format", "text", "-o",
       os.path.join(d, "spheres.txt"))
    with h5py.File(state, "r") as f:
        lo, hi = f["walls/lo"][()].tolist(), f["walls/hi"][()].tolist()
    json.dump({"lo": lo, "hi": hi, "viscosity": 1e-3, "p_in": 1000.0, "p_out": 0.0},
              open(os.path.join(d, "scene.json"), "w"))
    sh("yade", "-n", "-x", os.path.join(HERE, "yade_flow.py"), d)
    return float(json.load(open(os.path.join(d, "yade_flow.json")))["k"])


def main(argv):
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--coarse", type=int, default=150)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--phi", type=float, nargs="+", default=[0, 15, 35])
    ap.add_argument("--law", default="series")
    a = ap.parse_args(argv)
    if not shutil.which("yade"):
        print("SKIP: yade is not installed")
        return 77
    os.makedirs(a.out, exist_ok=True)
    g = os.path.join(a.out, "g.h5")
    if not os.path.exists(g):
        sh(os.path.join(a.bin, "generate"), "-o", g, "--fc", "0", "--coarse", a.coarse, "--seed",
           a.seed)
    rows = []
    for phi in a.phi:
        d = os.path.join(a.out, f"phi{phi:g}")
        os.makedirs(d, exist_ok=True)
        c = os.path.join(d, "c.h5")
        if not os.path.exists(c):
            sh(os.path.join(a.bin, "compact"), g, "-o", c, "--phi", phi)
        with h5py.File(c, "r") as f:
            n = float(f["summary"].attrs["n"])
            r = f["particles/all/radius"][()]
        d32 = 2 * np.sum(r ** 3) / np.sum(r ** 2)
        kc = d32 ** 2 * n ** 3 / (180 * (1 - n) ** 2)  # Kozeny-Carman
        ke, ky = k_erodem(a.bin, c, d, a.law), k_yade(a.bin, c, d)
        rows.append({"phi_c": phi, "n": n, "k_erodem": ke, "k_yade": ky, "k_kc": kc})
    print(f"| phi_c | n | k erodem ({a.law}) | k YADE | YADE / erodem | erodem / KC | YADE / KC |")
    print("|---|---|---|---|---|---|---|")
    for w in rows:
        print(f"| {w['phi_c']:g} | {w['n']:.4f} | {w['k_erodem']:.3g} | {w['k_yade']:.3g} | "
              f"{w['k_yade'] / w['k_erodem']:.2f} | {w['k_erodem'] / w['k_kc']:.3f} | "
              f"{w['k_yade'] / w['k_kc']:.3f} |")
    json.dump(rows, open(os.path.join(a.out, "peer_flow.json"), "w"), indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
