#!/usr/bin/python3
"""Cost of a campaign preset, extrapolated from the measured stages of a finished one.

    /usr/bin/python3 pipeline/campaigns/estimate.py --ref runs/demo --preset small [--bin build/bin]

Reference: every stage file of the --ref folder gives its tool's wall time
(/provenance@wall_time_s, single thread when run with THREADS=1), its particle count N and
its box edge L. Target: the preset's stage list (`make -f Makefile.runs list`) and, per fine
content, N and L of a sample generated with the preset's GENERATE_OPTS (generate is
cheap; the samples go to a temporary folder).

Cost model per stage (stated, not fitted beyond one constant per tool):
  shear             t = c * N * steps, steps = final_strain / (strain_rate * dt); dt is the
                    reference shear's /summary@dt (same PSD and material: same dt)
  compact           t = c * N * L / d_ref (steps to equilibrium grow like the sample's edge
                    in particle diameters: wave crossings)
  extract-*         t = c * N * L * n_steps, n_steps = mu_e / delta_mu_e
  others            t = c * N
where each tool's constant c is the reference's sum of t over the sum of the same factor.
Prints the total in CPU hours and the wall time on JOBS cores (--cores).
"""
import argparse
import collections
import os
import re
import shlex
import subprocess
import sys
import tempfile

import h5py
import numpy as np

REPO = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
sys.path.insert(0, os.path.join(REPO, "pipeline"))
from progress import stage_of  # noqa: E402


def opt(opts, name, default):
    t = shlex.split(opts)
    for i, a in enumerate(t):
        if a == name and i + 1 < len(t):
            return float(t[i + 1])
    return default


def file_info(path):
    with h5py.File(path, "r") as f:
        pv = dict(f["provenance"].attrs) if "provenance" in f else {}
        sm = dict(f["summary"].attrs) if "summary" in f else {}
        if "particles/all/radius" in f:
            n = f["particles/all/radius"].shape[0]
            L = float(np.cbrt(np.prod(f["walls/hi"][()] - f["walls/lo"][()])))
        else:  # analysis, porenet: size of the input state
            n, L = None, None
    return float(pv.get("wall_time_s", 0.0)), n, L, sm


def mu_of(path):
    m = re.search(r"-([0-9.]+)(\.shear)?(\.analysis)?\.h5$", os.path.basename(path))
    return float(m.group(1)) if m else 0.0


def fc_of(path):
    m = re.search(r"/fc([0-9.]+)/", path)
    return float(m.group(1)) if m else None


def make_var(preset, name, bin_dir):
    r = subprocess.run(["make", "-s", "--no-print-directory", "-f", "Makefile.runs", f"CAMPAIGN={preset}",
                        f"BIN={bin_dir}", f"RUNS={tempfile.gettempdir()}/estimate_runs",
                        f"print-{name}"], cwd=REPO, capture_output=True, text=True)
    return r.stdout.strip()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ref", required=True, help="finished campaign folder (e.g. runs/demo)")
    ap.add_argument("--preset", required=True, help="campaign to estimate (small, study)")
    ap.add_argument("--bin", default=os.path.join(REPO, "build", "bin"))
    ap.add_argument("--cores", type=int, default=2, help="cores for the wall-time figure")
    ap.add_argument("--measured-cpu", type=float, default=None,
                    help="CPU seconds (user + sys of `time make ...`) of the reference run: the tools' wall "
                         "times are scaled by CPU / sum of wall times (a loaded machine inflates wall times)")
    a = ap.parse_args()

    # ---- reference constants
    ref_stages = [os.path.join(a.ref, s) for s in open(os.path.join(a.ref, "stages.txt")).read().split()]
    ref_extract_dmu = 0.01
    sums = collections.defaultdict(lambda: [0.0, 0.0])
    dt_ref, d_ref = [], None
    sizes = {}
    for p in ref_stages:
        if not os.path.exists(p):
            continue
        t, n, L, sm = file_info(p)
        tool = stage_of(p)
        if n is None:  # analysis / porenet: the analysed state's size
            base = os.path.dirname(p) + ".h5" if tool == "build-porenet" else re.sub(r"\.analysis\.h5$", ".h5", p)
            if not os.path.exists(base):
                continue
            _, n, L, _ = file_info(base)
        if tool == "shear":
            if "dt" in sm and "steps" in sm:
                dt_ref.append(float(sm["dt"]))
                factor = n * float(sm["steps"])
            else:
                continue
        elif tool == "compact":
            factor = n * L
        elif tool.startswith("extract"):
            dmu = float(sm.get("delta_mu_e", ref_extract_dmu))
            factor = n * L * max(1.0, round(mu_of(p) / dmu))
        else:
            factor = n
        sums[tool][0] += t
        sums[tool][1] += factor
        sizes.setdefault(tool, []).append(n)
    wall_sum = sum(v[0] for v in sums.values())
    load = 1.0
    if a.measured_cpu and wall_sum > 0:
        load = a.measured_cpu / wall_sum
    const = {k: load * v[0] / v[1] for k, v in sums.items() if v[1] > 0}
    dt = float(np.median(dt_ref)) if dt_ref else None

    # ---- target
    opts = {k: make_var(a.preset, k, a.bin) for k in ("GENERATE_OPTS", "SHEAR_OPTS", "EXTRACT_OPTS", "FCS")}
    stages = subprocess.run(["make", "-s", "--no-print-directory", "-f", "Makefile.runs", f"CAMPAIGN={a.preset}",
                             f"BIN={a.bin}", f"RUNS={tempfile.gettempdir()}/estimate_runs", "list"], cwd=REPO,
                            capture_output=True, text=True).stdout.split()
    fcs = sorted({f for f in (fc_of(s) for s in stages) if f is not None})
    size = {}
    with tempfile.TemporaryDirectory() as tmp:
        for fc in sorted(set(float(x) for x in opts["FCS"].split())):
            out = os.path.join(tmp, f"s{fc}.h5")
            subprocess.run([os.path.join(a.bin, "generate"), "-o", out, "--fc", str(fc), "--seed", "1"] +
                           shlex.split(opts["GENERATE_OPTS"]), capture_output=True, check=True)
            _, n, L, sm = file_info(out)
            # the compacted edge, not the loose cloud's
            L = float(sm.get("expected_edge", L))
            size[fc] = (n, L)
    known = sorted(size)

    def n_l(fc):
        xs = np.array(known)
        return (float(np.interp(fc, xs, [size[x][0] for x in xs])), float(np.interp(fc, xs, [size[x][1] for x in xs])))

    rate = opt(opts["SHEAR_OPTS"], "--strain-rate", 0.01)
    eps = opt(opts["SHEAR_OPTS"], "--final-strain", 0.15)
    dmu = opt(opts["EXTRACT_OPTS"], "--delta-mu-e", 0.01)
    total = collections.Counter()
    count = collections.Counter()
    for s in stages:
        tool = stage_of(s)
        fc = fc_of(s)
        if tool not in const or fc is None:
            continue
        n, L = n_l(fc)
        if tool == "shear":
            if dt is None:
                continue
            factor = n * eps / (rate * dt)
        elif tool == "compact":
            factor = n * L
        elif tool.startswith("extract"):
            factor = n * L * max(1.0, round(mu_of(s) / dmu))
        else:
            factor = n
        total[tool] += const[tool] * factor
        count[tool] += 1
    print(f"estimate for campaign {a.preset} from the measured stages of {a.ref} (dt = {dt:.3g} s; "
          f"sum of the tools' wall times {wall_sum:.0f} s, scaled by {load:.3f})")
    print(f"  N per fc: " + ", ".join(f"fc {fc:g}: {size[fc][0]:.0f}" for fc in known))
    print(f"  {'stage':<20} {'files':>6} {'CPU hours':>10}  constant (s per unit)")
    for k in sorted(total, key=lambda k: -total[k]):
        print(f"  {k:<20} {count[k]:>6} {total[k] / 3600:>10.2f}  {const[k]:.3g}")
    missing = sorted({stage_of(s) for s in stages} - set(const))
    if missing:
        print("  no reference for:", " ".join(missing), "(not counted)")
    cpu = sum(total.values())
    print(f"total {cpu / 3600:.1f} CPU hours ({len(stages)} stage files); on {a.cores} cores "
          f"about {cpu / 3600 / a.cores:.1f} h of wall time (perfect packing)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
