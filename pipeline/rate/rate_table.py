#!/usr/bin/python3
"""Rate convergence of the drained shear (README "Strain rate at study size"): one compacted sample sheared at
several strain rates (and density scalings); prints per run the strain rate, inertia number,
(q/p)_max, its strain, eps_v at the final strain, the largest lateral stress error, steps and
wall time, and (q/p)_max relative to the slowest run of the table.

Usage: rate_table.py sheared.h5 [...]      (the files of one sample)
       rate_table.py --run --bin build/bin --input compacted.h5 --out DIR
                     [--rates 2 1 0.5 0.25 0.1] [--final-strain 0.15] [--threads 1]
With --run it shears the input at each rate not yet in DIR (resumable: checkpoints every
20,000 steps) and then prints the table of DIR/s<rate>.h5.
"""
import argparse
import os
import subprocess
import sys

import h5py


def row(path):
    with h5py.File(path, "r") as f:
        s = f["summary"].attrs
        o = f["observables"]
        e1 = o["eps_1"]["value"][()]
        ev = o["eps_v"]["value"][()]
        rate = float(s["strain_rate"]) if "strain_rate" in s else float("nan")
        ds = float(s["density_scaling"]) if "density_scaling" in s else 1.0
        return dict(file=os.path.basename(path), rate=rate, ds=ds, I=float(s["inertia_number"]),
                    qp=float(s["qp_max"]), eps_peak=float(s["eps_at_peak"]), eps1=float(e1[-1]),
                    epsv=float(ev[-1]), lat=float(s["max_lateral_stress_error"]),
                    steps=int(s["steps"]), wall=float(f["provenance"].attrs["wall_time_s"]),
                    )


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="*")
    ap.add_argument("--run", action="store_true")
    ap.add_argument("--bin")
    ap.add_argument("--input")
    ap.add_argument("--out")
    ap.add_argument("--rates", type=float, nargs="+", default=[2, 1, 0.5, 0.25, 0.1])
    ap.add_argument("--final-strain", type=float, default=0.15)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    files = list(a.files)
    if a.run:
        if not (a.bin and a.input and a.out):
            ap.error("--run needs --bin, --input and --out")
        os.makedirs(a.out, exist_ok=True)
        for r in a.rates:
            out = os.path.join(a.out, "s%g.h5" % r)
            if not os.path.exists(out):
                with open(out + ".log", "w") as log:
                    subprocess.run([os.path.join(a.bin, "shear"), "-i", a.input, "-o", out,
                                    "--strain-rate", str(r), "--final-strain", str(a.final_strain),
                                    "--threads", str(a.threads), "--checkpoint-every", "20000",
                                    "--resume"], check=True, stdout=log, stderr=log)
            files.append(out)
    if not files:
        ap.error("no sheared files")
    rows = sorted((row(p) for p in files), key=lambda r: r["rate"] / r["ds"], reverse=True)
    ref = rows[-1]["qp"]
    print("| strain rate (/s) | F | I | (q/p)_max | vs slowest | eps_1 at peak | eps_v at eps_1 = %.2f | lateral error | steps | wall s |"
          % rows[-1]["eps1"])
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %g | %g | %.2g | %.4f | %+.1f %% | %.4f | %+.4f | %.2g | %d | %.0f |"
              % (r["rate"], r["ds"], r["I"], r["qp"], 100 * (r["qp"] / ref - 1), r["eps_peak"],
                 r["epsv"], r["lat"], r["steps"], r["wall"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
