#!/usr/bin/env python3
"""The REV table of `make rev` (pipeline/rev/rev.mk): per fine content and size L/D_max, the
replicates that are finished, their mean and C_v of e, N_C^CC and (q/p)_max (rev-stats, from
the analysis of each compacted sample and the summary of its shear), the cost (steps and wall
time of compact and shear), then rev-stats' fit of C_v against L/D_max and fc and its smallest
L/D_max for C_v below --cv. Writes OUT/rev.csv (rev-stats) and OUT/rev.md; prints the latter."""
import argparse
import os
import statistics
import subprocess
import sys

import h5py


def summary(path):
    with h5py.File(path, "r") as f:
        s = {k: f["summary"].attrs[k] for k in f["summary"].attrs}
        s["wall_time_s"] = float(f["provenance"].attrs["wall_time_s"])
        s["N"] = int(f["particles/all/radius"].shape[0])
    return s


def cv(xs):
    if len(xs) < 2:
        return float("nan")
    return 100.0 * statistics.stdev(xs) / abs(statistics.mean(xs))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--cv", type=float, default=2.0)
    ap.add_argument("--fcs", nargs="+", required=True)
    ap.add_argument("--lds", nargs="+", required=True)
    ap.add_argument("--seeds", nargs="+", required=True)
    ap.add_argument("--sets-csv", nargs="*", default=[],
                    help="rev-stats CSVs of sets made before (e.g. pipeline/rev/sets.csv, the "
                         "committed ones): rev-stats refits over them and this run's sets")
    a = ap.parse_args()

    sets = []  # (fc, ld, [dirs])
    failed = []  # (fc, ld, seed, stage, message): a stage that stopped with an error
    for fc in a.fcs:
        for ld in a.lds:
            dirs = [(s, os.path.join(a.out, f"fc{fc}", f"ld{ld}", f"s{s}")) for s in a.seeds]
            done = [d for _, d in dirs if os.path.exists(os.path.join(d, "dense.shear.h5"))
                    and os.path.exists(os.path.join(d, "dense.analysis.h5"))]
            for seed, d in dirs:
                for stage in ("dense.h5", "dense.shear.h5"):
                    log = os.path.join(d, stage + ".log")
                    if os.path.exists(os.path.join(d, stage)) or not os.path.exists(log):
                        continue
                    # the run going on now: what follows the last marker of a continued log
                    text = open(log, errors="replace").read().split("present: the log goes on")[-1]
                    err = [x for x in text.splitlines() if "error:" in x]
                    if err:
                        failed.append((fc, ld, seed, stage, err[-1].strip()))
            if len(done) >= 2:
                sets.append((fc, ld, done))
    if not sets:
        print("rev_table: no set with 2 finished replicates yet under " + a.out)
        return 0

    cmd = [os.path.join(a.bin, "rev-stats"), "--cv-admissible", str(a.cv), "-o",
           os.path.join(a.out, "rev.csv")]
    for _, _, dirs in sets:
        cmd += ["--set"] + [os.path.join(d, "dense.analysis.h5") for d in dirs]
    for _, _, dirs in sets:
        cmd += ["--shear-set"] + [os.path.join(d, "dense.shear.h5") for d in dirs]
    if a.sets_csv:
        # the sets made before, less those this run has (same fc, L/D_max within 0.5 of the
        # nominal size): each set once in the refit
        kept, header = [], None
        for f in a.sets_csv:
            lines = open(f).read().splitlines()
            header = header or lines[0]
            c = {k: i for i, k in enumerate(lines[0].split(","))}
            for line in lines[1:]:
                v = line.split(",")
                if line and not any(abs(float(v[c["fc_percent"]]) - 100 * float(fc)) < 1e-6 and
                                    abs(float(v[c["L_over_D_max"]]) - float(ld)) < 0.5
                                    for fc, ld, _ in sets):
                    kept.append(line)
        before = os.path.join(a.out, "sets_before.csv")
        open(before, "w").write(header + "\n" + "".join(k + "\n" for k in kept))
        if kept:
            cmd += ["--sets-csv", before]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.stderr.write(r.stdout + r.stderr)
        return r.returncode
    rows = [line.split(",") for line in open(os.path.join(a.out, "rev.csv")).read().splitlines()]
    head, rows = rows[0], rows[1:len(sets) + 1]  # this run's sets (then those of --sets-csv)
    col = {k: i for i, k in enumerate(head)}

    out = ["| fc | L/D_max | particles | replicates | e | C_v e % | C_v n % | N_C^CC | C_v % | "
           "(q/p)_max | C_v % | eps_1 at peak | compact steps | shear steps | compact s | shear s |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (fc, ld, dirs), row in zip(sets, rows):
        c = [summary(os.path.join(d, "dense.h5")) for d in dirs]
        s = [summary(os.path.join(d, "dense.shear.h5")) for d in dirs]
        es = [x["e"] for x in c]
        med = statistics.median
        out.append("| {} | {:.2f} | {:.0f} | {} | {:.4f} | {:.2f} | {:.2f} | {:.3f} | {:.2f} | {:.4f} | {:.2f} | "
                   "{:.3f} | {:.0f} | {:.0f} | {:.0f} | {:.0f} |".format(
                       fc, float(row[col["L_over_D_max"]]), float(row[col["particles"]]), len(dirs),
                       statistics.mean(es), cv(es), float(row[col["cv_porosity"]]),
                       float(row[col["N_C_CC"]]), float(row[col["cv_N_C_CC"]]),
                       float(row[col["qp_max"]]), float(row[col["cv_qp_max"]]),
                       med([x["eps_at_peak"] for x in s]), med([x["steps"] for x in c]),
                       med([x["steps"] for x in s]), med([x["wall_time_s"] for x in c]),
                       med([x["wall_time_s"] for x in s])))
    if failed:
        out += ["", "Replicates that stopped (not in the table above):", ""]
        out += [f"- fc {fc}, L/D_max {ld}, seed {seed}, {stage}: `{msg}`" for fc, ld, seed, stage, msg in failed]
    text = "\n".join(out) + "\n\nrev-stats (" + " ".join(os.path.basename(x) if i == 0 else x
                                                     for i, x in enumerate(cmd[:5])) + " ...):\n\n```\n" + r.stdout + "```\n"
    open(os.path.join(a.out, "rev.md"), "w").write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
