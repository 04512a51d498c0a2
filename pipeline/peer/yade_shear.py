# YADE side of the drained-shear peer check (README "Drained shear", METHODS Appendix A). Run as
#   yade -n -x -j1 yade_shear.py <dir>
# <dir> holds packing.txt ("x y z r" per line, m; the compacted erodem state) and scene.json
# (box lo/hi, material, dt, confining stress, strain rate, final strain), both written by
# peer_shear.py from an erodem compacted file. Contact history does not travel: the packing
# is first re-stabilised at the confining stress (friction 35 deg, servo on all axes), then
# sheared (axis 1 strain-controlled, axes 2-3 servo). Writes <dir>/yade_series.txt:
# eps_1 s1 s2 s3 eps_v.
import json, os, sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), ".."))
from yade_common import build_scene, set_engines  # noqa: E402

d = sys.argv[-1]
p = json.load(open(d + "/scene.json"))
mat, walls, ids, thick = build_scene(p, p["friction_deg"], d + "/packing.txt")
s0 = p["stress"]
triax = TriaxialStressController(thickness=thick, stressMask=7, internalCompaction=False,
                                 goal1=-s0, goal2=-s0, goal3=-s0)
set_engines(p["damping"], [triax])
O.dt = p["dt"]
# re-stabilise at s0 (YADE's own unbalancedForce and stress tolerance)
for k in range(400):
    O.run(500, True)
    st = [-triax.stress(triax.wall_right_id)[0], -triax.stress(triax.wall_top_id)[1],
          -triax.stress(triax.wall_front_id)[2]]
    if unbalancedForce() < 0.01 and max(abs(s - s0) / s0 for s in st) < 0.01:
        break
print("YADE re-stabilised after %d steps, unbalanced %.4g" % (O.iter, unbalancedForce()))
# drained shear: axis 1 at the strain rate, axes 2, 3 at s0
L0 = [triax.width, triax.height, triax.depth]
triax.stressMask = 6
triax.goal1 = -p["strain_rate"]
box0 = [O.bodies[triax.wall_right_id].state.pos[0] - O.bodies[triax.wall_left_id].state.pos[0],
        O.bodies[triax.wall_top_id].state.pos[1] - O.bodies[triax.wall_bottom_id].state.pos[1],
        O.bodies[triax.wall_front_id].state.pos[2] - O.bodies[triax.wall_back_id].state.pos[2]]
rows = []
nxt = 0.0
while True:
    O.run(10, True)
    box = [O.bodies[triax.wall_right_id].state.pos[0] - O.bodies[triax.wall_left_id].state.pos[0],
           O.bodies[triax.wall_top_id].state.pos[1] - O.bodies[triax.wall_bottom_id].state.pos[1],
           O.bodies[triax.wall_front_id].state.pos[2] - O.bodies[triax.wall_back_id].state.pos[2]]
    eps = [(box0[i] - box[i]) / box0[i] for i in range(3)]
    if eps[0] >= nxt:
        s = [-triax.stress(triax.wall_right_id)[0], -triax.stress(triax.wall_top_id)[1],
             -triax.stress(triax.wall_front_id)[2]]
        rows.append((eps[0], s[0], s[1], s[2], sum(eps)))
        nxt += p["record_every"]
    if eps[0] >= p["final_strain"]:
        break
with open(d + "/yade_series.txt", "w") as f:
    for r in rows:
        f.write(" ".join("%.8g" % v for v in r) + "\n")
print("YADE shear done: %d rows, %d steps" % (len(rows), O.iter))
