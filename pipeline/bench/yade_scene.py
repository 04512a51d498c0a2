# YADE side of the DEM benchmark (issues 3 and 12, METHODS Appendix A). Run by run_bench.sh as
#   yade -n -x -j1 yade_scene.py <dir>
# <dir> holds packing.txt ("x y z r" per line, m) and scene.json, both written by
# build/bench/bench_dem from the same packing and scene as erodem's timing.
import json, os, sys, time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), ".."))
from yade_common import build_scene, set_engines  # noqa: E402

d = sys.argv[-1]
p = json.load(open(d + "/scene.json"))
mat, walls, ids, thick = build_scene(p, p["friction_deg"], d + "/packing.txt")
n = len(ids)
# axis 1 strain-controlled (goal = strain rate), axes 2 and 3 stress-controlled
# (stressMask bits y=2, z=4); YADE is tension positive.
triax = TriaxialStressController(thickness=thick, stressMask=6, internalCompaction=False,
                                 goal1=-p["strain_rate"], goal2=-p["stress"], goal3=-p["stress"])
set_engines(p["damping"], [triax])
O.dt = p["dt"]  # the same fixed time step as erodem
O.run(p["warmup"], True)
us, cpu = [], []
for k in range(p["repeats"]):
    t0, c0 = time.time(), time.process_time()
    O.run(p["steps"], True)
    us.append((time.time() - t0) / (p["steps"] * n) * 1e6)
    cpu.append((time.process_time() - c0) / (p["steps"] * n) * 1e6)
us.sort()
cpu.sort()
# real sphere-sphere contacts (ids 0-5 are the walls), to compare with erodem's and LAMMPS's
first = min(ids)
cc = sum(1 for i in O.interactions if i.isReal and i.id1 >= first and i.id2 >= first)
print("YADE spheres %d interactions %d, %.3f contacts per particle"
      % (n, len(O.interactions), cc / n))
print("YADE_US_PER_PARTICLE_STEP %.6f (median of %d x %d steps; min %.4f max %.4f) CPU %.6f"
      % (us[len(us) // 2], p["repeats"], p["steps"], us[0], us[-1], cpu[len(cpu) // 2]))
