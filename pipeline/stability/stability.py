#!/usr/bin/python3
"""Stability table (make stability, README "Stability"): stiff, soft and extreme scenes run
through generate -> compact -> shear, each row with its outcome (ok, refused up front with the
reason, or failed in the run) and its error indicators. A failure in a supported scene is a
bug; a refusal must come before any work.

Base scene: generate --fc 0.2 --coarse 20 --seed 1 (Gr 3, 1,449 particles), compact --phi 0
(dense), shear --strain-rate 0.5 --final-strain 0.05; each row changes one thing. Rows are
cached under --out (a row reruns when its folder is removed), so the table can be made in
pieces. Also the bench preparation (bench_dem --particles 2000) for seeds 1-20.

Usage: stability.py --bin build/bin --out runs/stability [--rows NAME,...] [--bench-seeds 20]
       [--threads 1]
"""
import argparse
import json
import os
import subprocess
import sys
import time

import h5py

BASE_G = ["--fc", "0.2", "--coarse", "20", "--seed", "1"]
BASE_C = ["--phi", "0"]
BASE_S = ["--strain-rate", "0.5", "--final-strain", "0.05"]

# name, what it varies, generate args (replace/extend BASE_G), compact args, shear args
ROWS = [
    ("base", "the study's material (k_n/D 2.5e8, kappa 2500)", [], [], []),
    ("kn2.5e5", "k_n/D 2.5e5 (kappa 2.5)", ["--kn-over-d", "2.5e5"], [], []),
    ("kn2.5e6", "k_n/D 2.5e6 (kappa 25)", ["--kn-over-d", "2.5e6"], [], []),
    ("kn2.5e7", "k_n/D 2.5e7 (kappa 250)", ["--kn-over-d", "2.5e7"], [], []),
    ("kn5e7", "k_n/D 5e7 (kappa 500)", ["--kn-over-d", "5e7"], [], []),
    ("kn2.5e9", "k_n/D 2.5e9 (kappa 2.5e4)", ["--kn-over-d", "2.5e9"], [], []),
    ("kn2.5e10", "k_n/D 2.5e10 (kappa 2.5e5)", ["--kn-over-d", "2.5e10"], [], []),
    ("kn1e11", "k_n/D 1e11 (kappa 1e6)", ["--kn-over-d", "1e11"], [], []),
    ("kn2.5e11", "k_n/D 2.5e11 (kappa 2.5e6)", ["--kn-over-d", "2.5e11"], [], []),
    ("base-loose", "the study's material, loose (phi_c 35)", [], ["--phi", "35"], []),
    ("kn5e7-loose", "k_n/D 5e7, loose (phi_c 35)", ["--kn-over-d", "5e7"], ["--phi", "35"], []),
    ("kn1e11-loose", "k_n/D 1e11, loose (phi_c 35)", ["--kn-over-d", "1e11"], ["--phi", "35"], []),
    ("kn2.5e11-loose", "k_n/D 2.5e11, loose (phi_c 35)", ["--kn-over-d", "2.5e11"],
     ["--phi", "35"], []),
    ("soft-low-p", "k_n/D 2.5e5 at 100 Pa (kappa 2500)", ["--kn-over-d", "2.5e5"],
     ["--confining", "100"], ["--confining", "100"]),
    ("gr1", "gap ratio 1", ["--gap-ratio", "1"], [], []),
    ("gr2", "gap ratio 2", ["--gap-ratio", "2"], [], []),
    ("gr4", "gap ratio 4", ["--gap-ratio", "4"], [], []),
    ("gr8", "gap ratio 8 (6 coarse)", ["--gap-ratio", "8", "--coarse", "6"], [], []),
    ("fc0", "fc 0 (coarse only)", ["--fc", "0"], [], []),
    ("fc0.05", "fc 0.05", ["--fc", "0.05"], [], []),
    ("fc0.9", "fc 0.9 (200 coarse-equivalent fines: --total 3000)",
     ["--fc", "0.9", "--total", "3000"], [], []),
    ("fc1", "fc 1 (fines only, --total 2000)", ["--fc", "1", "--total", "2000"], [], []),
    ("n1", "1 particle", ["--fc", "0", "--total", "1"], [], []),
    ("n2", "2 particles", ["--fc", "0", "--total", "2"], [], []),
    ("n5", "5 particles", ["--fc", "0", "--total", "5"], [], []),
    ("mu0", "friction 0 (compaction and shear)", ["--friction", "0"], ["--friction", "0"], []),
    ("mu89", "friction 89 deg (compaction and shear)", ["--friction", "89"],
     ["--phi", "89", "--friction", "89"], []),
    ("damp0", "damping 0 (alpha 0.2), --max-steps 8e6", ["--damping", "0", "--dt-safety", "0.2"],
     ["--max-steps", "8000000"], []),
    ("damp0-a0.8", "damping 0 at alpha 0.8", ["--damping", "0"], [], []),
    ("damp0-loose", "damping 0 (alpha 0.2), phi_c 35: friction dissipates",
     ["--damping", "0", "--dt-safety", "0.2"], ["--phi", "35"], []),
    ("damp0.99", "damping 0.99", ["--damping", "0.99"], [], []),
    ("dt0.95", "dt safety 0.95", ["--dt-safety", "0.95"], [], []),
    ("dt1", "dt safety 1.0", ["--dt-safety", "1"], [], []),
    ("ds1e3", "density scaling 1e3 (compact and shear)", [],
     ["--density-scaling", "1000"], ["--density-scaling", "1000"]),
    ("ds1e3-slow", "density scaling 1e3, shear at 0.05 /s", [],
     ["--density-scaling", "1000"], ["--density-scaling", "1000", "--strain-rate", "0.05"]),
]


def merge(base, extra):
    """BASE args with extra's options replacing the same option (each option takes one value)."""
    out = list(base)
    for i in range(0, len(extra), 2):
        k, v = extra[i], extra[i + 1]
        if k in ("--coarse", "--total"):  # one sizing option only
            for s in ("--coarse", "--total"):
                if s in out:
                    j = out.index(s)
                    del out[j:j + 2]
        if k in out:
            out[out.index(k) + 1] = v
        else:
            out += [k, v]
    return out


def run(cmd, log):
    t = time.time()
    with open(log, "w") as f:
        f.write(" ".join(cmd) + "\n")
        f.flush()
        rc = subprocess.run(cmd, stdout=f, stderr=f).returncode
    with open(log) as f:
        lines = f.read().splitlines()
    msg = ""
    for l in lines:
        if "error:" in l:
            msg = l.split("error:", 1)[1].strip()
    warn = [l.split("warning:", 1)[1].strip() for l in lines if "warning:" in l]
    return {"rc": rc, "s": time.time() - t, "error": msg, "warnings": warn}


def summary(path):
    with h5py.File(path, "r") as f:
        s = f["summary"].attrs
        return {k: (float(v) if not isinstance(v, (str, bytes)) else str(v)) for k, v in s.items()}


def do_row(a, name, gargs, cargs, sargs):
    d = os.path.join(a.out, name)
    res = os.path.join(d, "result.json")
    if os.path.exists(res):
        with open(res) as f:
            return json.load(f)
    os.makedirs(d, exist_ok=True)
    B = lambda t: os.path.join(a.bin, t)
    r = {"generate": merge(BASE_G, gargs), "compact": merge(BASE_C, cargs),
         "shear": merge(BASE_S, sargs)}
    g, c, s = (os.path.join(d, x) for x in ("g.h5", "c.h5", "s.h5"))
    r["g"] = run([B("generate"), "-o", g] + r["generate"], os.path.join(d, "g.log"))
    if r["g"]["rc"] == 0:
        r["c"] = run([B("compact"), g, "-o", c, "--threads", str(a.threads)] + r["compact"],
                     os.path.join(d, "c.log"))
        if r["c"]["rc"] == 0:
            r["cs"] = summary(c)
            r["s"] = run([B("shear"), "-i", c, "-o", s, "--threads", str(a.threads)] + r["shear"],
                         os.path.join(d, "s.log"))
            if r["s"]["rc"] == 0:
                r["ss"] = summary(s)
    with open(res + ".tmp", "w") as f:
        json.dump(r, f)
    os.replace(res + ".tmp", res)
    return r


def outcome(st):
    if st is None:
        return "-"
    if st["rc"] == 0:
        return "ok" + (" (warned)" if st["warnings"] else "")
    kind = {2: "refused (options)", 3: "refused (input)", 4: "I/O error",
            5: "failed in the run"}.get(st["rc"], f"exit {st['rc']}")
    return f"{kind}: {st['error'][:160]}"


def f3(x, fmt="{:.3g}"):
    return "-" if x is None else fmt.format(x)


def hom_vs_wall(summary):
    """the shear's homogenised vs wall stress mismatch (max over the records); files of before
    2026-12-17 have it as max_homogenised_mismatch (then |p_hom - p_wall|/p_wall)"""
    v = summary.get("homogenised_vs_wall_mismatch")
    return summary.get("max_homogenised_mismatch") if v is None else v


def bench_row(a, seed):
    d = os.path.join(a.out, "bench")
    os.makedirs(d, exist_ok=True)
    res = os.path.join(d, f"seed{seed}.json")
    if os.path.exists(res):
        with open(res) as f:
            return json.load(f)
    # the preparation only: a cached packing is reused by bench_dem, so remove it first
    for fn in os.listdir(d):
        if fn.startswith(f"packing_2000_{seed}_"):
            os.remove(os.path.join(d, fn))
    r = run([a.bench, "--particles", "2000", "--seed", str(seed), "--steps", "20", "--warmup", "20",
             "--repeats", "1", "--threads", "1", "--dir", d], os.path.join(d, f"seed{seed}.log"))
    with open(res, "w") as f:
        json.dump(r, f)
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--bench", default=None, help="bench_dem binary (default: BIN/../bench/bench_dem)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--rows", default=None, help="comma-separated row names (default: all)")
    ap.add_argument("--bench-seeds", type=int, default=20)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    if a.bench is None:
        for cand in (os.path.join(a.bin, "bench_dem"), os.path.join(a.bin, "..", "bench", "bench_dem"),
                     os.path.join(a.bin, "..", "tests", "bench", "bench_dem")):
            if os.path.exists(cand):
                a.bench = cand
    os.makedirs(a.out, exist_ok=True)
    want = set(a.rows.split(",")) if a.rows else None
    lines = ["# Stability table", "",
             "Base: `generate --fc 0.2 --coarse 20 --seed 1`, `compact --phi 0`, "
             "`shear --strain-rate 0.5 --final-strain 0.05`; one change per row. Indicators: "
             "e, largest overlap of any step (fraction of the smaller radius; limit 0.5), "
             "homogenised vs wall stress, lateral stress error of the shear, (q/p)_max, wall time.",
             "",
             "| scene | compact | e | overlap peak | steps | s | shear | (q/p)_max | lateral err | hom. vs wall | s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, what, ga, ca, sa in ROWS:
        if want and name not in want:
            continue
        r = do_row(a, name, ga, ca, sa)
        print(f"{name}: compact {outcome(r.get('c'))[:60]} / shear {outcome(r.get('s'))[:60]}",
              file=sys.stderr, flush=True)
        cs, ss = r.get("cs", {}), r.get("ss", {})
        if r["g"]["rc"] != 0:
            comp = "generate " + outcome(r["g"])
        else:
            comp = outcome(r.get("c"))
        lines.append("| " + " | ".join([
            f"{what} (`{name}`)", comp, f3(cs.get("e"), "{:.4f}"), f3(cs.get("max_overlap_peak")),
            f3(cs.get("steps"), "{:.0f}"), f3(r["c"]["s"] if "c" in r else None, "{:.1f}"),
            outcome(r.get("s")), f3(ss.get("qp_max"), "{:.3f}"), f3(ss.get("max_lateral_stress_error")),
            f3(hom_vs_wall(ss)), f3(r["s"]["s"] if "s" in r else None, "{:.1f}")]) + " |")
    if a.bench and a.bench_seeds > 0 and (want is None or "bench" in want):
        lines += ["", "## Bench preparation (`bench_dem --particles 2000 --seed S`)", "",
                  "| seed | outcome | s |", "|---|---|---|"]
        for seed in range(1, a.bench_seeds + 1):
            r = bench_row(a, seed)
            print(f"bench seed {seed}: {outcome(r)[:80]}", file=sys.stderr, flush=True)
            lines.append(f"| {seed} | {outcome(r)} | {r['s']:.1f} |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "stability.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
