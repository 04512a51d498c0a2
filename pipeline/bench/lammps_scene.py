#!/usr/bin/python3
"""LAMMPS side of the DEM benchmark (issue 12, README "Performance").

Reads DIR/packing.txt ("x y z r" per line, m) and DIR/scene.json, both written by
build/bench/bench_dem from the state it times, writes a LAMMPS data file (atom_style sphere)
and input under DIR/lammps/, runs them on each worker count asked for and prints

  LAMMPS contacts per particle X (geometric, packing.txt: Y) ...
  LAMMPS_US_PER_PARTICLE_STEP workers W mode M: median (min max) CPU c

and writes DIR/lammps.txt: "workers us_wall us_cpu contacts_per_particle mode" per line.

The closest LAMMPS scene to erodem's that stock LAMMPS offers (what still differs is listed
in README "Performance"):
- pair_style gran/hooke/history: one Kn for every pair. erodem's k_n = (k_n/D) D per
  particle, in series K = k_i k_j / (k_i + k_j), so its pair stiffness depends on the sizes;
  LAMMPS gets the median K over the contacts of the packing (the typical contact; with
  --kn mean, the series K of two mean-size particles). Kt = (k_t/k_n) Kn (erodem's ratio).
- xmu = tan(friction); walls frictionless (xmu 0) like erodem's, Kn_wall = k_n/2 of the
  median wall-contact particle (erodem: k_n/2 of each particle).
- damping: erodem has Cundall local non-viscous damping (0.3) on each particle's resultant
  force and torque, LAMMPS only viscous contact damping. gamma_n is the viscous equivalent
  of the local damping (critical ratio xi = zeta / pi, Itasca's equivalence) for the
  reference contact: gamma_n = 2 xi sqrt(K / m_eff); gamma_t = 0 (erodem has no tangential
  dashpot). With --gamma 0 both are 0. The cost of the dashpot is a few flops per contact.
- walls: fix wall/gran hooke on the six faces. Axis 1 (x) moves at erodem's strain rate
  (wiggle with a period 100 x the run, so the speed is constant to 0.1 %), the lateral
  walls are fixed (LAMMPS has no stress-servo wall; erodem's servo moves them by a few
  nm over the run).
- the same fixed dt, neighbour skin 0.5 x the smallest radius with a rebuild when an atom
  has moved half the skin (erodem's rule), fix nve/sphere, no gravity. Neighbour lists:
  `multi` with two size collections (LAMMPS's method for polydisperse granular; --neigh
  bin for the plain one-bin-size list, far slower with a size ratio of 12).

Usage: lammps_scene.py DIR [--workers 1 2] [--lmp lmp] [--mpirun mpirun] [--kn median|mean]
                       [--gamma equivalent|0] [--neigh multi|bin] [--keep-logs]"""
import argparse
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys

import numpy as np

try:
    from scipy.spatial import cKDTree
except ImportError:  # python3-scipy is not in scripts/bootstrap.sh: mean-size Kn then
    cKDTree = None


def contacts(x, r):
    """Overlapping pairs (i < j) of the packing: small-small from one fixed-radius search,
    every pair with a large sphere from a ball search around it (a size ratio of 12 makes
    one search radius for all far too wide)."""
    n = len(r)
    r_small = 2.0 * r.min()
    small = np.flatnonzero(r <= r_small)
    large = np.flatnonzero(r > r_small)
    pairs = []
    if len(small) > 1:
        t = cKDTree(x[small])
        p = t.query_pairs(2.0 * r[small].max(), output_type="ndarray")
        if len(p):
            p = small[p]
            pairs.append(p)
    if len(large):
        t = cKDTree(x)
        for i, js in zip(large, t.query_ball_point(x[large], r[large] + r.max())):
            js = np.asarray(js, dtype=np.int64)
            # a large-large pair once (from its lower index), a large-small one from the large
            js = js[(js != i) & ((r[js] <= r_small) | (js > i))]
            if len(js):
                pairs.append(np.column_stack([np.full(len(js), i), js]))
    if not pairs:
        return np.zeros((0, 2), dtype=np.int64)
    p = np.concatenate(pairs)
    d = np.linalg.norm(x[p[:, 0]] - x[p[:, 1]], axis=1)
    p = p[d < r[p[:, 0]] + r[p[:, 1]]]
    p.sort(axis=1)
    return np.unique(p, axis=0) if n else p


def lammps_has_omp(lmp):
    try:
        h = subprocess.run([lmp, "-h"], capture_output=True, text=True, timeout=60).stdout
    except (OSError, subprocess.TimeoutExpired):
        return False
    return "gran/hooke/history/omp" in h


def write_inputs(d, p, x, r, args):
    n = len(r)
    kn_d, ratio, rho = p["young"], p["poisson"], p["density"]
    kn = kn_d * 2.0 * r  # erodem per particle: k_n = (k_n/D) D
    m = rho * 4.0 / 3.0 * math.pi * r ** 3
    if cKDTree is None:
        print("LAMMPS scene: no scipy (python3-scipy): the packing's contacts are not counted, "
              "Kn from two mean-size spheres")
        cp = np.zeros((0, 2), dtype=np.int64)
    else:
        cp = contacts(x, r)
    kpair = kn[cp[:, 0]] * kn[cp[:, 1]] / (kn[cp[:, 0]] + kn[cp[:, 1]])
    meff_pair = m[cp[:, 0]] * m[cp[:, 1]] / (m[cp[:, 0]] + m[cp[:, 1]])
    rm = r.mean()
    k_mean = kn_d * 2.0 * rm / 2.0  # two mean-size particles in series
    if args.kn == "mean" or len(cp) == 0:
        K = k_mean
        m_eff = rho * 4.0 / 3.0 * math.pi * rm ** 3 / 2.0
    else:
        k_ord = np.argsort(kpair)
        mid = k_ord[len(k_ord) // 2]
        K, m_eff = float(kpair[mid]), float(meff_pair[mid])
    lo, hi = np.array(p["lo"]), np.array(p["hi"])
    # particles touching a wall: the wall stiffness of the median one (erodem: k_n/2 each)
    wall_gap = np.minimum((x - lo).min(axis=1), (hi - x).min(axis=1)) - r
    on_wall = np.flatnonzero(wall_gap < 0)
    iw = on_wall[np.argsort(r[on_wall])[len(on_wall) // 2]] if len(on_wall) else int(np.argmax(r))
    Kw = kn[iw] / 2.0
    xi = p["damping"] / math.pi if args.gamma == "equivalent" else 0.0
    gamma_n = 2.0 * xi * math.sqrt(K / m_eff)
    gamma_w = 2.0 * xi * math.sqrt(Kw / m[iw])
    xmu = math.tan(math.radians(p["friction_deg"]))
    dt, steps, warm, reps = p["dt"], int(p["steps"]), int(p["warmup"]), int(p["repeats"])
    skin = 0.5 * r.min()
    edge = hi - lo
    margin = 0.05 * edge
    blo, bhi = lo - margin, hi + margin
    # axis 1 at the strain rate: each wall moves eps_dot L0 / 2 inward; wiggle x = A sin(2 pi t/T)
    # has speed 2 pi A / T at t = 0: T = 100 x the run keeps it within 0.1 %
    t_run = (warm + reps * steps) * dt
    period = 100.0 * t_run
    v_wall = p["strain_rate"] * edge[0] / 2.0
    amp = v_wall * period / (2.0 * math.pi)
    ld = os.path.join(d, "lammps")
    os.makedirs(ld, exist_ok=True)
    with open(os.path.join(ld, "data.spheres"), "w") as f:
        f.write("erodem bench packing (%s)\n\n%d atoms\n1 atom types\n\n" % (d, n))
        f.write("%.17g %.17g xlo xhi\n%.17g %.17g ylo yhi\n%.17g %.17g zlo zhi\n\nAtoms # sphere\n\n"
                % (blo[0], bhi[0], blo[1], bhi[1], blo[2], bhi[2]))
        for i in range(n):
            f.write("%d 1 %.17g %.17g %.17g %.17g %.17g\n"
                    % (i + 1, 2.0 * r[i], rho, x[i, 0], x[i, 1], x[i, 2]))
    if args.neigh == "multi":
        # two collections by the atoms' cutoffs (a sphere's is its diameter): the small ones
        # (radius up to 2 r_min) and the rest
        neigh = ("neighbor %.10g multi\nneigh_modify delay 0 every 1 check yes "
                 "collection/interval 2 %.10g %.10g\n" % (skin, 4.0 * r.min(), 2.02 * r.max()))
    else:
        neigh = "neighbor %.10g bin\nneigh_modify delay 0 every 1 check yes\n" % skin
    wall = "hooke %.10g %.10g %.10g 0 0 1" % (Kw, ratio * Kw, gamma_w)
    lines = [
        "# erodem bench scene in LAMMPS (pipeline/bench/lammps_scene.py)",
        "units si", "atom_style sphere", "dimension 3", "boundary f f f",
        "atom_modify map array", "comm_modify vel yes",
        "read_data data.spheres",
        "pair_style gran/hooke/history %.10g %.10g %.10g 0 %.10g 1" % (K, ratio * K, gamma_n, xmu),
        "pair_coeff * *",
        neigh.rstrip("\n"),
        "timestep %.17g" % dt,
        "fix integ all nve/sphere",
        "fix wxlo all wall/gran %s xplane %.17g NULL wiggle x %.10g %.10g" % (wall, lo[0], amp, period),
        "fix wxhi all wall/gran %s xplane NULL %.17g wiggle x %.10g %.10g" % (wall, hi[0], -amp, period),
        "fix wy all wall/gran %s yplane %.17g %.17g" % (wall, lo[1], hi[1]),
        "fix wz all wall/gran %s zplane %.17g %.17g" % (wall, lo[2], hi[2]),
        "compute cc all contact/atom",
        "compute ncc all reduce sum c_cc",
        "variable cpp equal c_ncc/2/atoms",
        "thermo_style custom step atoms v_cpp ke",
        "thermo_modify lost error norm no",
        "thermo %d" % steps,
        "run %d" % warm,
    ] + ["run %d" % steps] * reps
    with open(os.path.join(ld, "in.bench"), "w") as f:
        f.write("\n".join(lines) + "\n")
    n_c = len(cp) / n if len(cp) else float("nan")
    print("LAMMPS scene: %d spheres, %d contacts in packing.txt (%.3f per particle); Kn %.4g N/m "
          "(%s; two mean-size spheres %.4g, contacts %.4g-%.4g), Kt %.4g, gamma_n %.4g 1/s, "
          "xmu %.4f, wall Kn %.4g, dt %.6g s, skin %.4g m, neighbour %s"
          % (n, len(cp), n_c, K, "median contact" if args.kn == "median" and len(cp) else
             "two mean-size spheres", k_mean,
             kpair.min() if len(kpair) else 0, kpair.max() if len(kpair) else 0, ratio * K,
             gamma_n, xmu, Kw, dt, skin, args.neigh))
    return ld, n_c


LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
CPU = re.compile(r"^([0-9.]+)% CPU use with (\d+) MPI tasks x (\d+) OpenMP threads")


def parse_log(text, steps_timed):
    """Loop times, CPU fractions and the thermo contacts per particle of each run."""
    loops, cpus, cpp = [], [], []
    in_thermo, col = False, None
    for line in text.splitlines():
        m = LOOP.match(line)
        if m:
            loops.append((float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))))
            in_thermo = False
            continue
        m = CPU.match(line)
        if m:
            cpus.append(float(m.group(1)) / 100.0)
            continue
        w = line.split()
        if w and w[0] == "Step" and "v_cpp" in w:
            in_thermo, col = True, w.index("v_cpp")
            continue
        if in_thermo and len(w) > col:
            try:
                cpp.append((int(w[0]), float(w[col])))
            except ValueError:
                pass
    return loops, cpus, cpp


def run_one(ld, lmp, mpirun, workers, mode, n, steps, keep):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    log = "log.%s.%d" % (mode, workers)
    base = [lmp, "-in", "in.bench", "-log", log, "-screen", "none"]
    if mode == "mpi" and workers > 1:
        cmd = [mpirun, "--allow-run-as-root", "--oversubscribe", "-np", str(workers)] + base
    elif mode == "omp":
        env["OMP_NUM_THREADS"] = str(workers)
        cmd = base + ["-sf", "omp", "-pk", "omp", str(workers)]
    else:
        cmd = base
    r = subprocess.run(cmd, cwd=ld, env=env, capture_output=True, text=True)
    text = open(os.path.join(ld, log)).read() if os.path.exists(os.path.join(ld, log)) else ""
    if r.returncode != 0:
        tail = "\n".join((text or r.stdout + r.stderr).splitlines()[-15:])
        raise RuntimeError("LAMMPS (%s, %d workers) failed, exit %d:\n%s"
                           % (mode, workers, r.returncode, tail))
    loops, cpus, cpp = parse_log(text, steps)
    if not keep:
        os.remove(os.path.join(ld, log))
    timed = [(lp, c) for lp, c in zip(loops[1:], cpus[1:]) if lp[2] == steps]
    us = sorted(lp[0] / (lp[2] * lp[3]) * 1e6 for lp, _ in timed)
    cpu = sorted(lp[0] * c * lp[1] / (lp[2] * lp[3]) * 1e6 for lp, c in timed)
    if not us:
        raise RuntimeError("no timed run in the LAMMPS log")
    atoms = loops[-1][3]
    if atoms != n:
        raise RuntimeError("LAMMPS ended with %d atoms of %d: atoms lost" % (atoms, n))
    return us, cpu, cpp


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--lmp", default="lmp")
    ap.add_argument("--mpirun", default="mpirun")
    ap.add_argument("--kn", choices=["median", "mean"], default="median")
    ap.add_argument("--gamma", choices=["equivalent", "0"], default="equivalent")
    ap.add_argument("--neigh", choices=["multi", "bin"], default="multi")
    ap.add_argument("--keep-logs", action="store_true")
    args = ap.parse_args()
    d = args.dir
    p = json.load(open(os.path.join(d, "scene.json")))
    a = np.loadtxt(os.path.join(d, "packing.txt"), ndmin=2)
    x, r = a[:, :3], a[:, 3]
    n = len(r)
    ld, n_c = write_inputs(d, p, x, r, args)
    modes = []
    for w in args.workers:
        modes.append(("mpi", w))
    if lammps_has_omp(args.lmp):
        modes += [("omp", w) for w in args.workers if w > 1]
    else:
        print("LAMMPS without the OPENMP package (no gran/hooke/history/omp): no -sf omp run")
    have_mpi = shutil.which(args.mpirun) is not None
    out = []
    for mode, w in modes:
        if mode == "mpi" and w > 1 and not have_mpi:
            print("LAMMPS %d MPI ranks: %s not found, skipped" % (w, args.mpirun))
            continue
        try:
            us, cpu, cpp = run_one(ld, args.lmp, args.mpirun, w, mode, n, int(p["steps"]),
                                   args.keep_logs)
        except RuntimeError as e:
            print("LAMMPS %s %d: %s" % (mode, w, e), file=sys.stderr)
            print("LAMMPS %s %d workers: failed (see stderr)" % (mode, w))
            continue
        c0 = cpp[0][1] if cpp else float("nan")
        c1 = cpp[-1][1] if cpp else float("nan")
        med, cmed = us[len(us) // 2], cpu[len(cpu) // 2]
        label = "%d MPI rank%s" % (w, "s" if w > 1 else "") if mode == "mpi" else \
            "1 rank x %d OpenMP threads" % w
        print("LAMMPS %s: contacts per particle %.3f at step 0, %.3f at step %d (packing.txt "
              "%.3f)" % (label, c0, c1, cpp[-1][0] if cpp else 0, n_c))
        print("LAMMPS_US_PER_PARTICLE_STEP workers %d mode %s: %.6f (median of %d x %d steps; "
              "min %.4f max %.4f) CPU %.6f" % (w, mode, med, len(us), int(p["steps"]), us[0],
                                               us[-1], cmed))
        out.append("%d %.6f %.6f %.4f %s" % (w, med, cmed, c1, mode))
    with open(os.path.join(d, "lammps.txt"), "w") as f:
        f.write("".join(line + "\n" for line in out))
    return 0 if out else 1


if __name__ == "__main__":
    sys.exit(main())
