# YADE side of the compaction peer check (README "Drained shear", METHODS 3.2 and Appendix A). Run as
#   yade -n -x -j1 yade_compact.py <dir>
# <dir> holds cloud.txt ("x y z r" per line, m: a generated erodem cloud, radii reduced) and
# scene.json (written by peer_compact.py): box, material, phi_c, phi_shear, stress,
# growth_steps, radius_factor, the servo speed cap, the equilibrium tolerances.
# The protocol is erodem's (METHODS 3.2):
#   1. radii grow linearly from r0 to r0 / radius_factor over growth_steps steps, walls fixed,
#      friction phi_c (utils.growParticles scales radius, mass, inertia and the contact
#      stiffnesses, so k_n stays (k_n/D) D as in erodem);
#   2. TriaxialStressController on the six walls to the stress, friction phi_c, until
#      equilibrium;
#   3. friction -> phi_shear on every contact and for new ones, re-stabilise.
# Equilibrium is erodem's criterion, computed here from YADE's forces: the mean |resultant| over
# particles with >= 2 touching contacts (walls included) / the mean contact force < unbalanced_tol,
# and each wall-pair stress within stress_tol of the target.
# The time step follows erodem's rule (METHODS 2.2): GlobalStiffnessTimeStepper is sqrt(2) x
# METHODS 2.2 for the same safety factor, so its coefficient is alpha / sqrt(2); it ignores
# particles without contacts, where erodem takes their P-wave estimate alpha sqrt(m / k_n), so
# its maxDt is set to that estimate every 100 steps (without it YADE's dt was 1.5x erodem's
# at the end of the growth, and the growth, fixed in steps, lasted 1.5x longer).
# The servo: stressDamping 0.8 gives the controller a steady gain of one (YADE's move is
# (1 - stressDamping) t + 0.8 previous), max_vel is erodem's quasi-static wall speed cap.
# Writes <dir>/yade_final.txt (x y z r), <dir>/yade_contacts.txt (i j |f_n|, 0-based sphere
# indices in cloud order) and <dir>/yade_result.json (box, steps per phase, unbalanced).
import json, math, os, sys, time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), ".."))
from yade_common import build_scene, set_engines  # noqa: E402

d = sys.argv[-1]
p = json.load(open(d + "/scene.json"))
t_start = time.time()
E = p["young"]
mat, walls, ids, thick = build_scene(p, p["phi_c"], d + "/cloud.txt")
first = ids[0]

N = int(p["growth_steps"])
grow_k = 1.0 / p["radius_factor"] - 1.0  # r(f) = r0 (1 + f grow_k), f = s / N (erodem's schedule)
state = {"f": 0.0, "s": 0}


def grow():
    if state["s"] >= N:
        return
    state["s"] += 1
    f = min(1.0, state["s"] / N)
    growParticles((1.0 + f * grow_k) / (1.0 + state["f"] * grow_k), True, True)
    state["f"] = f


triax = TriaxialStressController(thickness=thick, stressMask=7, internalCompaction=False,
                                 goal1=-p["stress"], goal2=-p["stress"], goal3=-p["stress"],
                                 stressDamping=p.get("stress_damping", 0.8),
                                 max_vel=p["servo_max_vel"], dead=True)
stepper = GlobalStiffnessTimeStepper(timestepSafetyCoefficient=p["dt_safety"] / math.sqrt(2.0),
                                     timeStepUpdateInterval=100)
growth = PyRunner(iterPeriod=1, command="grow()")


def pwave_dt():
    """alpha min sqrt(m / k_n), k_n = (k_n/D) D (METHODS 2.2)"""
    return p["dt_safety"] * min(math.sqrt(O.bodies[i].state.mass / (E * 2 * O.bodies[i].shape.radius))
                                for i in ids)


def cap_dt():
    stepper.maxDt = pwave_dt()


set_engines(p["damping"], [stepper, triax],
            before=[growth, PyRunner(iterPeriod=100, initRun=True, command="cap_dt()")])
# P-wave estimate before contacts exist (METHODS 2.2)
O.dt = pwave_dt()


def box_size():
    b = [O.bodies[w].state.pos for w in walls]
    return [b[1][0] - b[0][0] - thick, b[3][1] - b[2][1] - thick, b[5][2] - b[4][2] - thick]


def unbalanced():
    nc = {}
    s_c, n_c = 0.0, 0
    for i in O.interactions:
        if not i.isReal:
            continue
        fn = i.phys.normalForce.norm()
        if fn <= 0.0:
            continue
        s_c += (i.phys.normalForce + i.phys.shearForce).norm()
        n_c += 1
        nc[i.id1] = nc.get(i.id1, 0) + 1
        nc[i.id2] = nc.get(i.id2, 0) + 1
    act = [b for b in ids if nc.get(b, 0) >= 2]
    if n_c == 0 or not act:
        return 1.0
    return (sum(O.forces.f(b).norm() for b in act) / len(act)) / (s_c / n_c)


def stresses():
    sz = box_size()
    a = [sz[1] * sz[2], sz[0] * sz[2], sz[0] * sz[1]]
    return [0.5 * (abs(O.forces.f(walls[2 * k])[k]) + abs(O.forces.f(walls[2 * k + 1])[k])) / a[k]
            for k in range(3)]


def equilibrate(label):
    i0 = O.iter
    while O.iter - i0 < p["max_steps"]:
        O.run(p["check_every"], True)
        s = stresses()
        u = unbalanced()
        if u < p["unbalanced_tol"] and max(abs(v - p["stress"]) / p["stress"] for v in s) < p["stress_tol"]:
            print("YADE %s: equilibrium after %d steps, unbalanced %.4g, stress %s" % (label, O.iter - i0, u, s))
            return O.iter - i0, u
        if (O.iter - i0) % (50 * p["check_every"]) == 0:
            print("YADE %s: step %d unbalanced %.4g stress %.4g %.4g %.4g dt %.3g" % ((label, O.iter - i0, u) + tuple(s) + (O.dt,)))
    raise SystemExit("YADE %s: no equilibrium in %d steps" % (label, p["max_steps"]))


# 1. growth, walls fixed
if N > 0:  # growth_steps 0: a packing at full radii (radius_factor 1), servo only
    O.run(N, True)
growth.dead = True
print("YADE growth: %d steps, dt %.4g" % (N, O.dt))
# 2. servo at phi_c
triax.dead = False
steps_servo, u1 = equilibrate("servo")
# 3. friction -> phi_shear, re-stabilise
phi_s = math.radians(p["phi_shear"])
steps_re, u2 = 0, u1
if p["phi_shear"] != p["phi_c"]:
    O.materials[mat].frictionAngle = phi_s
    for i in O.interactions:
        if i.isReal and i.id1 not in walls and i.id2 not in walls:
            i.phys.tangensOfFrictionAngle = math.tan(phi_s)
    steps_re, u2 = equilibrate("re-stabilise")

with open(d + "/yade_final.txt", "w") as f:
    for b in ids:
        x = O.bodies[b].state.pos
        f.write("%.12g %.12g %.12g %.12g\n" % (x[0], x[1], x[2], O.bodies[b].shape.radius))
with open(d + "/yade_contacts.txt", "w") as f:
    for i in O.interactions:
        if i.isReal and i.phys.normalForce.norm() > 0.0 and i.id1 >= first and i.id2 >= first:
            f.write("%d %d %.8g\n" % (i.id1 - first, i.id2 - first, i.phys.normalForce.norm()))
json.dump({"box": box_size(), "growth_steps": N, "servo_steps": steps_servo,
           "restabilise_steps": steps_re, "unbalanced": u2, "stress": stresses(), "dt": O.dt,
           "wall_time_s": time.time() - t_start}, open(d + "/yade_result.json", "w"))
print("YADE compaction done: %d steps" % O.iter)
