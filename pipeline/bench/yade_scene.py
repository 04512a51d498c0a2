# YADE side of the DEM benchmark (issue 3, METHODS Appendix A). Run by run_bench.sh as
#   yade -n -x -j1 yade_scene.py <dir>
# <dir> holds packing.txt ("x y z r" per line, m) and scene.json, both written by
# build/bench/bench_dem from the same packing and scene as erodem's timing.
import json, math, sys, time

d = sys.argv[-1]
p = json.load(open(d + "/scene.json"))
E, nu = p["young"], p["poisson"]  # FrictMat young = k_n/D, poisson = k_t/k_n (Appendix A)
O.materials.append(FrictMat(young=E, poisson=nu, frictionAngle=math.radians(p["friction_deg"]),
                            density=p["density"], label="spheres"))
# walls: same stiffness (K_n = k_n/2 of the particle), frictionless
O.materials.append(FrictMat(young=E, poisson=nu, frictionAngle=0.0, density=0.0, label="walls"))
lo, hi = Vector3(*p["lo"]), Vector3(*p["hi"])
thick = 0.1 * min(hi - lo)
walls = aabbWalls([lo, hi], thickness=thick, material="walls")
O.bodies.append(walls)  # ids 0..5: x-, x+, y-, y+, z-, z+
n = 0
for line in open(d + "/packing.txt"):
    x, y, z, r = map(float, line.split())
    O.bodies.append(sphere((x, y, z), r, material="spheres"))
    n += 1
# axis 1 strain-controlled (goal = strain rate), axes 2 and 3 stress-controlled
# (stressMask bits y=2, z=4); YADE is tension positive.
triax = TriaxialStressController(thickness=thick, stressMask=6, internalCompaction=False,
                                 goal1=-p["strain_rate"], goal2=-p["stress"], goal3=-p["stress"])
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
    triax,
    NewtonIntegrator(damping=p["damping"]),
]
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
print("YADE spheres %d interactions %d" % (n, len(O.interactions)))
print("YADE_US_PER_PARTICLE_STEP %.6f (median of %d x %d steps; min %.4f max %.4f) CPU %.6f"
      % (us[len(us) // 2], p["repeats"], p["steps"], us[0], us[-1], cpu[len(cpu) // 2]))
