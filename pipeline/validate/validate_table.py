#!/usr/bin/env python3
"""The tables of the `validate` campaign (pipeline/campaigns/validate.mk) from what is finished
under RUN (default runs/validate): per fine content and density the compacted state's e, e_c,
e_f, n, coordination by category (N_C^CC, N_C^CF as the study counts it, N_F^FF, Z_mech) and
particles, and its drained shear's (q/p)_max, axial strain at the peak, (q/p)_residual, eps_v
at the final strain and the largest lateral stress error; the producing version (provenance)
and the wall time of each stage. Prints Markdown; --out writes it (the committed copies live in
pipeline/validate/, one file per finished piece)."""
import argparse
import glob
import os
import re
import sys

import h5py


def read(path):
    with h5py.File(path, "r") as f:
        s = {k: f["summary"].attrs[k] for k in f["summary"].attrs}
        pv = f["provenance"].attrs
        s["_version"] = pv["project_version"]
        s["_wall"] = float(pv["wall_time_s"])
        s["_N"] = int(f["particles/all/radius"].shape[0])
        if "observables" in f and "eps_v" in f["observables"]:
            s["_eps_v_end"] = float(f["observables/eps_v/value"][-1])
            s["_eps_1_end"] = float(f["observables/eps_1/value"][-1])
    return s


def f4(v, p=4):
    return "–" if v is None else f"{v:.{p}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--run", default="runs/validate")
    ap.add_argument("--out")
    a = ap.parse_args()
    rows, versions = [], set()
    fcs = sorted({float(m.group(1)) for d in glob.glob(os.path.join(a.run, "fc*"))
                  if (m := re.match(r"fc([0-9.]+)$", os.path.basename(d)))})
    for fc in fcs:
        for dens in ("dense", "loose"):
            base = os.path.join(a.run, f"fc{fc:.4g}", dens)
            if not os.path.exists(base + ".h5"):
                continue
            c = read(base + ".h5")
            versions.add(c["_version"])
            sh = base + "/intact.shear.h5"
            s = read(sh) if os.path.exists(sh) else None
            if s:
                versions.add(s["_version"])
            rows.append("| {:g} | {} | {} | {} | {} | {} | {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {} | {} | {} | {} | {} | {} | {:.0f} | {} |".format(
                fc, dens, c["_N"], f4(c.get("e")), f4(c.get("e_c")), f4(c.get("e_f")), f4(c.get("n")),
                c.get("N_C_CC", float("nan")), c.get("N_C_CF_study", float("nan")),
                c.get("N_F_FF", float("nan")), c.get("Z_mech", float("nan")),
                f4(s and s.get("qp_max")), f4(s and s.get("eps_at_peak"), 3),
                f4(s and s.get("qp_residual")),
                f4(s and s.get("_eps_v_end")) + (f" at {s['_eps_1_end']:.3f}" if s else ""),
                f4(s and 100 * s.get("max_lateral_stress_error", float("nan")), 2),
                f4(s and s.get("inertia_number"), 6) if s else "–", c["_wall"],
                "–" if not s else f"{s['_wall']:.0f}"))
    head = ("| fc | density | particles | e | e_c | e_f | n | N_C^CC | N_C^CF | N_F^FF | Z_mech | "
            "(q/p)_max | eps_1 at peak | (q/p)_res | eps_v (at eps_1) | lateral error % | I | "
            "compact s | shear s |\n|" + "---|" * 19)
    text = (f"Made by {' '.join(sorted(versions))} (provenance project_version) from {a.run}; "
            "`pipeline/validate/validate_table.py --run " + a.run + "`.\n\n" + head + "\n" +
            "\n".join(rows) + "\n")
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
