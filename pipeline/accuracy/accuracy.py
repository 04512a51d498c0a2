#!/usr/bin/python3
"""Accuracy against cost (METHODS 7): every knob that trades accuracy for time, swept on
one sample, with the error of a headline result against the most accurate setting and
the wall time each run took (`make accuracy`; not part of `make test`).

    /usr/bin/python3 pipeline/accuracy/accuracy.py --bin build/bin --out runs/accuracy
        [--coarse 40] [--fc 0.2] [--seed 1] [--jobs 2] [--quick]

Knobs and headlines (reference = the last, most accurate value of each sweep):
  compact --servo-inertia   e, N_C^CC       (servo wall speed, as an inertia number)
  compact --growth-rate     e, N_C^CC       (radius expansion speed)
  compact --unbalanced-tol  e, N_C^CC       (equilibrium tolerance)
  generate --dt-safety      e, N_C^CC       (time-step safety alpha, through compact)
  shear --strain-rate       (q/p)_max       (inertia number of the shear)
  extract-random --delta-mu-e  e, e_c       (extraction rate)
  build-porenet --tol       CSD d50, PSD d50 by volume (minimiser tolerance)
  sample-to-sample spread   e, N_C^CC over seeds at the defaults: the noise floor of a
                            sample this small; a knob error below it is not resolved.
  compact/shear --density-scaling  e, N_C^CC; (q/p)_max (METHODS 2.2)

Wall time is the tool's own (/provenance@wall_time_s), one thread per run, `--jobs`
runs at a time (the machine's load is printed: compare times within one table only).
Writes OUT/accuracy.md (the tables) and OUT/accuracy.json (every run).
"""
import argparse
import concurrent.futures as cf
import json
import os
import subprocess
import sys

import h5py
import numpy as np


def run(cmd, log):
    with open(log, "w") as f:
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed with exit code {r.returncode} (see {log})")


def summary(path):
    with h5py.File(path, "r") as f:
        s = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f["summary"].attrs.items()}
        s["wall_time_s"] = float(f["provenance"].attrs["wall_time_s"])
        if "distributions" in f:
            for name in ("csd_number", "psd_volume"):
                d = f["distributions"][name]
                s[name + "_d50"] = float(np.interp(0.5, d["cumulative"][()], d["diameter"][()]))
    return s


class Study:
    def __init__(self, a):
        self.a = a
        self.bin = os.path.abspath(a.bin)
        self.out = os.path.abspath(a.out)
        os.makedirs(self.out, exist_ok=True)
        self.pool = cf.ThreadPoolExecutor(max_workers=a.jobs)

    def tool(self, name, args, out):
        path = os.path.join(self.out, out)
        if not os.path.exists(path):
            run([os.path.join(self.bin, name)] + args + ["-o", path], path + ".log")
        return path

    def generate(self, seed, dt_safety=None):
        name = f"sample-s{seed}" + (f"-a{dt_safety}" if dt_safety else "") + ".h5"
        args = ["--fc", str(self.a.fc), "--coarse", str(self.a.coarse), "--seed", str(seed)]
        if dt_safety:
            args += ["--dt-safety", str(dt_safety)]
        return self.tool("generate", args, name)

    def compact(self, sample, tag, extra):
        out = os.path.basename(sample).replace("sample", "compact").replace(".h5", f"-{tag}.h5")
        return self.tool("compact", [sample, "--phi", "35", "--threads", "1"] + extra, out)

    def sweep(self, jobs):
        """jobs: list of (label, callable returning a file); runs them on the pool"""
        futs = [(label, self.pool.submit(fn)) for label, fn in jobs]
        return [(label, summary(f.result())) for label, f in futs]


def table(title, rows, keys, rel=(), info=()):
    """rows: [(label, summary)], the last is the reference; errors of `keys` against it
    (relative for `rel`, absolute otherwise); `info` columns are shown without an error"""
    ref = rows[-1][1]
    head = "| value | wall s | " + " | ".join(list(info) + keys) + " | " + " | ".join(
        f"error {k}" + (" (rel.)" if k in rel else "") for k in keys) + " |"
    lines = [f"### {title}", "", head, "|" + "---|" * (2 + len(info) + 2 * len(keys))]
    for label, s in rows:
        vals = [s[k] for k in list(info) + keys]
        errs = [abs(s[k] - ref[k]) / abs(ref[k]) if k in rel else abs(s[k] - ref[k]) for k in keys]
        lines.append(f"| {label} | {s['wall_time_s']:.3g} | " + " | ".join(f"{v:.4g}" for v in vals)
                     + " | " + " | ".join("ref" if s is ref else f"{e:.2g}" for e in errs) + " |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--coarse", type=int, default=40)
    ap.add_argument("--fc", type=float, default=0.2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="fewer values per sweep (smoke run)")
    a = ap.parse_args()
    st = Study(a)
    q = a.quick
    seed = a.seed
    sample = st.generate(seed)
    base = st.compact(sample, "default", [])
    md = [f"# Accuracy against cost (METHODS 7)\n",
          f"Sample: `generate --fc {a.fc} --coarse {a.coarse} --seed {seed}` "
          f"({int(h5py.File(sample, 'r')['particles/all/radius'].shape[0])} particles), "
          f"compacted at phi_c = 35 deg. Reference = last row of each table. "
          f"Load average at start: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores, "
          f"{a.jobs} runs at a time, 1 thread each.\n"]
    results = {}
    ck = ["e", "N_C_CC"]

    def comp(tag, extra, smp=sample):
        return lambda: st.compact(smp, tag, extra)

    sweeps = [
        ("compact --servo-inertia", "servo", ["3e-3", "1e-3", "1e-4"] if q else
         ["1e-2", "3e-3", "1e-3", "3e-4", "1e-4"], lambda v: comp(f"si{v}", ["--servo-inertia", v])),
        ("compact --growth-rate", "growth", ["1e-3", "1e-4"] if q else
         ["1e-3", "3e-4", "1e-4", "3e-5"], lambda v: comp(f"gr{v}", ["--growth-rate", v])),
        ("compact --unbalanced-tol", "tol", ["0.01", "0.002"] if q else
         ["0.05", "0.01", "0.002", "5e-4"], lambda v: comp(f"ut{v}", ["--unbalanced-tol", v])),
    ]
    for title, key, values, mk in sweeps:
        rows = st.sweep([(v, mk(v)) for v in values])
        results[key] = rows
        md.append(table(title, rows, ck))
    # time-step safety: the material's alpha is set at generation (same geometry per seed)
    alphas = ["0.8", "0.4"] if q else ["0.8", "0.5", "0.3"]
    rows = st.sweep([(v, (lambda v=v: st.compact(st.generate(seed, v), "default", [])))
                     for v in alphas])
    results["dt_safety"] = rows
    md.append(table("generate --dt-safety (alpha), through compact", rows, ck))
    # shear strain rate: (q/p)_max to 5 % axial strain on the default compacted state
    rates = ["10", "2"] if q else ["10", "5", "2", "1", "0.5"]
    rows = st.sweep([(v, (lambda v=v: st.tool(
        "shear", ["-i", base, "--strain-rate", v, "--final-strain", "0.05", "--threads", "1",
                  "--force"], f"shear-r{v}.h5"))) for v in rates])
    results["strain_rate"] = rows
    md.append(table("shear --strain-rate (1/s), to 5 % axial strain", rows, ["qp_max"],
                    rel=("qp_max",), info=("inertia_number", "max_lateral_stress_error")))
    # density scaling (METHODS 2.2): compaction and shear (2 /s) at F = 4, 2 against 1
    fs = ["4", "1"] if q else ["4", "2", "1"]
    rows = st.sweep([(v, comp(f"ds{v}", ["--density-scaling", v])) for v in fs])
    results["density_scaling_compact"] = rows
    md.append(table("compact --density-scaling F", rows, ck))
    rows = st.sweep([(v, (lambda v=v: st.tool(
        "shear", ["-i", base, "--strain-rate", "2", "--final-strain", "0.05", "--threads", "1",
                  "--density-scaling", v, "--force"], f"shear-ds{v}.h5"))) for v in fs])
    results["density_scaling_shear"] = rows
    md.append(table("shear --density-scaling F (2 /s, to 5 %)", rows, ["qp_max"],
                    rel=("qp_max",), info=("steps", "max_lateral_stress_error")))
    # extraction rate
    dmus = ["0.05", "0.01"] if q else ["0.05", "0.02", "0.01", "0.005"]
    rows = st.sweep([(v, (lambda v=v: st.tool(
        "extract-random", ["-i", base, "--mu-e", "0.05", "--delta-mu-e", v, "--threads", "1"],
        f"random-d{v}.h5"))) for v in dmus])
    results["delta_mu_e"] = rows
    md.append(table("extract-random --delta-mu-e (mu_e = 0.05)", rows, ["e", "e_c"]))
    # pore-network minimiser tolerance
    tols = ["1e-3", "1e-6"] if q else ["1e-3", "1e-4", "1e-6", "1e-8"]
    rows = st.sweep([(v, (lambda v=v: st.tool(
        "build-porenet", ["-i", base, "--tol", v], f"porenet-t{v}.h5"))) for v in tols])
    results["porenet_tol"] = rows
    md.append(table("build-porenet --tol", rows, ["csd_number_d50", "psd_volume_d50"],
                    rel=("csd_number_d50", "psd_volume_d50")))
    # noise floor: other seeds at the defaults
    seeds = [seed + 1] if q else [seed + 1, seed + 2, seed + 3]
    rows = st.sweep([(f"seed {s}", (lambda s=s: st.compact(st.generate(s), "default", [])))
                     for s in seeds]) + [(f"seed {seed}", summary(base))]
    results["seeds"] = rows
    spread = {k: float(np.std([r[1][k] for r in rows], ddof=1)) for k in ck}
    md.append(table("sample-to-sample spread at the defaults (other seeds vs this one)", rows, ck))
    md.append("Standard deviation over the seeds: " +
              ", ".join(f"{k} {v:.3g}" for k, v in spread.items()) +
              ". A knob's error below this spread is not resolved at this sample size: "
              "changing any setting moves a small packing to another, equally likely "
              "configuration.\n")
    text = "\n".join(md)
    with open(os.path.join(st.out, "accuracy.md"), "w") as f:
        f.write(text)
    with open(os.path.join(st.out, "accuracy.json"), "w") as f:
        json.dump({k: [(l, {kk: (float(vv) if isinstance(vv, (int, float, np.floating)) else vv)
                            for kk, vv in s.items()}) for l, s in v] for k, v in results.items()},
                  f, indent=1)
    print(text)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except RuntimeError as e:
        print(f"accuracy.py: error: {e}", file=sys.stderr)
        sys.exit(1)
