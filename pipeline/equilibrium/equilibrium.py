#!/usr/bin/python3
"""Equilibrium criterion against cost (METHODS 2.4, 7): compacts one sample per density to a
tight tolerance and reports, for each tolerance of each unbalanced-force measure, the step
where the measure first fell below it (with the servo stresses within 1 %) and the void
ratio there against the converged one.

  measures: `unbalanced` (over particles with >= 2 contacts, erodem's criterion) and
            `unbalanced_all` (every particle: METHODS 2.4 literally, YADE's unbalancedForce)

Usage: equilibrium.py --bin build/bin --out runs/equilibrium [--coarse 150] [--fc 0.2]
       [--densities 0,35] [--threads 2]   (make equilibrium)
"""
import argparse
import os
import subprocess
import sys

import h5py
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--coarse", type=int, default=150)
    ap.add_argument("--fc", type=float, default=0.2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--densities", default="0,35", help="compaction friction angles phi_c (deg)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--tight", type=float, default=1e-4, help="tolerance of the reference run")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    tag = f"fc{a.fc}-c{a.coarse}-s{a.seed}"
    smp = os.path.join(a.out, f"{tag}.h5")
    if not os.path.exists(smp):
        subprocess.run([os.path.join(a.bin, "generate"), "-o", smp, "--fc", str(a.fc), "--coarse",
                        str(a.coarse), "--seed", str(a.seed)], check=True, stdout=subprocess.DEVNULL)
    lines = [f"# Equilibrium criterion: `generate --fc {a.fc} --coarse {a.coarse} --seed {a.seed}`, "
             f"compacted to unbalanced < {a.tight}", ""]
    for phi in a.densities.split(","):
        out = os.path.join(a.out, f"{tag}-phi{phi}.h5")
        if not os.path.exists(out):
            with open(out + ".log", "w") as log:
                subprocess.run([os.path.join(a.bin, "compact"), smp, "-o", out, "--phi", phi,
                                "--threads", str(a.threads), "--unbalanced-tol", str(a.tight),
                                "--max-steps", "2000000"], check=True, stdout=log, stderr=log)
        with h5py.File(out, "r") as f:
            o = f["observables"]
            step = o["e"]["step"][()]
            e, p, ph = o["e"]["value"][()], o["p"]["value"][()], o["phase"]["value"][()]
            target = f["summary"].attrs["stress_target"]
            n = f["particles/all/id"].shape[0]
            ef = e[-1]
            lines += [f"## phi_c = {phi} deg ({n} particles): converged e = {ef:.5f} at step {step[-1]}",
                      "", "| tolerance | measure | first step below | e there - converged e |",
                      "|---|---|---|---|"]
            ok = (ph >= 1) & (np.abs(p - target) < 0.01 * target)
            for tol in (0.02, 0.01, 0.005, 0.002, 0.001):
                for name in ("unbalanced", "unbalanced_all"):
                    u = o[name]["value"][()]
                    idx = np.where(ok & (u < tol))[0]
                    if len(idx):
                        i = idx[0]
                        lines.append(f"| {tol} | {name} | {step[i]} | {e[i] - ef:+.5f} |")
                    else:
                        lines.append(f"| {tol} | {name} | never | |")
            lines.append("")
    text = "\n".join(lines)
    with open(os.path.join(a.out, f"{tag}.md"), "w") as fo:
        fo.write(text + "\n")
    print(text)


if __name__ == "__main__":
    sys.exit(main())
