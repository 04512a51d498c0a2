#!/usr/bin/python3
"""Isotropic compaction of the same generated clouds in erodem and YADE (`make peer-check`,
METHODS 3.2 and Appendix A): prints e, N_C^CC, Z_mech-free coordination and the step counts of
both codes per cloud and phi_c, then the mean and spread over the clouds. Both results are
measured by the same code here (e from the box and the radii, N_C^CC = 2 n_CC / N_C from the
touching particle pairs), so the columns compare the packings, not two implementations of the
measures. YADE follows erodem's protocol (pipeline/peer/yade_compact.py): the same linear radius
growth over erodem's growth_steps, the same time-step rule, friction, damping, servo speed cap
and equilibrium criterion.

Usage: peer_compact.py --bin build/bin --out DIR generated.h5 [...] [--phi 0 35] [--threads 1]
Exits 77 when `yade` is absent.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def measures(box, r, pairs, fraction):
    """e and N_C^CC (coarse = fraction 0) of a packing: box edges, radii, touching pairs."""
    vs = np.sum(4.0 / 3.0 * math.pi * r**3)
    e = np.prod(box) / vs - 1.0
    coarse = fraction == 0
    cc = np.sum(coarse[pairs[:, 0]] & coarse[pairs[:, 1]]) if len(pairs) else 0
    return e, 2.0 * cc / max(1, np.sum(coarse))


def erodem_measures(path):
    with h5py.File(path, "r") as f:
        ids = f["particles/all/id"][()]
        r = f["particles/all/radius"][()]
        fr = f["particles/all/fraction"][()]
        box = f["walls/hi"][()] - f["walls/lo"][()]
        pr = f["contacts/pair"][()]
        fn = f["contacts/normal_force"][()]
        s = f["summary"].attrs
        steps = (int(s["growth_steps"]), int(s["servo_steps"]), int(s["restabilise_steps"]))
        e_summary = float(s["e"])
    idx = np.full(ids.max() + 1, -1)
    idx[ids] = np.arange(len(ids))
    m = (fn > 0) & (pr[:, 1] >= 0)
    pairs = np.column_stack([idx[pr[m, 0]], idx[pr[m, 1]]])
    e, ncc = measures(box, r, pairs, fr)
    assert abs(e - e_summary) < 1e-9 * max(1.0, e), (e, e_summary)  # the same e as compact's
    return e, ncc, steps


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--phi", type=float, nargs="+", default=[0.0, 35.0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("inputs", nargs="+", help="generated clouds (erodem `generate` output)")
    a = ap.parse_args()
    if shutil.which("yade") is None:
        print("yade is not installed: skipped")
        return 77
    os.makedirs(a.out, exist_ok=True)
    rows = []
    print("| cloud | phi_c | code | e | N_C^CC | growth + servo + re-stabilise steps | wall s |")
    print("|---|---|---|---|---|---|---|")
    for inp in a.inputs:
        tag = os.path.splitext(os.path.basename(inp))[0]
        with h5py.File(inp, "r") as f:
            x = f["particles/all/position"][()]
            r0 = f["particles/all/radius"][()]
            fr = f["particles/all/fraction"][()]
            m = dict(f["material"].attrs)
            lo, hi = f["walls/lo"][()], f["walls/hi"][()]
            rf = float(f["summary"].attrs["radius_factor"])
        for phi in a.phi:
            d = os.path.join(a.out, "%s_phi%g" % (tag, phi))
            os.makedirs(d, exist_ok=True)
            out = os.path.join(d, "erodem.h5")
            t0 = time.time()
            if not os.path.exists(out):
                with open(os.path.join(d, "erodem.log"), "w") as log:
                    subprocess.run([os.path.join(a.bin, "compact"), inp, "-o", out, "--phi", str(phi),
                                    "--threads", str(a.threads)], check=True, stdout=log, stderr=log)
            t_er = time.time() - t0
            e_er, ncc_er, st_er = erodem_measures(out)
            with h5py.File(out, "r") as f:
                s = f["summary"].attrs
                box_end = f["walls/hi"][()] - f["walls/lo"][()]
                crit = {"unbalanced_tol": float(s["unbalanced_tol"]), "stress_tol": float(s["stress_tol"]),
                        "stress": float(s["stress_target"]), "phi_shear": float(s["phi_shear"]),
                        "servo_inertia": float(s["servo_inertia"])}
                t_er = float(s["wall_time_s"])
            # erodem's quasi-static servo cap (METHODS 2.3-2.4): a wall moves at most
            # L eps_dot(I_max) / 2 per unit time, with the full radii and the target stress
            rt = r0 / rf
            mm = np.mean(m["density"] * 4.0 / 3.0 * math.pi * rt**3)
            eps_qs = crit["servo_inertia"] * math.sqrt(np.mean(2 * rt) * crit["stress"] / mm)
            scene = {"young": m["kn_over_d"], "poisson": m["kt_over_kn"], "density": m["density"],
                     "damping": m["damping"], "dt_safety": m["dt_safety"], "lo": lo.tolist(),
                     "hi": hi.tolist(), "phi_c": phi, "phi_shear": crit["phi_shear"],
                     "stress": crit["stress"], "radius_factor": rf, "growth_steps": st_er[0],
                     "servo_max_vel": 0.5 * float(np.mean(box_end)) * eps_qs,
                     "unbalanced_tol": crit["unbalanced_tol"], "stress_tol": crit["stress_tol"],
                     "check_every": 200, "max_steps": 2000000}
            json.dump(scene, open(os.path.join(d, "scene.json"), "w"))
            np.savetxt(os.path.join(d, "cloud.txt"), np.column_stack([x, r0]), fmt="%.12g")
            if not os.path.exists(os.path.join(d, "yade_result.json")):
                with open(os.path.join(d, "yade.log"), "w") as log:
                    subprocess.run(["yade", "-n", "-x", "-j1", os.path.join(HERE, "yade_compact.py"), d],
                                   check=True, stdout=log, stderr=log)
            res = json.load(open(os.path.join(d, "yade_result.json")))
            fin = np.loadtxt(os.path.join(d, "yade_final.txt"))
            ct = np.loadtxt(os.path.join(d, "yade_contacts.txt"), ndmin=2)
            e_y, ncc_y = measures(np.array(res["box"]), fin[:, 3], ct[:, :2].astype(int), fr)
            st_y = (res["growth_steps"], res["servo_steps"], res["restabilise_steps"])
            for code, e, ncc, st, t in (("erodem", e_er, ncc_er, st_er, t_er),
                                        ("YADE", e_y, ncc_y, st_y, res["wall_time_s"])):
                print("| %s | %g | %s | %.4f | %.3f | %d + %d + %d | %.0f |" % ((tag, phi, code, e, ncc) + tuple(st) + (t,)))
                rows.append((phi, code, e, ncc))
            sys.stdout.flush()
    print()
    print("| phi_c | code | e mean +- sd | N_C^CC mean +- sd | clouds |")
    print("|---|---|---|---|---|")
    for phi in a.phi:
        for code in ("erodem", "YADE"):
            v = np.array([(e, n) for (ph, c, e, n) in rows if ph == phi and c == code])
            sd = v.std(axis=0, ddof=1) if len(v) > 1 else np.zeros(2)
            print("| %g | %s | %.4f +- %.4f | %.3f +- %.3f | %d |" % (phi, code, v[:, 0].mean(), sd[0],
                                                                     v[:, 1].mean(), sd[1], len(v)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
